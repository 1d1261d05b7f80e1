// The baselines on real colmap output: synthesize_inspection --preset test,
// scripts/build_reference.sh (stock colmap 3.8; the dataset
// test::TestPresetDataset shares between the e2e tests), then single_image_register
// on the reference and scripts/baseline_colmap.sh (its query-only mapper on
// the first half of the query frames). single_image_register
// must register the query frames (a good share within a millimetre), write the
// same outputs as sequential_register, add no point, leave the reference and
// the database byte-identical, refuse an existing output without
// --overwrite, and list every option with its default. baseline_colmap.sh
// must leave three models readable by colmap, their timings, and the
// dataset untouched.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/rigid3.h"
#include "scene/reconstruction_io.h"
#include "support/help_checks.h"
#include "support/reconstruction_checks.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::CommandPath;
using test::Quote;
using test::RunCommand;

// Hashes of every file of a folder (sorted by name), to show it unchanged.
std::vector<std::pair<std::string, uint64_t>> HashFolder(const fs::path& folder) {
  std::vector<std::pair<std::string, uint64_t>> hashes;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file()) {
      hashes.emplace_back(entry.path().filename().string(), test::HashFile(entry.path()));
    }
  }
  std::sort(hashes.begin(), hashes.end());
  return hashes;
}

class Baselines : public test::SharedInputsTest<Baselines> {
 public:
  static constexpr const char* kDirName = "baselines_e2e";

  static bool BuildInputs() {
    data_ = test::TestPresetDataset();  // shared with the other e2e tests
    const fs::path data = data_;
    num_query_ = test::WriteQueryFrameList(data, Dir() / "frames.txt");
    database_hash_before_ = test::HashFile(data / "database.db");
    reference_hashes_before_ = HashFolder(data / "reference");
    single_ok_ = Run(SingleImageCommand(Dir() / "single"));
    database_hash_after_single_ = test::HashFile(data / "database.db");
    // The query-only mapper on the first half of the frames (its time is
    // most of the script's; the other two baselines take every frame).
    const std::vector<std::string> frames = ReadLines(Dir() / "frames.txt");
    {
      std::ofstream first_half(Dir() / "first_half.txt");
      for (size_t i = 0; i < frames.size() / 2; ++i) first_half << frames[i] << "\n";
    }
    colmap_ok_ = Run(StrCat("bash ", Quote(test::SourceRoot() / "scripts" / "baseline_colmap.sh"),
                            " ", Quote(data), " ", Quote(Dir() / "colmap"),
                            " --query_image_list_path ", Quote(Dir() / "first_half.txt")));
    return true;
  }

  static std::string SingleImageCommand(const fs::path& output,
                                        const std::string& list = "frames.txt") {
    return StrCat(Quote(CommandPath("single_image_register")), " --database_path ",
                  Quote(Data() / "database.db"), " --input_path ", Quote(Data() / "reference"),
                  " --image_list_path ", Quote(Dir() / list), " --output_path ", Quote(output));
  }

  static fs::path Data() { return data_; }

  static inline fs::path data_;
  static bool single_ok_;
  static bool colmap_ok_;
  static size_t num_query_;
  static uint64_t database_hash_before_;
  static uint64_t database_hash_after_single_;
  static std::vector<std::pair<std::string, uint64_t>> reference_hashes_before_;
};

bool Baselines::single_ok_ = false;
bool Baselines::colmap_ok_ = false;
size_t Baselines::num_query_ = 0;
uint64_t Baselines::database_hash_before_ = 0;
uint64_t Baselines::database_hash_after_single_ = 1;
std::vector<std::pair<std::string, uint64_t>> Baselines::reference_hashes_before_;

// Share of `num` frames whose error is within `bound` mm.
double ShareWithin(const std::vector<double>& errors, double bound, size_t num) {
  const size_t within = std::upper_bound(errors.begin(), errors.end(), bound) - errors.begin();
  return num == 0 ? 0.0 : static_cast<double>(within) / static_cast<double>(num);
}

// Without a prior, frames of a swirler sector can land on a repeated copy
// (seen on an earlier test dataset: 41% of the frames within 1 mm, the rest
// one sector away); those that are right are within a millimetre.
TEST_F(Baselines, SingleImageRegistersQueryFramesSomeWithinAMillimetre) {
  ASSERT_TRUE(single_ok_) << *Log();
  const Reconstruction truth = ReadReconstruction(Data() / "ground_truth");
  const Reconstruction model = ReadReconstruction(Dir() / "single");
  const std::vector<double> errors = test::PositionErrors(model, truth, "query/");
  EXPECT_GE(errors.size() * 100, num_query_ * 80) << errors.size() << " of " << num_query_;
  ASSERT_FALSE(errors.empty());
  EXPECT_GE(ShareWithin(errors, 1.0, num_query_), 0.3);
  std::cout << "single image: " << errors.size() << " of " << num_query_ << " frames registered, "
            << 100 * ShareWithin(errors, 1.0, num_query_) << "% within 1 mm, median error "
            << errors[errors.size() / 2] << " mm\n";
}

TEST_F(Baselines, SingleImageWritesTheOutputsAndAddsNoPoint) {
  ASSERT_TRUE(single_ok_) << *Log();
  const fs::path out = Dir() / "single";
  const Reconstruction reference = ReadReconstruction(Data() / "reference");
  const Reconstruction model = ReadReconstruction(out);
  EXPECT_EQ(model.NumPoints3D(), reference.NumPoints3D());
  size_t num_query = 0;
  for (const image_t id : model.ImageIds()) {
    num_query += StringStartsWith(model.GetImage(id).name, "query/") ? 1 : 0;
  }
  EXPECT_EQ(model.NumImages(), reference.NumImages() + num_query);
  size_t num_tum = 0;
  for (const std::string& line : ReadLines(out / "trajectory.txt")) {
    if (!line.empty() && line[0] != '#') ++num_tum;
  }
  EXPECT_EQ(num_tum, num_query);
  const std::vector<std::string> log = ReadLines(out / "registration_log.csv");
  ASSERT_EQ(log.size(), num_query_ + 1);
  EXPECT_TRUE(StringStartsWith(log[0], "name,registered,how,"));
  const test::CommandResult analyzer = test::RunColmap("model_analyzer --path " + Quote(out));
  EXPECT_EQ(analyzer.exit_code, 0) << analyzer.output;
  EXPECT_NE(analyzer.output.find(StrCat("Registered images: ", model.NumImages())),
            std::string::npos)
      << analyzer.output;
  // No temporary folder is left beside the output.
  for (const auto& entry : fs::directory_iterator(Dir())) {
    EXPECT_EQ(entry.path().filename().string().find("single."), std::string::npos) << entry.path();
  }
}

TEST_F(Baselines, InputsStayUnchanged) {
  EXPECT_EQ(database_hash_before_, database_hash_after_single_);
  EXPECT_EQ(database_hash_before_, test::HashFile(Data() / "database.db"));
  EXPECT_EQ(reference_hashes_before_, HashFolder(Data() / "reference"));
}

TEST_F(Baselines, SingleImageRefusesAnExistingOutputUnlessOverwrite) {
  ASSERT_TRUE(single_ok_) << *Log();
  const fs::path out = Dir() / "single_again";
  ASSERT_TRUE(Run(SingleImageCommand(out))) << *Log();
  // Runs are repeatable: the same trajectory to the byte.
  EXPECT_TRUE(test::FilesIdentical(out / "trajectory.txt", Dir() / "single" / "trajectory.txt"));
  const uint64_t hash = test::HashFile(out / "images.bin");
  const test::CommandResult refused = RunCommand(SingleImageCommand(out));
  EXPECT_NE(refused.exit_code, 0) << refused.output;
  EXPECT_EQ(test::HashFile(out / "images.bin"), hash);
  // --overwrite with another input (the first 10 frames): the output is the
  // new run's, not the old one left in place.
  const std::vector<std::string> frames = ReadLines(Dir() / "frames.txt");
  ASSERT_GT(frames.size(), 10u);
  {
    std::ofstream first(Dir() / "first_frames.txt");
    for (size_t i = 0; i < 10; ++i) first << frames[i] << '\n';
  }
  const test::CommandResult replaced =
      RunCommand(SingleImageCommand(out, "first_frames.txt") + " --overwrite 1");
  EXPECT_EQ(replaced.exit_code, 0) << replaced.output;
  EXPECT_NE(test::HashFile(out / "images.bin"), hash);
  size_t num_query = 0;
  const Reconstruction model = ReadReconstruction(out);
  for (const image_t id : model.ImageIds()) {
    const std::string& name = model.GetImage(id).name;
    if (!StringStartsWith(name, "query/")) continue;
    ++num_query;
    EXPECT_NE(std::find(frames.begin(), frames.begin() + 10, name), frames.begin() + 10) << name;
  }
  EXPECT_GT(num_query, 0u);
}

TEST_F(Baselines, ColmapBaselinesLeaveThreeModelsAndTheirTimings) {
  ASSERT_TRUE(colmap_ok_) << *Log();
  const fs::path out = Dir() / "colmap";
  const Reconstruction truth = ReadReconstruction(Data() / "ground_truth");
  for (const char* name : {"mapper_query_only", "image_registrator", "mapper_fix_existing"}) {
    const Reconstruction model = ReadReconstruction(out / name);
    size_t num_query = 0;
    for (const image_t id : model.ImageIds()) {
      num_query += StringStartsWith(model.GetImage(id).name, "query/") ? 1 : 0;
    }
    EXPECT_GT(num_query, 0u) << name;
    std::cout << name << ": " << num_query << " query frames registered\n";
  }
  // The two registrations into the reference are in its (millimetre) frame:
  // many frames within 2 mm (none were before the fix_existing model was
  // mapped back from colmap's normalization).
  for (const char* name : {"image_registrator", "mapper_fix_existing"}) {
    const std::vector<double> errors =
        test::PositionErrors(ReadReconstruction(out / name), truth, "query/");
    ASSERT_FALSE(errors.empty()) << name;
    EXPECT_GE(ShareWithin(errors, 2.0, num_query_), 0.3) << name;
  }
  std::set<std::string> steps;
  for (const std::string& line : ReadLines(out / "timings.txt")) {
    const std::vector<std::string> fields = SplitWhitespace(line);
    ASSERT_EQ(fields.size(), 3u) << line;
    EXPECT_GE(std::stod(fields[1]), 0.0) << line;
    steps.insert(fields[0]);
  }
  EXPECT_EQ(steps, (std::set<std::string>{"mapper_query_only", "image_registrator",
                                          "mapper_fix_existing", "mapper_fix_existing_realign"}));
  EXPECT_FALSE(fs::exists(out / "work"));
}

TEST(SingleImageRegisterCommand, HelpListsEveryOptionWithItsDefault) {
  std::vector<std::string> options = {"num_retrieval_candidates",
                                      "max_correspondences_per_keypoint"};
  options.insert(options.end(), test::kMatchingOptionNames.begin(),
                 test::kMatchingOptionNames.end());
  options.insert(options.end(), test::kPoseOptionNames.begin(), test::kPoseOptionNames.end());
  options.push_back("intrinsics_from_reference");
  options.push_back("feature_cache_size");
  test::ExpectHelpLists(
      "single_image_register",
      {"database_path", "input_path", "output_path", "image_list_path", "retrieval_list_path"},
      test::WithSection("SingleImageRegistration", options,
                        {"database_path", "input_path", "output_path", "image_list_path",
                         "retrieval_list_path", "overwrite"}));
  test::ExpectOptionRefused(
      "single_image_register",
      "--database_path x --input_path y --output_path z "
      "--SingleImageRegistration.num_retrieval_candidates 0",
      "--SingleImageRegistration.num_retrieval_candidates must be >= 1, got 0");
}

}  // namespace
}  // namespace anchorloc
