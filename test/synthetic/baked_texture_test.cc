#include "synthetic/baked_texture.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

// Texels hold 16-bit fractions: a texel reads back within half a step.
constexpr double kQuantization = 0.5 / 65535.0 + 1e-12;

// A smooth albedo whose bilinear interpolation error is known: linear in
// u and v (exact under bilinear interpolation) plus nothing else.
class LinearTexture : public Texture {
 public:
  double Albedo(const Eigen::Vector2d& uv) const override {
    return 0.2 + 0.01 * uv.x() + 0.02 * uv.y();
  }
};

// 0.5 + 0.4 sin(u * 2 pi / period): periodic in u.
class WaveTexture : public Texture {
 public:
  explicit WaveTexture(double period) : period_(period) {}
  double Albedo(const Eigen::Vector2d& uv) const override {
    return 0.5 + 0.4 * std::sin(2.0 * M_PI * uv.x() / period_);
  }

 private:
  double period_;
};

TEST(BakedTexture, TexelCentresHoldTheSourceAndBilinearIsExactOnLinearAlbedo) {
  const LinearTexture source;
  BakeGrid grid;
  grid.u_min_mm = 0.0;
  grid.u_max_mm = 20.0;
  grid.v_min_mm = -5.0;
  grid.v_max_mm = 5.0;
  grid.texel_mm = 0.5;
  const BakedTexture baked(source, grid, 1);
  EXPECT_EQ(baked.num_texels_u(), 40);
  EXPECT_EQ(baked.num_texels_v(), 20);
  for (int j = 0; j < 20; j += 3) {
    for (int i = 0; i < 40; i += 7) {
      const Eigen::Vector2d uv = baked.TexelCenter(i, j);
      EXPECT_NEAR(baked.Albedo(uv), source.Albedo(uv), kQuantization);
    }
  }
  // Between texel centres the interpolation of a linear function is exact
  // (up to the 16-bit steps of the four texels).
  for (const Eigen::Vector2d uv : {Eigen::Vector2d(3.37, 1.21), Eigen::Vector2d(11.9, -3.6)}) {
    EXPECT_NEAR(baked.Albedo(uv), source.Albedo(uv), kQuantization);
  }
  // Outside the grid the edge texels repeat.
  EXPECT_NEAR(baked.Albedo({-3.0, 0.0}), baked.Albedo({0.25, 0.0}), 1e-12);
  EXPECT_NEAR(baked.Albedo({5.0, 9.0}), baked.Albedo({5.0, 4.75}), 1e-12);
}

TEST(BakedTexture, PeriodicUWrapsWithoutSeam) {
  const double period = 2.0 * M_PI * 10.0;
  const WaveTexture source(period);
  BakeGrid grid;
  grid.u_min_mm = -0.5 * period;
  grid.u_max_mm = 0.5 * period;
  grid.v_min_mm = 0.0;
  grid.v_max_mm = 1.0;
  grid.texel_mm = 0.05;
  grid.periodic_u = true;
  const BakedTexture baked(source, grid, 2);
  // Bilinear error of a sine: at most h^2 / 8 * max|f''| = (0.05)^2 / 8 * 0.4 (2 pi / P)^2.
  const double bound = 0.05 * 0.05 / 8.0 * 0.4 * std::pow(2.0 * M_PI / period, 2) + kQuantization;
  for (double u = -0.6 * period; u < 0.6 * period; u += 0.37) {
    EXPECT_NEAR(baked.Albedo({u, 0.5}), source.Albedo({u, 0.5}), bound) << u;
  }
  // Across the seam (u = +-P/2) values are continuous.
  EXPECT_NEAR(baked.Albedo({0.5 * period - 1e-9, 0.5}), baked.Albedo({-0.5 * period + 1e-9, 0.5}),
              1e-6);
}

TEST(BakedTexture, PolarGridFollowsAngleAndRadius) {
  // Albedo as a function of radius only, then of angle only.
  class RadialTexture : public Texture {
   public:
    double Albedo(const Eigen::Vector2d& uv) const override { return 0.01 * uv.norm(); }
  };
  BakeGrid grid;
  grid.mapping = BakeGrid::Mapping::kPolar;
  grid.v_min_mm = 10.0;
  grid.v_max_mm = 60.0;
  grid.texel_mm = 0.2;
  const BakedTexture radial(RadialTexture(), grid, 2);
  for (const double angle : {-3.1, -1.0, 0.0, 0.5, 2.9}) {
    const Eigen::Vector2d uv = 33.3 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    // Linear in the radius: exact up to quantization and the 1e-5 rad atan2.
    EXPECT_NEAR(radial.Albedo(uv), 0.333, 1e-4) << angle;
  }
  EXPECT_EQ(radial.num_texels_v(), 250);
  EXPECT_EQ(radial.num_texels_u(), static_cast<int>(std::round(2.0 * M_PI * 60.0 / 0.2)));
}

TEST(BakedTexture, SameTexelsForAnyThreadCount) {
  const WaveTexture source(7.0);
  BakeGrid grid;
  grid.u_max_mm = 30.0;
  grid.v_max_mm = 10.0;
  grid.texel_mm = 0.1;
  const BakedTexture one(source, grid, 1);
  const BakedTexture three(source, grid, 3);
  for (double u = 0.0; u < 30.0; u += 0.173) {
    EXPECT_EQ(one.Albedo({u, 3.3}), three.Albedo({u, 3.3}));
  }
}

TEST(BakedTexture, RejectsInvalidGrids) {
  const LinearTexture source;
  BakeGrid grid;
  grid.u_max_mm = 0.0;  // empty u range
  EXPECT_THROW(BakedTexture(source, grid), Error);
  grid = BakeGrid();
  grid.texel_mm = 0.0;
  EXPECT_THROW(BakedTexture(source, grid), Error);
  grid = BakeGrid();
  grid.mapping = BakeGrid::Mapping::kPolar;
  grid.v_min_mm = -1.0;  // negative radius
  EXPECT_THROW(BakedTexture(source, grid), Error);
}

}  // namespace
}  // namespace anchorloc
