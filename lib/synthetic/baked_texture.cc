#include "synthetic/baked_texture.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

constexpr double kTexelScale = 65535.0;

// atan2 to within 1e-5 rad from a degree-7 odd polynomial on [0, 1]
// (Rajan et al., "Efficient approximations for the arctangent function",
// IEEE Signal Processing Magazine 2006), folded to all octants. Texture
// lookups need no more, and libm's atan2 was a tenth of the render time.
double FastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double largest = std::max(ax, ay);
  if (largest == 0.0) return 0.0;
  const double a = std::min(ax, ay) / largest;
  const double s = a * a;
  double angle = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) angle = 0.5 * M_PI - angle;
  if (x < 0.0) angle = M_PI - angle;
  return y < 0.0 ? -angle : angle;
}

}  // namespace

bool BakeGrid::Check() const {
  CHECK_OPTION(mapping == Mapping::kPolar || u_max_mm > u_min_mm, u_max_mm,
               "be > u_min_mm unless the mapping is kPolar");
  CHECK_OPTION_GT(v_max_mm, v_min_mm);
  CHECK_OPTION(mapping != Mapping::kPolar || v_min_mm >= 0.0, v_min_mm,
               "be >= 0.0 for the kPolar mapping (it is a radius)");
  CHECK_OPTION_GT(texel_mm, 0.0);
  return true;
}

BakedTexture::BakedTexture(const Texture& source, const BakeGrid& grid, int num_threads)
    : grid_(grid) {
  ThrowIfInvalid(grid, "BakeGrid");
  const double u_extent = grid.mapping == BakeGrid::Mapping::kPolar ? 2.0 * M_PI * grid.v_max_mm
                                                                    : grid.u_max_mm - grid.u_min_mm;
  const double v_extent = grid.v_max_mm - grid.v_min_mm;
  const double count_u = std::max(1.0, std::round(u_extent / grid.texel_mm));
  const double count_v = std::max(1.0, std::round(v_extent / grid.texel_mm));
  if (count_u * count_v > 2147483647.0) ThrowError("BakeGrid: too many texels");
  num_u_ = static_cast<int>(count_u);
  num_v_ = static_cast<int>(count_v);
  if (grid.mapping == BakeGrid::Mapping::kPolar) {
    u_origin_ = -M_PI;
    du_ = 2.0 * M_PI / num_u_;
  } else {
    u_origin_ = grid.u_min_mm;
    du_ = u_extent / num_u_;
  }
  dv_ = v_extent / num_v_;
  inverse_du_ = 1.0 / du_;
  inverse_dv_ = 1.0 / dv_;
  num_tiles_u_ = (num_u_ + kTileSize - 1) / kTileSize;
  const int num_tiles_v = (num_v_ + kTileSize - 1) / kTileSize;
  texels_.resize(static_cast<size_t>(num_tiles_u_) * num_tiles_v * kTileSize * kTileSize);
  if (num_threads <= 0)
    num_threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::atomic<int> next_row{0};
  auto worker = [&]() {
    for (int j = next_row++; j < num_v_; j = next_row++) {
      for (int i = 0; i < num_u_; ++i) {
        const double albedo = std::clamp(source.Albedo(TexelCenter(i, j)), 0.0, 1.0);
        texels_[TexelIndex(i, j)] = static_cast<uint16_t>(std::lround(albedo * kTexelScale));
      }
    }
  };
  std::vector<std::thread> threads;
  for (int k = 1; k < std::min(num_threads, num_v_); ++k) threads.emplace_back(worker);
  worker();
  for (std::thread& thread : threads) thread.join();
}

Eigen::Vector2d BakedTexture::TexelCenter(int i, int j) const {
  const double a = u_origin_ + (i + 0.5) * du_;
  const double b = grid_.v_min_mm + (j + 0.5) * dv_;
  if (grid_.mapping == BakeGrid::Mapping::kPolar) {
    return Eigen::Vector2d(b * std::cos(a), b * std::sin(a));
  }
  return Eigen::Vector2d(a, b);
}

double BakedTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  double a = uv_mm.x();
  double b = uv_mm.y();
  bool periodic = grid_.periodic_u;
  if (grid_.mapping == BakeGrid::Mapping::kPolar) {
    a = FastAtan2(uv_mm.y(), uv_mm.x());
    b = uv_mm.norm();
    periodic = true;
  }
  // Texel centres sit at half-integer grid coordinates.
  const double x = (a - u_origin_) * inverse_du_ - 0.5;
  const double y = (b - grid_.v_min_mm) * inverse_dv_ - 0.5;
  const double x_floor = std::floor(x);
  const double y_floor = std::floor(y);
  const double fx = x - x_floor;
  const double fy = y - y_floor;
  int i0 = static_cast<int>(std::clamp(x_floor, -1e9, 1e9));
  int i1 = i0 + 1;
  if (periodic) {
    // u lies within a period or two of the grid (a cylinder's u is in
    // (-pi r, pi r]), so a few subtractions beat an integer division.
    while (i0 < 0) i0 += num_u_;
    while (i0 >= num_u_) i0 -= num_u_;
    i1 = i0 + 1 == num_u_ ? 0 : i0 + 1;
  } else {
    i0 = std::clamp(i0, 0, num_u_ - 1);
    i1 = std::clamp(i1, 0, num_u_ - 1);
  }
  const int y_index = static_cast<int>(std::clamp(y_floor, -1.0, static_cast<double>(num_v_)));
  const int j0 = std::clamp(y_index, 0, num_v_ - 1);
  const int j1 = std::clamp(y_index + 1, 0, num_v_ - 1);
  const double bottom = (1.0 - fx) * texels_[TexelIndex(i0, j0)] + fx * texels_[TexelIndex(i1, j0)];
  const double top = (1.0 - fx) * texels_[TexelIndex(i0, j1)] + fx * texels_[TexelIndex(i1, j1)];
  return ((1.0 - fy) * bottom + fy * top) * (1.0 / kTexelScale);
}

}  // namespace anchorloc
