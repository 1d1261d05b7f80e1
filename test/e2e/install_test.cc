// The install rules and the Debian package: `cmake --install` into a fresh
// prefix gives every command (each answers -h), the user scripts and the
// docs, and the installed commands run the chain on the test preset (anchors
// from labels, as registration_test); `cpack -G DEB` builds a package whose
// dependencies are Debian packages (colmap and the shared libraries linked).
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "e2e/labelled_anchors.h"
#include "scene/reconstruction_io.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;
using test::RunCommand;

fs::path BuildDir() { return test::CommandPath("sequential_register").parent_path().parent_path(); }

// Every command the source tree builds: commands/<name>.cc.
std::vector<std::string> CommandNames() {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(test::SourceRoot() / "commands")) {
    if (entry.path().extension() == ".cc") names.push_back(entry.path().stem().string());
  }
  return names;
}

TEST(Install, PrefixHoldsCommandsScriptsAndDocsThatRun) {
  test::TempDir dir("install");
  const fs::path prefix = dir / "prefix";
  const test::CommandResult install =
      RunCommand(StrCat("cmake --install ", Quote(BuildDir()), " --prefix ", Quote(prefix)));
  ASSERT_EQ(install.exit_code, 0) << install.output;

  const std::vector<std::string> names = CommandNames();
  ASSERT_GE(names.size(), 6u);
  for (const std::string& name : names) {
    const fs::path command = prefix / "bin" / name;
    ASSERT_TRUE(fs::is_regular_file(command)) << command;
    const test::CommandResult help = RunCommand(Quote(command) + " -h");
    EXPECT_EQ(help.exit_code, 0) << name << ":\n" << help.output;
    EXPECT_NE(help.output.find(name), std::string::npos) << name << " -h:\n" << help.output;
  }
  EXPECT_TRUE(
      fs::is_regular_file(prefix / "share" / "anchorloc" / "scripts" / "colmap_functions.sh"));
  for (const char* script : {"localize_images.sh", "build_reference.sh", "reference_labels.sh",
                             "baseline_colmap.sh", "prepare_real_data.sh", "make_reference_dir.sh",
                             "batch_localize.sh", "refine_reference_intrinsics.sh"}) {
    const fs::path path = prefix / "share" / "anchorloc" / "scripts" / script;
    EXPECT_TRUE(fs::is_regular_file(path)) << path;
    EXPECT_EQ(fs::status(path).permissions() & fs::perms::owner_exec, fs::perms::owner_exec)
        << path;
  }
  const test::CommandResult usage =
      RunCommand(Quote(prefix / "share" / "anchorloc" / "scripts" / "localize_images.sh") + " -h");
  EXPECT_EQ(usage.exit_code, 0) << usage.output;
  EXPECT_NE(usage.output.find("Usage: scripts/localize_images.sh"), std::string::npos)
      << usage.output;
  for (const char* doc : {"usage.md", "errors.md", "README.md", "LICENSE"}) {
    EXPECT_TRUE(fs::is_regular_file(prefix / "share" / "doc" / "anchorloc" / doc)) << doc;
  }

  // The installed commands, nothing from the build tree: labelled anchors,
  // then every query frame, then the evaluation against the truth.
  const fs::path data = test::TestPresetDataset();
  const std::string labels =
      RunCommand(StrCat("bash ",
                        Quote(prefix / "share" / "anchorloc" / "scripts" / "reference_labels.sh"),
                        " ", Quote(data / "anchor_labels.txt"), " 1"))
          .output;
  EXPECT_NE(labels.find("db1/000000.png"), std::string::npos) << labels;
  const fs::path bin = prefix / "bin";
  std::string log;
  const std::string chain = test::TestPresetChainCommand(data, dir.path(), 3, bin);
  ASSERT_EQ(ReadLines(dir / "frames.txt").size(), 80u);
  ASSERT_TRUE(test::RunLogged(chain, &log)) << log;
  ASSERT_TRUE(
      test::RunLogged(StrCat(Quote(bin / "evaluate_trajectory"), " --ground_truth_path ",
                             Quote(data / "ground_truth"), " --estimate_path ",
                             Quote(dir / "registered"), " --image_list_path ",
                             Quote(dir / "frames.txt"), " --output_path ", Quote(dir / "report")),
                      &log))
      << log;
  size_t num_registered = 0;
  const Reconstruction registered = ReadReconstruction(dir / "registered");
  for (const image_t id : registered.ImageIds()) {
    num_registered += StringStartsWith(registered.GetImage(id).name, "query/") ? 1 : 0;
  }
  EXPECT_GE(num_registered, 76u) << "of 80";  // registration_test: 80 of 80
  EXPECT_TRUE(fs::exists(dir / "report")) << log;
}

TEST(Install, DebianPackageDependsOnDebianPackages) {
  test::TempDir dir("cpack");
  const test::CommandResult cpack =
      RunCommand(StrCat("cd ", Quote(dir.path()), " && cpack -G DEB --config ",
                        Quote(BuildDir() / "CPackConfig.cmake")));
  ASSERT_EQ(cpack.exit_code, 0) << cpack.output;
  std::vector<fs::path> packages;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    if (entry.path().extension() == ".deb") packages.push_back(entry.path());
  }
  ASSERT_EQ(packages.size(), 1u) << cpack.output;
  const test::CommandResult depends =
      RunCommand(StrCat("dpkg-deb -f ", Quote(packages[0]), " Depends"));
  ASSERT_EQ(depends.exit_code, 0) << depends.output;
  // colmap for the scripts, libjs-three for inspection_report's pages; the
  // shared libraries through dpkg-shlibdeps.
  for (const char* package : {"colmap", "sqlite3", "libjs-three", "libgoogle-glog", "libtorch",
                              "libboost-program-options", "libpng16"}) {
    EXPECT_NE(depends.output.find(package), std::string::npos)
        << package << " missing from Depends: " << depends.output;
  }
  const test::CommandResult contents = RunCommand(StrCat("dpkg-deb -c ", Quote(packages[0])));
  ASSERT_EQ(contents.exit_code, 0) << contents.output;
  for (const std::string& name : CommandNames()) {
    EXPECT_NE(contents.output.find("./usr/bin/" + name + "\n"), std::string::npos) << name;
  }
  EXPECT_NE(contents.output.find("./usr/share/anchorloc/scripts/build_reference.sh"),
            std::string::npos);
}

}  // namespace
}  // namespace anchorloc
