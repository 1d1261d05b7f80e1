// scripts/reference_labels.sh: the annotated share of the reference frames
// (every Nth frame of db1 and db2) and, with --fill 1, the frames between two
// annotated frames of a pass that agree, labelled from the annotated frames
// alone. Run on a label file written here in the generator's format.
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// Labels of 26 frames a pass: db1 sees the insert point in frames 0 to 12,
// db2 in frames 15 to 25, except db1/000005.png, labelled 0 so that a fill
// that read the labels it must not read would show. Query frames must never
// come out.
std::string LabelFile() {
  std::ostringstream text;
  text << "# name label\n";
  for (int i = 0; i < 26; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    text << "db1/" << name << ' ' << (i <= 12 && i != 5 ? 1 : 0) << '\n';
    text << "db2/" << name << ' ' << (i >= 15 ? 1 : 0) << '\n';
    text << "query/" << name << " 1\n";
  }
  return text.str();
}

// name -> label of the script's output; fails the test on a repeated name.
std::map<std::string, int> RunScript(const std::string& arguments, int* exit_code) {
  const std::string script = (test::SourceRoot() / "scripts" / "reference_labels.sh").string();
  const test::CommandResult result =
      test::RunCommand(StrCat("bash ", test::ShellQuote(script), " ", arguments));
  *exit_code = result.exit_code;
  std::map<std::string, int> labels;
  std::istringstream stream(result.output);
  std::string name;
  int label = 0;
  while (stream >> name >> label) {
    EXPECT_TRUE(labels.emplace(name, label).second) << name << " printed twice";
  }
  return labels;
}

class ReferenceLabels : public testing::Test {
 protected:
  void SetUp() override {
    std::ofstream stream(dir_ / "labels.txt");
    stream << LabelFile();
  }
  std::string Labels() const { return test::ShellQuote((dir_ / "labels.txt").string()); }
  test::TempDir dir_{"reference_labels"};
};

TEST_F(ReferenceLabels, EveryTenthReferenceFrame) {
  int exit_code = -1;
  const std::map<std::string, int> labels = RunScript(Labels() + " 10", &exit_code);
  ASSERT_EQ(exit_code, 0);
  const std::map<std::string, int> expected = {{"db1/000000.png", 1}, {"db1/000010.png", 1},
                                               {"db1/000020.png", 0}, {"db2/000000.png", 0},
                                               {"db2/000010.png", 0}, {"db2/000020.png", 1}};
  EXPECT_EQ(labels, expected);
}

TEST_F(ReferenceLabels, FillLabelsTheFramesBetweenAgreeingAnnotations) {
  int exit_code = -1;
  const std::map<std::string, int> labels = RunScript(Labels() + " 10 --fill 1", &exit_code);
  ASSERT_EQ(exit_code, 0);
  std::map<std::string, int> expected;
  for (int i = 0; i <= 10; ++i) expected[StrCat("db1/0000", i < 10 ? "0" : "", i, ".png")] = 1;
  for (int i = 0; i <= 10; ++i) expected[StrCat("db2/0000", i < 10 ? "0" : "", i, ".png")] = 0;
  expected["db1/000020.png"] = 0;  // db1: 10 is 1, 20 is 0, so 11 to 19 stay out
  expected["db2/000020.png"] = 1;  // db2: 10 is 0, 20 is 1, so 11 to 19 stay out
  // Frames 21 to 25 follow the last annotated frame: no later one to agree.
  EXPECT_EQ(labels, expected);
  EXPECT_EQ(labels.at("db1/000005.png"), 1) << "filled from frames 0 and 10, not read";
}

TEST_F(ReferenceLabels, BadArgumentsAreRefused) {
  int exit_code = -1;
  RunScript(Labels() + " 0", &exit_code);
  EXPECT_EQ(exit_code, 2);
  RunScript(Labels() + " 10 --fill 2", &exit_code);
  EXPECT_EQ(exit_code, 2);
  RunScript(test::ShellQuote((dir_ / "none.txt").string()) + " 10", &exit_code);
  EXPECT_EQ(exit_code, 1);
}

}  // namespace
}  // namespace anchorloc
