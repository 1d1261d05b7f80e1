#include "synthetic/texture.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "util/error.h"

namespace anchorloc {
namespace {

// Albedo differences below this are float noise, not a change of texture.
constexpr double kAlbedoTolerance = 1e-9;

TexturePtr Constant(double albedo) { return std::make_shared<ConstantTexture>(albedo); }

TEST(EdgeCoverage, InsideOutsideAndRim) {
  EXPECT_DOUBLE_EQ(EdgeCoverage(-1.0, 0.2), 1.0);
  EXPECT_DOUBLE_EQ(EdgeCoverage(1.0, 0.2), 0.0);
  EXPECT_DOUBLE_EQ(EdgeCoverage(0.0, 0.2), 0.5);
  EXPECT_DOUBLE_EQ(EdgeCoverage(-0.05, 0.2), 0.75);
  EXPECT_DOUBLE_EQ(EdgeCoverage(-1e-12, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(EdgeCoverage(1e-12, 0.0), 0.0);
}

TEST(FbmNoiseTexture, DeterministicSeededAndInRange) {
  FbmNoiseOptions options;
  options.seed = 7;
  const FbmNoiseTexture a(options);
  const FbmNoiseTexture b(options);
  options.seed = 8;
  const FbmNoiseTexture c(options);
  double sum = 0.0, sum_squared = 0.0;
  int num_different = 0;
  const int kNumSamples = 2000;
  for (int k = 0; k < kNumSamples; ++k) {
    const Eigen::Vector2d uv(0.37 * k - 100.0, 0.61 * k - 250.0);
    const double albedo = a.Albedo(uv);
    EXPECT_EQ(albedo, b.Albedo(uv));  // bit-identical: same seed
    EXPECT_GE(albedo, 0.0);
    EXPECT_LE(albedo, 1.0);
    if (std::abs(albedo - c.Albedo(uv)) > 1e-3) ++num_different;
    sum += albedo;
    sum_squared += albedo * albedo;
  }
  const double mean = sum / kNumSamples;
  const double stddev = std::sqrt(sum_squared / kNumSamples - mean * mean);
  EXPECT_NEAR(mean, options.mean, 0.1);
  EXPECT_GT(stddev, 0.05);  // visibly textured at contrast 0.4
  EXPECT_GT(num_different, kNumSamples * 9 / 10);
}

TEST(FbmNoiseTexture, PeriodicInU) {
  FbmNoiseOptions options;
  options.cell_size_mm = 7.0;  // does not divide the period: it is fitted
  options.u_period_mm = 2.0 * M_PI * 40.0;
  const FbmNoiseTexture texture(options);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d uv(-120.0 + 1.3 * k, -20.0 + 0.7 * k);
    const Eigen::Vector2d shifted = uv + Eigen::Vector2d(options.u_period_mm, 0.0);
    EXPECT_NEAR(texture.Noise(uv), texture.Noise(shifted), kAlbedoTolerance) << k;
  }
  // Not periodic in v.
  int num_different = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d uv(1.3 * k, 0.7 * k);
    const Eigen::Vector2d shifted = uv + Eigen::Vector2d(0.0, options.u_period_mm);
    if (std::abs(texture.Noise(uv) - texture.Noise(shifted)) > 1e-3) ++num_different;
  }
  EXPECT_GT(num_different, 150);
}

TEST(FbmNoiseTexture, RejectsInvalidOptions) {
  FbmNoiseOptions options;
  options.num_octaves = 0;
  EXPECT_THROW(FbmNoiseTexture texture(options), Error);
}

TEST(RandomSpotsTexture, SpotsCoverPartOfTheBaseWithTheirAlbedo) {
  RandomSpotsOptions options;
  options.min_albedo = 0.0;
  options.max_albedo = 0.0;  // black spots on white
  options.edge_width_mm = 0.0;
  const RandomSpotsTexture texture(Constant(1.0), options);
  int num_black = 0, num_white = 0;
  const int kNumSamples = 100 * 100;
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 100; ++j) {
      const double albedo = texture.Albedo(Eigen::Vector2d(1.7 * i, 1.9 * j));
      if (albedo == 0.0) ++num_black;
      if (albedo == 1.0) ++num_white;
    }
  }
  EXPECT_EQ(num_black + num_white, kNumSamples);  // no rim: every sample is one or the other
  // Expected cover: probability * pi * E[r^2] / cell^2 = 0.6 * pi * 3.08 / 64 ~= 0.09.
  EXPECT_GT(num_black, kNumSamples * 5 / 100);
  EXPECT_LT(num_black, kNumSamples * 14 / 100);
}

TEST(RandomSpotsTexture, PeriodicInU) {
  RandomSpotsOptions options;
  options.u_period_mm = 2.0 * M_PI * 30.0;
  const RandomSpotsTexture texture(Constant(0.5), options);
  int num_spot_samples = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector2d uv(0.29 * k - 200.0, 0.13 * k);
    const double albedo = texture.Albedo(uv);
    if (albedo != 0.5) ++num_spot_samples;
    EXPECT_NEAR(albedo, texture.Albedo(uv + Eigen::Vector2d(options.u_period_mm, 0.0)),
                kAlbedoTolerance);
  }
  EXPECT_GT(num_spot_samples, 50);
}

TEST(StripesTexture, AlternatesWithThePeriod) {
  StripesOptions options;
  options.period_mm = 10.0;
  options.duty = 0.3;
  options.albedo = 0.0;
  options.edge_width_mm = 0.0;
  const StripesTexture texture(Constant(1.0), options);
  EXPECT_EQ(texture.Albedo({1.5, 3.0}), 0.0);   // inside [0, 3)
  EXPECT_EQ(texture.Albedo({5.0, -7.0}), 1.0);  // in the gap
  EXPECT_EQ(texture.Albedo({21.5, 0.0}), 0.0);  // next period but one
  EXPECT_EQ(texture.Albedo({-8.5, 0.0}), 0.0);  // negative coordinates
}

TEST(HoleGridTexture, HolesAtTheGridOnlyInItsRows) {
  HoleGridOptions options;
  options.origin_mm = Eigen::Vector2d(5.0, 10.0);
  options.pitch_u_mm = 10.0;
  options.pitch_v_mm = 20.0;
  options.stagger = 0.5;
  options.first_row = 0;
  options.last_row = 2;
  options.radius_mm = 2.0;
  options.albedo = 0.05;
  options.rim_width_mm = 1.0;
  options.rim_albedo = 0.9;
  options.edge_width_mm = 0.0;
  const HoleGridTexture texture(Constant(0.5), options);
  EXPECT_DOUBLE_EQ(texture.Albedo({5.0, 10.0}), 0.05);   // row 0, column 0
  EXPECT_DOUBLE_EQ(texture.Albedo({35.0, 10.0}), 0.05);  // row 0, column 3
  EXPECT_DOUBLE_EQ(texture.Albedo({10.0, 30.0}), 0.05);  // row 1 is staggered by 5
  EXPECT_DOUBLE_EQ(texture.Albedo({5.0, 30.0}), 0.5);    // ... so no hole here
  EXPECT_DOUBLE_EQ(texture.Albedo({7.5, 10.0}), 0.9);    // on the rim
  EXPECT_DOUBLE_EQ(texture.Albedo({5.0, 70.0}), 0.5);    // row 3 does not exist
  EXPECT_DOUBLE_EQ(texture.Albedo({5.0, -10.0}), 0.5);   // row -1 does not exist
}

TEST(HoleGridTexture, PitchFittedToThePeriod) {
  HoleGridOptions options;
  options.pitch_u_mm = 9.0;
  options.u_period_mm = 100.0;  // fitted pitch: 100 / 11
  options.edge_width_mm = 0.0;
  const HoleGridTexture texture(Constant(0.5), options);
  for (int i = 0; i <= 11; ++i) {
    EXPECT_DOUBLE_EQ(texture.Albedo({i * 100.0 / 11.0, 0.0}), options.albedo) << i;
  }
}

TEST(DiscDecalTexture, LaterDecalsPaintOver) {
  const DiscDecalTexture texture(Constant(0.5), {{{0.0, 0.0}, 4.0, 1.0}, {{0.0, 0.0}, 2.0, 0.0}},
                                 0.0);
  EXPECT_DOUBLE_EQ(texture.Albedo({0.0, 0.0}), 0.0);
  EXPECT_DOUBLE_EQ(texture.Albedo({3.0, 0.0}), 1.0);
  EXPECT_DOUBLE_EQ(texture.Albedo({0.0, -5.0}), 0.5);
  EXPECT_THROW(DiscDecalTexture(Constant(0.5), {{{0.0, 0.0}, 0.0, 1.0}}), Error);
}

TEST(RotationalRepeatTexture, IdenticalCopiesAroundTheOrigin) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = 3.0;
  const auto inner = std::make_shared<DiscDecalTexture>(
      std::make_shared<FbmNoiseTexture>(noise), std::vector<DiscDecal>{{{30.0, 0.0}, 4.0, 0.0}});
  const int kCopies = 20;
  const RotationalRepeatTexture texture(inner, kCopies);
  const Eigen::Rotation2Dd step(2.0 * M_PI / kCopies);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector2d uv(20.0 + 0.2 * k, -4.0 + 0.15 * k);
    for (int copy = 1; copy < kCopies; copy += 7) {
      const Eigen::Vector2d rotated = Eigen::Rotation2Dd(copy * 2.0 * M_PI / kCopies) * uv;
      EXPECT_NEAR(texture.Albedo(uv), texture.Albedo(rotated), kAlbedoTolerance);
    }
  }
  // Inside the central wedge the inner texture is unchanged.
  EXPECT_DOUBLE_EQ(texture.Albedo({30.0, 0.0}), 0.0);
  EXPECT_DOUBLE_EQ(texture.Albedo(step * Eigen::Vector2d(30.0, 0.0)), 0.0);
}

}  // namespace
}  // namespace anchorloc
