#include "features/matching.h"

#include <cmath>
#include <functional>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "features/test_descriptors.h"
#include "util/error.h"

namespace anchorloc {
namespace {

// COLMAP 3.8's brute-force CPU matcher written out naively: integer dot
// products, a sequential scan for the two largest, the acos distance, the
// distance and ratio tests, then the cross check.
std::vector<int> NaiveOneWay(const Eigen::MatrixXi& dots, float max_ratio, float max_distance) {
  std::vector<int> matches(dots.rows(), -1);
  for (Eigen::Index i = 0; i < dots.rows(); ++i) {
    int best_index = -1;
    int best = 0;
    int second = 0;
    for (Eigen::Index j = 0; j < dots.cols(); ++j) {
      if (dots(i, j) > best) {
        best_index = static_cast<int>(j);
        second = best;
        best = dots(i, j);
      } else if (dots(i, j) > second) {
        second = dots(i, j);
      }
    }
    if (best_index < 0) {
      continue;
    }
    const float norm = 1.0f / (512.0f * 512.0f);
    const float best_distance = std::acos(std::min(norm * best, 1.0f));
    const float second_distance = std::acos(std::min(norm * second, 1.0f));
    if (best_distance > max_distance || best_distance >= max_ratio * second_distance) {
      continue;
    }
    matches[i] = best_index;
  }
  return matches;
}

std::vector<FeatureMatch> NaiveMatch(const FeatureDescriptors& descriptors1,
                                     const FeatureDescriptors& descriptors2,
                                     const FeatureMatchingOptions& options,
                                     const std::function<bool(int, int)>& allowed = nullptr) {
  Eigen::MatrixXi dots(descriptors1.rows(), descriptors2.rows());
  for (Eigen::Index i = 0; i < descriptors1.rows(); ++i) {
    for (Eigen::Index j = 0; j < descriptors2.rows(); ++j) {
      int dot = 0;
      for (int d = 0; d < 128; ++d) {
        dot += int{descriptors1(i, d)} * int{descriptors2(j, d)};
      }
      dots(i, j) = (!allowed || allowed(i, j)) ? dot : 0;
    }
  }
  const float max_ratio = static_cast<float>(options.max_ratio);
  const float max_distance = static_cast<float>(options.max_distance);
  const std::vector<int> matches12 = NaiveOneWay(dots, max_ratio, max_distance);
  const std::vector<int> matches21 = NaiveOneWay(dots.transpose(), max_ratio, max_distance);
  std::vector<FeatureMatch> matches;
  for (size_t i = 0; i < matches12.size(); ++i) {
    if (matches12[i] >= 0 &&
        (!options.cross_check || matches21[matches12[i]] == static_cast<int>(i))) {
      matches.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(matches12[i])});
    }
  }
  return matches;
}

// Image 2 holds noisy copies of a subset of image 1 (some noise levels too
// high to pass), exact duplicates (ties, which both tests must reject), and
// unrelated descriptors, in shuffled order.
void MakePair(int num1, int num2, uint32_t seed, FeatureDescriptors* descriptors1,
              FeatureDescriptors* descriptors2) {
  std::mt19937 rng(seed);
  *descriptors1 = test::RandomDescriptors(num1, &rng);
  *descriptors2 = test::RandomDescriptors(num2, &rng);
  std::vector<int> order(num2);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  std::uniform_int_distribution<int> pick(0, num1 - 1);
  std::uniform_int_distribution<int> noise(0, 150);
  for (int k = 0; k < num2 * 2 / 3; ++k) {
    const int source = pick(rng);
    if (k % 25 == 0) {
      descriptors2->row(order[k]) = descriptors1->row(source);
      descriptors2->row(order[k + 1]) = descriptors1->row(source);
      ++k;
    } else {
      descriptors2->row(order[k]) =
          test::PerturbDescriptor(descriptors1->row(source), noise(rng), &rng);
    }
  }
}

TEST(MatchDescriptors, EqualsNaiveReferenceExactly) {
  // Sizes that are no multiple of the 256 x 1024 tiles (3 x 2, 2 x 3 and one
  // partial tile), and thread counts that split rows unevenly, exercise the
  // tile and thread merges.
  const std::vector<std::pair<int, int>> sizes = {{530, 1100}, {300, 2100}, {37, 5}};
  for (const auto& [num1, num2] : sizes) {
    FeatureDescriptors descriptors1;
    FeatureDescriptors descriptors2;
    MakePair(num1, num2, 17 + num1, &descriptors1, &descriptors2);
    for (const bool cross_check : {true, false}) {
      FeatureMatchingOptions options;
      options.cross_check = cross_check;
      const std::vector<FeatureMatch> expected = NaiveMatch(descriptors1, descriptors2, options);
      // The pair has both accepted and rejected candidates in each case.
      EXPECT_GT(expected.size(), 0u);
      EXPECT_LT(expected.size(), static_cast<size_t>(std::min(num1, num2)));
      for (const int num_threads : {1, 2, 3}) {
        options.num_threads = num_threads;
        const std::vector<FeatureMatch> matches =
            MatchDescriptors(descriptors1, descriptors2, options);
        EXPECT_EQ(matches, expected) << num1 << " x " << num2 << ", cross_check " << cross_check
                                     << ", threads " << num_threads;
      }
    }
  }
}

TEST(MatchDescriptors, OptionsChangeTheResultLikeTheReference) {
  FeatureDescriptors descriptors1;
  FeatureDescriptors descriptors2;
  MakePair(500, 400, 3, &descriptors1, &descriptors2);
  FeatureMatchingOptions options;
  options.max_ratio = 0.6;
  options.max_distance = 0.3;
  const std::vector<FeatureMatch> strict = MatchDescriptors(descriptors1, descriptors2, options);
  EXPECT_EQ(strict, NaiveMatch(descriptors1, descriptors2, options));
  const std::vector<FeatureMatch> loose = MatchDescriptors(descriptors1, descriptors2, {});
  EXPECT_LT(strict.size(), loose.size());
}

TEST(MatchDescriptors, DuplicateNeighboursAreRejected) {
  std::mt19937 rng(5);
  const FeatureDescriptors descriptors1 = test::RandomDescriptors(1, &rng);
  FeatureDescriptors descriptors2(2, 128);
  descriptors2.row(0) = descriptors1.row(0);
  descriptors2.row(1) = descriptors1.row(0);
  EXPECT_TRUE(MatchDescriptors(descriptors1, descriptors2, {}).empty());
  // With one candidate the second-best distance is acos(0) = pi/2.
  const std::vector<FeatureMatch> single =
      MatchDescriptors(descriptors1, descriptors2.topRows(1), {});
  ASSERT_EQ(single.size(), 1u);
  EXPECT_EQ(single[0], (FeatureMatch{0, 0}));
}

TEST(MatchDescriptors, EmptyInputsAndInvalidOptions) {
  std::mt19937 rng(6);
  const FeatureDescriptors descriptors = test::RandomDescriptors(10, &rng);
  EXPECT_TRUE(MatchDescriptors(descriptors, FeatureDescriptors(0, 128), {}).empty());
  EXPECT_TRUE(MatchDescriptors(FeatureDescriptors(0, 128), descriptors, {}).empty());
  FeatureMatchingOptions options;
  options.max_ratio = 1.5;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(MatchDescriptors(descriptors, descriptors, options), Error);
}

TEST(MatchDescriptors, FilterRemovesPairs) {
  FeatureDescriptors descriptors1;
  FeatureDescriptors descriptors2;
  MakePair(600, 500, 8, &descriptors1, &descriptors2);
  // Allow only pairs with equal index parity; the reference sees the same
  // similarities zeroed.
  const TileFilter parity = [](Eigen::Index row_begin, Eigen::Index col_begin,
                               SimilarityTile tile) {
    for (Eigen::Index r = 0; r < tile.rows(); ++r) {
      for (Eigen::Index c = 0; c < tile.cols(); ++c) {
        if ((row_begin + r + col_begin + c) % 2 != 0) {
          tile(r, c) = 0.0f;
        }
      }
    }
  };
  const std::vector<FeatureMatch> matches =
      MatchDescriptorsFiltered(descriptors1, descriptors2, {}, parity);
  const std::vector<FeatureMatch> expected =
      NaiveMatch(descriptors1, descriptors2, {}, [](int i, int j) { return (i + j) % 2 == 0; });
  ASSERT_GT(matches.size(), 0u);
  EXPECT_EQ(matches, expected);
  EXPECT_NE(matches, MatchDescriptors(descriptors1, descriptors2, {}));
}

TEST(FeatureMatch, MatrixRoundTrip) {
  const std::vector<FeatureMatch> matches = {{0, 5}, {7, 2}, {3, 3}};
  const FeatureMatches matrix = ToMatchMatrix(matches);
  ASSERT_EQ(matrix.rows(), 3);
  EXPECT_EQ(matrix(1, 0), 7u);
  EXPECT_EQ(matrix(1, 1), 2u);
  EXPECT_EQ(FromMatchMatrix(matrix), matches);
}

TEST(DescriptorDistance, MatchesColmapNormalization) {
  EXPECT_FLOAT_EQ(DescriptorDistanceFromDot(512.0f * 512.0f), 0.0f);
  EXPECT_FLOAT_EQ(DescriptorDistanceFromDot(2.0f * 512.0f * 512.0f), 0.0f);
  EXPECT_NEAR(DescriptorDistanceFromDot(0.0f), M_PI / 2, 1e-6);
  EXPECT_NEAR(DescriptorDistanceFromDot(0.5f * 512.0f * 512.0f), M_PI / 3, 1e-6);
}

}  // namespace
}  // namespace anchorloc
