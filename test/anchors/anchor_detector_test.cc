#include "anchors/anchor_detector.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>

#include <gtest/gtest.h>

#include "anchors/anchor_test_scene.h"
#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 64;
constexpr int kHeight = 48;

// One detector trained on a tiny rendered set, shared by the tests below
// (training is the slow part: about 10 s on two idle cores).
class TrainedDetector : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto train = test::RenderAnchorTestFrames(48, /*seed=*/1, kWidth, kHeight);
    ASSERT_EQ(train.size(), 48u);
    options_ = new AnchorDetectorOptions;
    options_->image_size = kWidth;
    options_->epochs = 5;
    options_->batch_size = 16;
    options_->validation_fraction = 0.25;
    detector_ = new AnchorDetector(kWidth, kHeight, options_->random_seed);
    report_ = new AnchorTrainingReport(
        detector_->Train(test::GreyImages(train), test::Labels(train), *options_));
    held_out_ = new std::vector<test::AnchorTestFrame>(
        test::RenderAnchorTestFrames(40, /*seed=*/2, kWidth, kHeight));
  }
  static void TearDownTestSuite() {
    delete detector_;
    delete report_;
    delete held_out_;
    delete options_;
  }
  static AnchorDetectorOptions* options_;
  static AnchorDetector* detector_;
  static AnchorTrainingReport* report_;
  static std::vector<test::AnchorTestFrame>* held_out_;
};
AnchorDetectorOptions* TrainedDetector::options_ = nullptr;
AnchorDetector* TrainedDetector::detector_ = nullptr;
AnchorTrainingReport* TrainedDetector::report_ = nullptr;
std::vector<test::AnchorTestFrame>* TrainedDetector::held_out_ = nullptr;

TEST_F(TrainedDetector, ReportCountsTheStratifiedSplit) {
  // 24 anchors and 24 others, a quarter of each held out.
  EXPECT_EQ(report_->num_train_anchors, 18);
  EXPECT_EQ(report_->num_train_others, 18);
  EXPECT_EQ(report_->num_validation_anchors, 6);
  EXPECT_EQ(report_->num_validation_others, 6);
  ASSERT_EQ(report_->epochs.size(), 5u);
  // Default: the weights of the last round(0.34 x 5) = 2 epochs are averaged.
  EXPECT_EQ(report_->best_epoch, 0);
  EXPECT_EQ(report_->num_averaged_epochs, 2);
  // The averaged weights rank the 6 validation anchors first, as they do
  // the 20 held-out ones (seed 1 gives 1.0 in every epoch; one miss allowed).
  EXPECT_GE(report_->averaged.validation_precision_at_k, 5.0 / 6.0 - 1e-9);
  EXPECT_GE(report_->averaged.validation_recall, 5.0 / 6.0 - 1e-9);
  EXPECT_TRUE(std::isfinite(report_->averaged.validation_loss));
  for (const AnchorEpochReport& epoch : report_->epochs) {
    EXPECT_TRUE(std::isfinite(epoch.train_loss));
    EXPECT_GE(epoch.validation_precision_at_k, 0.0);
    EXPECT_LE(epoch.validation_precision_at_k, 1.0);
  }
  // The loss falls: the last epoch's training loss is well under the first's.
  EXPECT_LT(report_->epochs.back().train_loss, 0.5 * report_->epochs.front().train_loss);
  // The normalisation comes from the training frames (grey levels in [0, 1]).
  EXPECT_GT(detector_->normalization_mean(), 0.05f);
  EXPECT_LT(detector_->normalization_mean(), 0.95f);
  EXPECT_GT(detector_->normalization_stddev(), 0.01f);
}

TEST_F(TrainedDetector, SeparatesHeldOutInsertPointFrames) {
  ASSERT_EQ(held_out_->size(), 40u);
  const std::vector<float> scores = detector_->Score(test::GreyImages(*held_out_));
  const std::vector<bool> labels = test::Labels(*held_out_);
  ASSERT_EQ(scores.size(), labels.size());
  float min_anchor = 1e30f, max_other = -1e30f;
  int correct_sign = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    (labels[i] ? min_anchor : max_other) =
        labels[i] ? std::min(min_anchor, scores[i]) : std::max(max_other, scores[i]);
    correct_sign += (scores[i] > 0.0f) == labels[i] ? 1 : 0;
  }
  // Every anchor outranks every other frame (so the top-20 are the 20
  // anchors), and at least 38 of the 40 frames fall on the right side of 0.
  EXPECT_GT(min_anchor, max_other);
  EXPECT_GE(correct_sign, 38);
}

TEST_F(TrainedDetector, SaveThenLoadGivesIdenticalScores) {
  test::TempDir dir("save_load");
  detector_->Save(dir / "model.pt");
  EXPECT_TRUE(fs::is_regular_file(dir / "model.pt"));
  // Only the model file is left behind (the temporary one was renamed).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
  const AnchorDetector loaded = AnchorDetector::Load(dir / "model.pt");
  EXPECT_EQ(loaded.input_width(), kWidth);
  EXPECT_EQ(loaded.input_height(), kHeight);
  EXPECT_EQ(loaded.normalization_mean(), detector_->normalization_mean());
  EXPECT_EQ(loaded.normalization_stddev(), detector_->normalization_stddev());
  const std::vector<GreyImage> images = test::GreyImages(*held_out_);
  // Bit-identical: same weights, same batch composition, same thread count.
  EXPECT_EQ(loaded.Score(images, 2), detector_->Score(images, 2));
}

TEST_F(TrainedDetector, ScoresAnyInputSizeAfterResampling) {
  // A frame at twice the size is area-resampled to 64 x 48 first: it must
  // score exactly as its own 2x2 block means do.
  const auto frames = test::RenderAnchorTestFrames(2, /*seed=*/3, 2 * kWidth, 2 * kHeight);
  const std::vector<GreyImage> large = test::GreyImages(frames);
  std::vector<GreyImage> small;
  for (const GreyImage& image : large) small.push_back(ResizeArea(image, kWidth, kHeight));
  EXPECT_EQ(detector_->Score(large, 2), detector_->Score(small, 2));
}

TEST_F(TrainedDetector, AdaptedScoresIgnoreAContrastChange) {
  // Scaling every frame's grey levels by 0.5 about the normalisation mean
  // scales conv1's output by 0.5 exactly (no bias, zero padding). Statistics
  // re-estimated on those frames undo the scale in the first batch norm, so
  // the scores equal those of the unscaled frames adapted on themselves, up
  // to batch norm's epsilon (1e-5 against a variance of order 1): tolerance
  // 1e-3. Without adaptation the same change moves the scores (> 0.05): the
  // invariance is the adaptation's doing.
  test::TempDir dir("adapt");
  detector_->Save(dir / "model.pt");
  const std::vector<GreyImage> images = test::GreyImages(*held_out_);
  const float mean = detector_->normalization_mean();
  std::vector<GreyImage> scaled = images;
  for (GreyImage& image : scaled) {
    for (float& value : image.pixels) value = mean + 0.5f * (value - mean);
  }
  AnchorDetector adapted = AnchorDetector::Load(dir / "model.pt");
  adapted.AdaptBatchNorm(images, /*seed=*/1, 2);
  AnchorDetector adapted_scaled = AnchorDetector::Load(dir / "model.pt");
  adapted_scaled.AdaptBatchNorm(scaled, /*seed=*/1, 2);
  const std::vector<float> expected = adapted.Score(images, 2);
  const std::vector<float> got = adapted_scaled.Score(scaled, 2);
  const std::vector<float> plain = detector_->Score(images, 2);
  const std::vector<float> plain_scaled = detector_->Score(scaled, 2);
  ASSERT_EQ(got.size(), expected.size());
  float max_plain_change = 0.0f;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i], expected[i], 1e-3) << i;
    max_plain_change = std::max(max_plain_change, std::abs(plain_scaled[i] - plain[i]));
  }
  EXPECT_GT(max_plain_change, 0.05f);
  // Adapted statistics still separate the held-out frames (as in
  // SeparatesHeldOutInsertPointFrames, with the same 38 of 40).
  int correct_sign = 0;
  for (size_t i = 0; i < expected.size(); ++i) {
    correct_sign += (expected[i] > 0.0f) == (*held_out_)[i].is_anchor ? 1 : 0;
  }
  EXPECT_GE(correct_sign, 38);
}

// Anchor frames with their grey levels inverted: bullseyes like the port's,
// but no view of it. The labelled frames never show one, so a detector
// trained on them alone has no reason to score them low.
std::vector<GreyImage> InvertedAnchors(const std::vector<test::AnchorTestFrame>& frames) {
  std::vector<GreyImage> inverted;
  for (const test::AnchorTestFrame& frame : frames) {
    if (!frame.is_anchor) continue;
    GreyImage image = test::GreyImages({frame})[0];
    for (float& value : image.pixels) value = 1.0f - value;
    inverted.push_back(std::move(image));
  }
  return inverted;
}

float Mean(const std::vector<float>& values) {
  float sum = 0.0f;
  for (const float value : values) sum += value;
  return values.empty() ? 0.0f : sum / values.size();
}

// Fraction of (anchor, other) pairs in which the anchor scores higher.
double PairwiseOrder(const std::vector<float>& scores, const std::vector<bool>& is_anchor) {
  int pairs = 0, ordered = 0;
  for (size_t a = 0; a < scores.size(); ++a) {
    for (size_t o = 0; o < scores.size(); ++o) {
      if (!is_anchor[a] || is_anchor[o]) continue;
      ++pairs;
      ordered += scores[a] > scores[o] ? 1 : 0;
    }
  }
  return pairs > 0 ? static_cast<double>(ordered) / pairs : 0.0;
}

TEST_F(TrainedDetector, UnlabelledFramesTeachTheirViews) {
  // Positive-unlabelled training. The unlabelled "video": 48 new frames
  // (24 anchors, 24 others) and their 24 anchors inverted, so the prior share
  // of anchors is 24 / 72.
  const auto video = test::RenderAnchorTestFrames(48, /*seed=*/3, kWidth, kHeight);
  std::vector<GreyImage> unlabelled = test::GreyImages(video);
  const std::vector<GreyImage> inverted = InvertedAnchors(video);
  ASSERT_EQ(inverted.size(), 24u);
  unlabelled.insert(unlabelled.end(), inverted.begin(), inverted.end());
  const auto train = test::RenderAnchorTestFrames(48, /*seed=*/1, kWidth, kHeight);
  AnchorDetectorOptions options = *options_;
  options.unlabelled_per_batch = 8;
  options.unlabelled_prior = 24.0 / 72.0;
  AnchorDetector detector(kWidth, kHeight, options.random_seed);
  const AnchorTrainingReport report =
      detector.Train(test::GreyImages(train), test::Labels(train), unlabelled, options);
  EXPECT_EQ(report.num_train_anchors, 18);
  EXPECT_EQ(report.num_train_others, 18);

  // Scored on 20 other inverted anchors (those of the held-out frames).
  const std::vector<GreyImage> probes = InvertedAnchors(*held_out_);
  ASSERT_EQ(probes.size(), 20u);
  const std::vector<float> with_unlabelled = detector.Score(probes, 2);
  const std::vector<float> without = detector_->Score(probes, 2);
  // Without the unlabelled frames the probes pass for anchors on average
  // (measured: mean 5.0); with them every probe is an other (measured: at
  // most -13).
  EXPECT_GT(Mean(without), 0.0f);
  EXPECT_LT(*std::max_element(with_unlabelled.begin(), with_unlabelled.end()), 0.0f);
  EXPECT_LT(Mean(with_unlabelled), Mean(without) - 5.0f);
  // The held-out frames keep their order: an anchor outranks an other in at
  // least 90% of the anchor-other pairs (measured: 97%).
  EXPECT_GE(
      PairwiseOrder(detector.Score(test::GreyImages(*held_out_), 2), test::Labels(*held_out_)),
      0.9);
  // Unlabelled frames at another size are refused.
  EXPECT_THROW(detector.Train(test::GreyImages(train), test::Labels(train),
                              {GreyImage(kWidth / 2, kHeight / 2)}, options),
               Error);
}

TEST_F(TrainedDetector, AdaptBatchNormRejectsBadInputs) {
  test::TempDir dir("adapt_bad");
  detector_->Save(dir / "model.pt");
  AnchorDetector detector = AnchorDetector::Load(dir / "model.pt");
  const std::vector<GreyImage> images = test::GreyImages(*held_out_);
  EXPECT_THROW(detector.AdaptBatchNorm({images[0]}, 1), Error);
  std::vector<GreyImage> mixed = {images[0], ResizeArea(images[1], kWidth / 2, kHeight / 2)};
  EXPECT_THROW(detector.AdaptBatchNorm(mixed, 1), Error);
}

TEST(AnchorDetector, WithoutAveragingTheBestValidationEpochIsKept) {
  const auto frames = test::RenderAnchorTestFrames(12, /*seed=*/4, kWidth, kHeight);
  AnchorDetectorOptions options;
  options.epochs = 3;
  options.batch_size = 4;
  options.average_fraction = 0.0;
  options.validation_fraction = 0.25;
  AnchorDetector detector(kWidth, kHeight, options.random_seed);
  const std::vector<GreyImage> images = test::GreyImages(frames);
  // The scores of every epoch's weights, taken as training goes (Score runs
  // the network in eval mode without gradients; each epoch sets train mode).
  std::vector<std::vector<float>> epoch_scores;
  const AnchorTrainingReport report = detector.Train(
      images, test::Labels(frames), options, {},
      [&](const AnchorEpochReport&) { epoch_scores.push_back(detector.Score(images, 1)); });
  EXPECT_EQ(report.num_averaged_epochs, 0);
  ASSERT_EQ(report.epochs.size(), 3u);
  ASSERT_EQ(epoch_scores.size(), 3u);
  // Seed 4 keeps epoch 1 (precision@k 0.5 in all three, the lowest loss
  // first); the test means something only if that is not the last epoch.
  ASSERT_GE(report.best_epoch, 1);
  ASSERT_LT(report.best_epoch, 3);
  for (const AnchorEpochReport& epoch : report.epochs) {
    EXPECT_LE(epoch.validation_precision_at_k,
              report.epochs[report.best_epoch - 1].validation_precision_at_k);
  }
  // The detector holds that epoch's weights, bit for bit, not the last's.
  const std::vector<float> final_scores = detector.Score(images, 1);
  EXPECT_EQ(final_scores, epoch_scores[report.best_epoch - 1]);
  EXPECT_NE(final_scores, epoch_scores.back());
}

TEST(AnchorDetector, LoadRejectsOtherFilesNamingThem) {
  test::TempDir dir("bad_model");
  std::ofstream(dir / "junk.pt") << "not a model";
  try {
    AnchorDetector::Load(dir / "junk.pt");
    FAIL() << "loaded junk";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("junk.pt"), std::string::npos) << error.what();
  }
  EXPECT_THROW(AnchorDetector::Load(dir / "missing.pt"), Error);
}

TEST(AnchorDetector, TrainRejectsBadInputs) {
  AnchorDetector detector(kWidth, kHeight, 1);
  AnchorDetectorOptions options;
  options.epochs = 1;
  std::vector<GreyImage> images(4, GreyImage(kWidth, kHeight));
  // One class only.
  EXPECT_THROW(detector.Train(images, {false, false, false, false}, options), Error);
  // Sizes disagree.
  EXPECT_THROW(detector.Train(images, {true, false}, options), Error);
  // Wrong input size.
  images[0] = GreyImage(kWidth + 1, kHeight);
  EXPECT_THROW(detector.Train(images, {true, false, true, false}, options), Error);
  // A batch of one (batch norm needs two), on inputs that are otherwise fine.
  images[0] = GreyImage(kWidth, kHeight);
  options.batch_size = 1;
  EXPECT_THROW(detector.Train(images, {true, false, true, false}, options), Error);
  options = AnchorDetectorOptions();
  options.unlabelled_prior = -0.1;
  EXPECT_FALSE(options.Check());
  options.unlabelled_prior = 1.0;
  EXPECT_FALSE(options.Check());
  options = AnchorDetectorOptions();
  options.temporal_support_radius = -1;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(AnchorDetector(8, 8, 1), Error);
}

}  // namespace
}  // namespace anchorloc
