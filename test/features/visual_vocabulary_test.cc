#include "features/visual_vocabulary.h"

#include <random>

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

// Descriptors of `num_images` images, each drawing its 200 rows from 40
// "places" of its own (random 128-byte centres) with noise of +-10: an image's
// copy with other noise shares its words and no other image's.
std::vector<FeatureDescriptors> SyntheticImages(int num_images, uint32_t seed, int noise_seed) {
  std::mt19937 centres_rng(seed);
  std::mt19937 noise_rng(noise_seed);
  std::uniform_int_distribution<int> byte(20, 235);
  std::uniform_int_distribution<int> noise(-10, 10);
  std::vector<FeatureDescriptors> images;
  for (int i = 0; i < num_images; ++i) {
    FeatureDescriptors centres(40, 128);
    for (Eigen::Index k = 0; k < centres.size(); ++k) {
      centres.data()[k] = static_cast<uint8_t>(byte(centres_rng));
    }
    FeatureDescriptors rows(200, 128);
    for (Eigen::Index r = 0; r < rows.rows(); ++r) {
      for (Eigen::Index c = 0; c < 128; ++c) {
        rows(r, c) = static_cast<uint8_t>(centres(r % 40, c) + noise(noise_rng));
      }
    }
    images.push_back(std::move(rows));
  }
  return images;
}

TEST(VisualVocabulary, AnImageRetrievesItsOwnPlaceFirst) {
  const std::vector<FeatureDescriptors> reference = SyntheticImages(30, 1, 2);
  std::vector<const FeatureDescriptors*> pointers;
  for (const FeatureDescriptors& d : reference) pointers.push_back(&d);
  VisualVocabularyOptions options;
  options.branching = 8;
  options.depth = 3;
  const VisualVocabulary vocabulary = VisualVocabulary::Train(pointers, options);
  EXPECT_GT(vocabulary.num_words(), 100);
  EXPECT_LE(vocabulary.num_words(), 512);
  ImageRetrieval retrieval;
  for (size_t i = 0; i < reference.size(); ++i) {
    retrieval.Add(static_cast<image_t>(i + 1), vocabulary.Quantize(reference[i]));
  }
  EXPECT_THROW(retrieval.Query({0}, 5), Error);  // before Finalize
  retrieval.Finalize();
  EXPECT_THROW(retrieval.Add(99, {0}), Error);
  // The same places with new noise: each query's own image first, its score
  // well above the second's.
  const std::vector<FeatureDescriptors> queries = SyntheticImages(30, 1, 3);
  for (size_t i = 0; i < queries.size(); ++i) {
    const auto ranked = retrieval.Query(vocabulary.Quantize(queries[i]), 5);
    ASSERT_FALSE(ranked.empty());
    EXPECT_EQ(ranked[0].first, static_cast<image_t>(i + 1));
    EXPECT_LE(ranked[0].second, 1.0 + 1e-12);
    if (ranked.size() > 1) {
      EXPECT_GT(ranked[0].second, 2.0 * ranked[1].second) << i;
    }
    EXPECT_LE(ranked.size(), 5u);
  }
  // Words are deterministic for a seed.
  const VisualVocabulary again = VisualVocabulary::Train(pointers, options);
  EXPECT_EQ(again.Quantize(queries[0]), vocabulary.Quantize(queries[0]));
}

TEST(VisualVocabulary, BadInputsThrow) {
  VisualVocabularyOptions options;
  EXPECT_THROW(VisualVocabulary::Train({}, options), Error);
  const FeatureDescriptors wrong_width(3, 64);
  EXPECT_THROW(VisualVocabulary::Train({&wrong_width}, options), Error);
  options.branching = 1;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace anchorloc
