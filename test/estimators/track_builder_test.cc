#include "estimators/track_builder.h"

#include <algorithm>
#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

TrackElement Element(image_t image_id, point2D_t point2D_idx) {
  TrackElement element;
  element.image_id = image_id;
  element.point2D_idx = point2D_idx;
  return element;
}

PairwiseMatches Matches(const std::vector<std::pair<point2D_t, point2D_t>>& pairs) {
  PairwiseMatches matches(pairs.size(), 2);
  for (size_t i = 0; i < pairs.size(); ++i) {
    matches(i, 0) = pairs[i].first;
    matches(i, 1) = pairs[i].second;
  }
  return matches;
}

TEST(UnionFindTest, MergesTransitively) {
  UnionFind union_find(5);
  EXPECT_EQ(union_find.Size(), 5u);
  EXPECT_TRUE(union_find.Union(0, 1));
  EXPECT_TRUE(union_find.Union(3, 1));
  EXPECT_FALSE(union_find.Union(0, 3));
  EXPECT_EQ(union_find.Find(0), union_find.Find(3));
  EXPECT_NE(union_find.Find(0), union_find.Find(2));
  EXPECT_NE(union_find.Find(2), union_find.Find(4));
  const size_t added = union_find.Add();
  EXPECT_EQ(added, 5u);
  EXPECT_EQ(union_find.Find(added), added);
}

TEST(TrackBuilderTest, ChainOfPairsIsOneTrack) {
  TrackBuilder builder;
  builder.AddMatches(1, 2, Matches({{10, 20}, {11, 21}}));
  builder.AddMatches(2, 3, Matches({{20, 30}}));
  TrackBuilderSummary summary;
  const auto tracks = builder.Build(TrackBuilderOptions(), &summary);
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(tracks[0], (std::vector<TrackElement>{Element(1, 10), Element(2, 20), Element(3, 30)}));
  EXPECT_EQ(tracks[1], (std::vector<TrackElement>{Element(1, 11), Element(2, 21)}));
  EXPECT_EQ(summary.num_components, 2u);
  EXPECT_EQ(summary.num_tracks, 2u);
  EXPECT_EQ(summary.num_observations, 5u);
  EXPECT_EQ(summary.num_inconsistent, 0u);
  EXPECT_EQ(builder.NumObservations(), 5u);
}

// Ground truth: 300 tracks over 12 images; each track sees 2-8 images with a
// unique keypoint per image. Matches are all pairs within a track (complete)
// or a random spanning chain, added in shuffled order with random image-pair
// orientation; the builder must return exactly the ground truth.
class RandomTracksTest : public ::testing::TestWithParam<bool> {};

TEST_P(RandomTracksTest, RecoversGroundTruthInAnyOrder) {
  const bool complete = GetParam();
  std::mt19937 rng(21);
  constexpr int kNumImages = 12;
  std::vector<point2D_t> next_keypoint(kNumImages + 1, 0);
  std::vector<std::vector<TrackElement>> truth;
  for (int t = 0; t < 300; ++t) {
    std::vector<image_t> images(kNumImages);
    for (int i = 0; i < kNumImages; ++i) images[i] = i + 1;
    std::shuffle(images.begin(), images.end(), rng);
    const int length = std::uniform_int_distribution<int>(2, 8)(rng);
    std::vector<TrackElement> track;
    for (int i = 0; i < length; ++i) {
      track.push_back(Element(images[i], next_keypoint[images[i]]++));
    }
    truth.push_back(track);
  }

  std::vector<std::tuple<TrackElement, TrackElement>> edges;
  for (const auto& track : truth) {
    if (complete) {
      for (size_t i = 0; i < track.size(); ++i)
        for (size_t j = i + 1; j < track.size(); ++j) edges.emplace_back(track[i], track[j]);
    } else {
      for (size_t i = 1; i < track.size(); ++i) edges.emplace_back(track[i - 1], track[i]);
    }
  }

  auto build = [&](unsigned seed) {
    std::mt19937 order_rng(seed);
    auto shuffled = edges;
    std::shuffle(shuffled.begin(), shuffled.end(), order_rng);
    TrackBuilder builder;
    for (auto [a, b] : shuffled) {
      if (order_rng() % 2) std::swap(a, b);
      builder.AddCorrespondence(a.image_id, a.point2D_idx, b.image_id, b.point2D_idx);
    }
    TrackBuilderSummary summary;
    auto tracks = builder.Build(TrackBuilderOptions(), &summary);
    EXPECT_EQ(summary.num_components, truth.size());
    EXPECT_EQ(summary.num_inconsistent, 0u);
    return tracks;
  };

  auto expected = truth;
  for (auto& track : expected) {
    std::sort(track.begin(), track.end(), [](const auto& a, const auto& b) {
      return std::tie(a.image_id, a.point2D_idx) < std::tie(b.image_id, b.point2D_idx);
    });
  }
  std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) {
    return std::tie(a[0].image_id, a[0].point2D_idx) < std::tie(b[0].image_id, b[0].point2D_idx);
  });

  const auto first = build(1);
  const auto second = build(2);
  EXPECT_EQ(first, expected);
  EXPECT_EQ(second, expected);
}

INSTANTIATE_TEST_SUITE_P(CompleteAndChain, RandomTracksTest, ::testing::Values(true, false));

TEST(TrackBuilderTest, InconsistentComponentIsDiscardedOrTrimmed) {
  // Keypoints 0 and 1 of image 1 both reach keypoint 0 of image 2: no single
  // 3D point can explain that. Image 3 hangs off image 2.
  auto add = [](TrackBuilder* builder) {
    builder->AddMatches(1, 2, Matches({{0, 0}, {1, 0}}));
    builder->AddMatches(2, 3, Matches({{0, 5}}));
    builder->AddMatches(1, 3, Matches({{7, 7}}));  // a separate, clean track
  };
  {
    TrackBuilder builder;
    add(&builder);
    TrackBuilderSummary summary;
    const auto tracks = builder.Build(TrackBuilderOptions(), &summary);
    ASSERT_EQ(tracks.size(), 1u);
    EXPECT_EQ(tracks[0], (std::vector<TrackElement>{Element(1, 7), Element(3, 7)}));
    EXPECT_EQ(summary.num_components, 2u);
    EXPECT_EQ(summary.num_inconsistent, 1u);
    EXPECT_EQ(summary.num_trimmed, 0u);
    EXPECT_EQ(summary.num_too_short, 0u);
  }
  {
    TrackBuilder builder;
    add(&builder);
    TrackBuilderOptions options;
    options.trim_inconsistent_tracks = true;
    TrackBuilderSummary summary;
    const auto tracks = builder.Build(options, &summary);
    ASSERT_EQ(tracks.size(), 2u);
    EXPECT_EQ(tracks[0], (std::vector<TrackElement>{Element(1, 7), Element(3, 7)}));
    EXPECT_EQ(tracks[1], (std::vector<TrackElement>{Element(2, 0), Element(3, 5)}));
    EXPECT_EQ(summary.num_inconsistent, 1u);
    EXPECT_EQ(summary.num_trimmed, 1u);
    EXPECT_EQ(summary.num_observations, 4u);
  }
}

TEST(TrackBuilderTest, TrimmedTrackCanBecomeTooShort) {
  TrackBuilder builder;
  builder.AddMatches(1, 2, Matches({{0, 0}, {1, 0}}));
  TrackBuilderOptions options;
  options.trim_inconsistent_tracks = true;
  TrackBuilderSummary summary;
  EXPECT_TRUE(builder.Build(options, &summary).empty());
  EXPECT_EQ(summary.num_inconsistent, 1u);
  EXPECT_EQ(summary.num_too_short, 1u);
  EXPECT_EQ(summary.num_trimmed, 0u);
}

TEST(TrackBuilderTest, MinTrackLength) {
  TrackBuilder builder;
  builder.AddMatches(1, 2, Matches({{0, 0}, {1, 1}}));
  builder.AddMatches(2, 3, Matches({{1, 1}}));
  TrackBuilderOptions options;
  options.min_track_length = 3;
  TrackBuilderSummary summary;
  const auto tracks = builder.Build(options, &summary);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].size(), 3u);
  EXPECT_EQ(summary.num_too_short, 1u);
}

TEST(TrackBuilderTest, ExistingTracksMergeWithNewMatches) {
  // A 3D point's track {(1,5), (2,7)} and a new frame 9 matched to image 2.
  TrackBuilder builder;
  builder.AddTrack({Element(1, 5), Element(2, 7)});
  builder.AddTrack({Element(4, 0), Element(5, 0)});
  builder.AddMatches(9, 2, Matches({{3, 7}}));
  EXPECT_TRUE(builder.Connected(Element(9, 3), Element(1, 5)));
  EXPECT_FALSE(builder.Connected(Element(9, 3), Element(4, 0)));
  EXPECT_FALSE(builder.Connected(Element(9, 3), Element(9, 4)));  // unknown
  // A self-correspondence only registers the node.
  builder.AddCorrespondence(6, 1, 6, 1);
  TrackBuilderSummary summary;
  const auto tracks = builder.Build(TrackBuilderOptions(), &summary);
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(tracks[0], (std::vector<TrackElement>{Element(1, 5), Element(2, 7), Element(9, 3)}));
  EXPECT_EQ(summary.num_components, 3u);
  EXPECT_EQ(summary.num_too_short, 1u);
}

TEST(TrackBuilderTest, Preconditions) {
  TrackBuilder builder;
  EXPECT_THROW(builder.AddMatches(3, 3, Matches({{0, 1}})), Error);
  TrackBuilderOptions options;
  options.min_track_length = 1;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(builder.Build(options), Error);
}

}  // namespace
}  // namespace anchorloc
