#include "util/file.h"

#include <unistd.h>

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

TEST(AtomicOutputDir, CommitRenamesIntoPlace) {
  test::TempDir dir("atomic");
  const fs::path out = dir / "out";
  {
    AtomicOutputDir output(out, /*overwrite=*/false);
    std::ofstream(output.path() / "a.txt") << "x";
    EXPECT_FALSE(fs::exists(out));
    output.Commit();
  }
  EXPECT_TRUE(fs::exists(out / "a.txt"));
}

TEST(AtomicOutputDir, WithoutCommitLeavesNothing) {
  test::TempDir dir("atomic");
  const fs::path out = dir / "out";
  fs::path temp;
  {
    AtomicOutputDir output(out, /*overwrite=*/false);
    temp = output.path();
    std::ofstream(output.path() / "a.txt") << "x";
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(AtomicOutputDir, RefusesExistingUnlessOverwrite) {
  test::TempDir dir("atomic");
  const fs::path out = dir / "out";
  fs::create_directory(out);
  std::ofstream(out / "old.txt") << "old";
  EXPECT_THROW(AtomicOutputDir(out, /*overwrite=*/false), Error);
  AtomicOutputDir output(out, /*overwrite=*/true);
  std::ofstream(output.path() / "new.txt") << "new";
  output.Commit();
  EXPECT_TRUE(fs::exists(out / "new.txt"));
  EXPECT_FALSE(fs::exists(out / "old.txt"));
  // The old folder (swapped out to the temporary name) is gone too.
  size_t num_entries = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) num_entries += entry.exists();
  EXPECT_EQ(num_entries, 1u);
}

// A killed run's OUT.tmp-<pid>-* goes; a live process's and other names stay.
TEST(AtomicOutputDir, RemovesTempFoldersOfDeadProcesses) {
  test::TempDir dir("atomic");
  const fs::path out = dir / "out";
  // Pid 2^22 + 1 is above Linux's largest pid (pid_max <= 2^22).
  const fs::path stale = dir / "out.tmp-4194305-abc";
  const fs::path live = dir / ("out.tmp-" + std::to_string(::getppid()) + "-abc");
  const fs::path other = dir / "out.tmp-notapid";
  for (const fs::path& folder : {stale, live, other}) fs::create_directory(folder);
  {
    AtomicOutputDir output(out, /*overwrite=*/false);
    output.Commit();
  }
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(out));
}

TEST(ReadLines, MissingFileNamesIt) {
  try {
    ReadLines("/nonexistent/list.txt");
    FAIL() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/list.txt"), std::string::npos);
  }
}

TEST(String, SplitAndTrim) {
  EXPECT_EQ(StringSplit("a,,b", ","), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_EQ(SplitWhitespace("  a \t b\n"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(StringTrim(" \tx y \n"), "x y");
  EXPECT_TRUE(StringStartsWith("query/000001.png", "query/"));
  EXPECT_TRUE(StringEndsWith("images.bin", ".bin"));
  EXPECT_FALSE(StringEndsWith("a", "images.bin"));
  EXPECT_EQ(StringToLower(".PNG"), ".png");
  EXPECT_EQ(StringToLower("Frame_01.JpEg"), "frame_01.jpeg");
}

}  // namespace
}  // namespace anchorloc
