// The anchor_detect command end to end on a tiny rendered set: train writes a
// model, predict writes scores.csv and the top-k anchors.txt atomically.
#include "exe/anchor_detect.h"

#include <fstream>
#include <iomanip>
#include <map>

#include <gtest/gtest.h>

#include "anchors/anchor_detector.h"
#include "anchors/anchor_io.h"
#include "anchors/anchor_test_scene.h"
#include "support/test_support.h"
#include "util/file.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

int RunCommandLine(std::vector<std::string> arguments) {
  arguments.insert(arguments.begin(), "anchor_detect");
  std::vector<char*> argv;
  for (std::string& argument : arguments) argv.push_back(argument.data());
  return RunAnchorDetect(static_cast<int>(argv.size()), argv.data());
}

TEST(AnchorDetectCommand, TrainThenPredictWritesScoresAndTopAnchors) {
  test::TempDir dir("command");
  const fs::path images = dir / "images";
  {
    std::ofstream labels(dir / "labels.txt");
    test::WriteAnchorTestFrames(test::RenderAnchorTestFrames(16, 1), images, "db", &labels);
    std::ofstream query_labels(dir / "query_labels.txt");
    test::WriteAnchorTestFrames(test::RenderAnchorTestFrames(12, 2), images, "query",
                                &query_labels);
  }
  std::ofstream list(dir / "query.txt");
  for (int i = 0; i < 12; ++i)
    list << "query/frame_" << std::setw(4) << std::setfill('0') << i << ".png\n";
  list.close();

  const std::string model = (dir / "model.pt").string();
  const std::vector<std::string> train = {"train",
                                          "--image_path",
                                          images.string(),
                                          "--annotation_path",
                                          (dir / "labels.txt").string(),
                                          "--output_path",
                                          model,
                                          "--AnchorDetector.epochs",
                                          "2",
                                          "--AnchorDetector.image_size",
                                          "64",
                                          "--AnchorDetector.batch_size",
                                          "8"};
  ASSERT_EQ(RunCommandLine(train), 0);
  ASSERT_TRUE(fs::is_regular_file(model));
  // The model exists: a second run without --overwrite is refused before training.
  EXPECT_NE(RunCommandLine(train), 0);

  const fs::path out = dir / "anchors";
  const std::vector<std::string> predict = {"predict",
                                            "--image_path",
                                            images.string(),
                                            "--model_path",
                                            model,
                                            "--image_list_path",
                                            (dir / "query.txt").string(),
                                            "--output_path",
                                            out.string(),
                                            "--AnchorDetector.num_anchors",
                                            "5",
                                            "--annotation_path",
                                            (dir / "query_labels.txt").string()};
  ASSERT_EQ(RunCommandLine(predict), 0);
  std::vector<std::string> names;
  std::vector<float> scores;
  ReadAnchorScores(out / "scores.csv", &names, &scores);
  EXPECT_EQ(names, ReadLines(dir / "query.txt"));  // every frame, in list order
  // Ranked with the default temporal support (the list is the video).
  const auto anchors_of = [&](int radius) {
    std::vector<std::string> anchors;
    for (const size_t index : TopScoringIndices(scores, 5, radius)) anchors.push_back(names[index]);
    return anchors;
  };
  const int default_radius = AnchorDetectorOptions().temporal_support_radius;
  ASSERT_GT(default_radius, 0);
  EXPECT_EQ(ReadLines(out / "anchors.txt"), anchors_of(default_radius));
  // Only the two files, and no temporary folder beside the output (images,
  // three text files, the model and the anchors folder).
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 2);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 6);
  EXPECT_NE(RunCommandLine(predict), 0);  // exists, no --overwrite
  std::vector<std::string> overwrite = predict;
  overwrite.insert(overwrite.end(),
                   {"--overwrite", "1", "--AnchorDetector.temporal_support_radius", "0"});
  EXPECT_EQ(RunCommandLine(overwrite), 0);
  EXPECT_EQ(ReadLines(out / "anchors.txt"), anchors_of(0));  // by the scores alone
  // The anchors listed are frames that see the insert point: 6 of the 12
  // query frames do, and the seeds give 5 of 5 (one miss allowed). (Temporal
  // support is not judged here: these frames are independent renders, not a
  // video, so a neighbour's score says nothing of a frame.)
  std::map<std::string, bool> is_anchor;
  for (const AnchorLabel& label : ReadAnchorLabels(dir / "query_labels.txt")) {
    is_anchor[label.name] = label.is_anchor;
  }
  int num_true = 0;
  for (const std::string& name : ReadLines(out / "anchors.txt")) num_true += is_anchor.at(name);
  EXPECT_GE(num_true, 4);

  // Positive-unlabelled training on the query frames; an empty list is refused.
  std::vector<std::string> train_unlabelled = train;
  train_unlabelled.insert(
      train_unlabelled.end(),
      {"--overwrite", "1", "--unlabelled_image_list_path", (dir / "query.txt").string(),
       "--AnchorDetector.unlabelled_per_batch", "4"});
  EXPECT_EQ(RunCommandLine(train_unlabelled), 0);
  std::ofstream(dir / "empty.txt").close();
  train_unlabelled[train_unlabelled.size() - 3] = (dir / "empty.txt").string();
  EXPECT_NE(RunCommandLine(train_unlabelled), 0);
  EXPECT_TRUE(fs::is_regular_file(model));  // the model of the run before is kept
}

TEST(AnchorDetectCommand, BadInvocationsFailWithoutOutput) {
  test::TempDir dir("command_errors");
  EXPECT_NE(RunCommandLine({}), 0);
  EXPECT_NE(RunCommandLine({"classify"}), 0);
  EXPECT_EQ(RunCommandLine({"-h"}), 0);
  EXPECT_EQ(RunCommandLine({"train", "-h"}), 0);
  EXPECT_EQ(RunCommandLine({"predict", "-h"}), 0);
  // Missing required options, invalid options, missing files.
  EXPECT_NE(RunCommandLine({"train", "--image_path", dir.path().string()}), 0);
  std::ofstream(dir / "labels.txt") << "a.png 1\n";
  EXPECT_NE(RunCommandLine({"train", "--image_path", dir.path().string(), "--annotation_path",
                            (dir / "labels.txt").string(), "--output_path", (dir / "m.pt").string(),
                            "--AnchorDetector.epochs", "0"}),
            0);
  EXPECT_NE(
      RunCommandLine({"train", "--image_path", dir.path().string(), "--annotation_path",
                      (dir / "labels.txt").string(), "--output_path", (dir / "m.pt").string()}),
      0);  // a.png does not exist
  EXPECT_NE(
      RunCommandLine({"predict", "--image_path", dir.path().string(), "--model_path",
                      (dir / "labels.txt").string(), "--image_list_path",
                      (dir / "labels.txt").string(), "--output_path", (dir / "out").string()}),
      0);  // not a model
  EXPECT_FALSE(fs::exists(dir / "m.pt"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace anchorloc
