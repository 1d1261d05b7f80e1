// Procedural textures sampled once onto a texel grid and read back with
// bilinear interpolation: the renderer then pays one lookup per ray however
// rich the texture is. The result is still a pure function of uv.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "synthetic/texture.h"

namespace anchorloc {

// Where the texels of a baked texture lie in surface coordinates (mm).
struct BakeGrid {
  enum class Mapping {
    // Texel (i, j) at (u, v) = (u_min + (i + 0.5) du, v_min + (j + 0.5) dv).
    kPlanar,
    // For planar discs and annuli: uv are plane coordinates, the grid axes
    // are the polar angle atan2(v, u) over [-pi, pi) (always periodic) and
    // the radius |uv| over [v_min, v_max]; u_min, u_max are unused.
    kPolar,
  };
  Mapping mapping = Mapping::kPlanar;
  double u_min_mm = 0.0;
  double u_max_mm = 1.0;
  double v_min_mm = 0.0;
  double v_max_mm = 1.0;
  // Texel spacing (mm); kPolar: along the arc at the largest radius. The
  // count along each axis is rounded, so the spacing is fitted to the extent.
  double texel_mm = 0.1;
  // kPlanar: u wraps with period u_max - u_min (e.g. a cylinder's u).
  bool periodic_u = false;
  bool Check() const;
};

// A texture baked onto a BakeGrid; outside the grid's v (or non-periodic u)
// range the edge texels are repeated.
class BakedTexture : public Texture {
 public:
  // Samples `source` at every texel centre on `num_threads` threads (0 = all
  // cores); the texels do not depend on the thread count. Throws
  // anchorloc::Error if the grid is invalid or has more than 2^31 texels.
  BakedTexture(const Texture& source, const BakeGrid& grid, int num_threads = 0);

  // Bilinear interpolation of the texels around uv (kPolar: the angle from
  // a polynomial atan2, within 1e-5 rad).
  double Albedo(const Eigen::Vector2d& uv_mm) const override;

  int num_texels_u() const { return num_u_; }
  int num_texels_v() const { return num_v_; }
  // Surface coordinates (mm) of texel (i, j)'s centre.
  Eigen::Vector2d TexelCenter(int i, int j) const;

 private:
  BakeGrid grid_;
  int num_u_ = 0;
  int num_v_ = 0;
  double u_origin_ = 0.0;  // grid-axis coordinate of the first texel edge
  double du_ = 0.0;        // texel size along the first axis (mm or rad)
  double dv_ = 0.0;
  double inverse_du_ = 0.0;
  double inverse_dv_ = 0.0;
  // Tiles of kTileSize^2 texels, so that the four texels of a lookup and
  // those of neighbouring rays share cache lines whatever the direction of
  // the image rows across the texture.
  static constexpr int kTileSize = 8;
  size_t TexelIndex(int i, int j) const {  // 0 <= i < num_u_, 0 <= j < num_v_
    const unsigned ui = static_cast<unsigned>(i), uj = static_cast<unsigned>(j);
    const size_t tile = static_cast<size_t>(uj / kTileSize) * num_tiles_u_ + ui / kTileSize;
    return tile * (kTileSize * kTileSize) + (uj % kTileSize) * kTileSize + ui % kTileSize;
  }

  int num_tiles_u_ = 0;
  // Albedo in [0, 1] as 16-bit fractions (half the memory of floats).
  std::vector<uint16_t> texels_;
};

}  // namespace anchorloc
