#include "anchors/anchor_io.h"

#include <fstream>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(AnchorLabels, ReadsNamesAndFlagsInFileOrder) {
  test::TempDir dir("labels");
  WriteText(dir / "labels.txt", "# comment\ndb1/000002.png 1\n\n  db1/000001.png\t0  \n");
  const std::vector<AnchorLabel> labels = ReadAnchorLabels(dir / "labels.txt");
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(labels[0].name, "db1/000002.png");
  EXPECT_TRUE(labels[0].is_anchor);
  EXPECT_EQ(labels[1].name, "db1/000001.png");
  EXPECT_FALSE(labels[1].is_anchor);
}

TEST(AnchorLabels, MalformedLinesNameFileAndLine) {
  test::TempDir dir("labels");
  for (const std::string bad : {"a.png 2\n", "a.png\n", "a.png 1 extra\n", "a.png yes\n"}) {
    WriteText(dir / "labels.txt", "ok.png 0\n" + bad);
    try {
      ReadAnchorLabels(dir / "labels.txt");
      FAIL() << "accepted '" << bad << "'";
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find("labels.txt: line 2"), std::string::npos)
          << error.what();
    }
  }
  WriteText(dir / "labels.txt", "a.png 0\nb.png 1\na.png 1\n");
  try {
    ReadAnchorLabels(dir / "labels.txt");
    FAIL() << "accepted a repeated name";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("line 3: image 'a.png' already labelled on line 1"),
              std::string::npos)
        << error.what();
  }
  EXPECT_THROW(ReadAnchorLabels(dir / "missing.txt"), Error);
}

TEST(AnchorScores, RoundTripKeepsOrderAndFloatValues) {
  test::TempDir dir("scores");
  const std::vector<std::string> names = {"query/000003.png", "query/000001.png", "q/x.png"};
  const std::vector<float> scores = {1.25f, -3.0e-7f, 0.1f};
  WriteAnchorScores(names, scores, dir / "scores.csv");
  std::vector<std::string> read_names;
  std::vector<float> read_scores;
  ReadAnchorScores(dir / "scores.csv", &read_names, &read_scores);
  EXPECT_EQ(read_names, names);
  // %.9g round-trips every float exactly.
  EXPECT_EQ(read_scores, scores);
  EXPECT_THROW(WriteAnchorScores(names, {1.0f}, dir / "bad.csv"), Error);
  EXPECT_THROW(WriteAnchorScores({"a,b.png"}, {1.0f}, dir / "bad.csv"), Error);
  WriteText(dir / "broken.csv", "name,score\na.png,1\nb.png,x\n");
  EXPECT_THROW(ReadAnchorScores(dir / "broken.csv", &read_names, &read_scores), Error);
}

TEST(TopScoringIndices, BestFirstTiesInInputOrder) {
  const std::vector<float> scores = {0.5f, 2.0f, 0.5f, -1.0f, 2.0f};
  EXPECT_EQ(TopScoringIndices(scores, 3), (std::vector<size_t>{1, 4, 0}));
  EXPECT_EQ(TopScoringIndices(scores, 10), (std::vector<size_t>{1, 4, 0, 2, 3}));
  EXPECT_TRUE(TopScoringIndices(scores, 0).empty());
}

TEST(TemporalSupport, RunningMaximumOverTheRadius) {
  const std::vector<float> scores = {0.0f, 3.0f, -1.0f, -2.0f, -5.0f, 1.0f};
  EXPECT_EQ(TemporalSupport(scores, 0), scores);
  EXPECT_EQ(TemporalSupport(scores, 1), (std::vector<float>{3.0f, 3.0f, 3.0f, -1.0f, 1.0f, 1.0f}));
  EXPECT_EQ(TemporalSupport(scores, 2), (std::vector<float>{3.0f, 3.0f, 3.0f, 3.0f, 1.0f, 1.0f}));
  EXPECT_EQ(TemporalSupport(scores, 9), std::vector<float>(6, 3.0f));
  EXPECT_TRUE(TemporalSupport({}, 2).empty());
  EXPECT_THROW(TemporalSupport(scores, -1), Error);
}

TEST(TopScoringIndices, SupportFirstThenOwnScore) {
  // A weak frame beside a strong one outranks a lone fair one: with radius 1
  // frame 2 (support 5) comes before frame 4 (support 2), and within the
  // plateau of support 5 the frames go by their own score (1, 0, 2).
  const std::vector<float> scores = {1.0f, 5.0f, -3.0f, -4.0f, 2.0f};
  EXPECT_EQ(TopScoringIndices(scores, 5, 1), (std::vector<size_t>{1, 0, 2, 4, 3}));
  EXPECT_EQ(TopScoringIndices(scores, 5, 0), (std::vector<size_t>{1, 4, 0, 2, 3}));
  EXPECT_EQ(TopScoringIndices(scores, 2, 1), (std::vector<size_t>{1, 0}));
}

TEST(AnchorList, OneNameALine) {
  test::TempDir dir("list");
  WriteAnchorList({"query/000010.png", "query/000002.png"}, dir / "anchors.txt");
  EXPECT_EQ(ReadFileContents(dir / "anchors.txt"), "query/000010.png\nquery/000002.png\n");
  EXPECT_THROW(WriteAnchorList({"a b.png"}, dir / "bad.txt"), Error);
  EXPECT_THROW(WriteAnchorList({""}, dir / "bad.txt"), Error);
}

}  // namespace
}  // namespace anchorloc
