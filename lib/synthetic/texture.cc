#include "synthetic/texture.h"

#include <algorithm>
#include <cmath>

#include "synthetic/random.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

double Clamp01(double value) { return std::min(1.0, std::max(0.0, value)); }

// Exact at both ends (weight 0 gives a, 1 gives b), unlike a + (b - a) * w.
double Mix(double a, double b, double weight) { return (1.0 - weight) * a + weight * b; }

// Quintic fade: C2-continuous interpolation weights, so the noise has no
// visible lattice creases (Perlin, "Improving noise", SIGGRAPH 2002).
double Fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

int64_t FloorToInt(double x) { return static_cast<int64_t>(std::floor(x)); }

int64_t WrapIndex(int64_t index, int64_t period) {
  if (period <= 0) return index;
  const int64_t wrapped = index % period;
  return wrapped < 0 ? wrapped + period : wrapped;
}

// Number of whole cells of about `cell_size` in one period (>= 1).
int64_t CellsPerPeriod(double period, double cell_size) {
  return std::max<int64_t>(1, std::llround(period / cell_size));
}

}  // namespace

double EdgeCoverage(double signed_distance_mm, double edge_width_mm) {
  if (edge_width_mm <= 0.0) return signed_distance_mm < 0.0 ? 1.0 : 0.0;
  return Clamp01(0.5 - signed_distance_mm / edge_width_mm);
}

double ConstantTexture::Albedo(const Eigen::Vector2d&) const { return albedo_; }

bool FbmNoiseOptions::Check() const {
  CHECK_OPTION_GT(cell_size_mm, 0.0);
  CHECK_OPTION_GE(num_octaves, 1);
  CHECK_OPTION_LE(num_octaves, 16);
  CHECK_OPTION_GT(gain, 0.0);
  CHECK_OPTION_GE(contrast, 0.0);
  CHECK_OPTION_GE(u_period_mm, 0.0);
  return true;
}

FbmNoiseTexture::FbmNoiseTexture(const FbmNoiseOptions& options) : options_(options) {
  ThrowIfInvalid(options, "FbmNoiseOptions");
  cell_size_mm_ = options.cell_size_mm;
  if (options.u_period_mm > 0.0) {
    period_cells_ = CellsPerPeriod(options.u_period_mm, options.cell_size_mm);
    cell_size_mm_ = options.u_period_mm / static_cast<double>(period_cells_);
  }
  normalization_ = 0.0;
  double amplitude = 1.0;
  for (int octave = 0; octave < options.num_octaves; ++octave) {
    normalization_ += amplitude;
    amplitude *= options.gain;
  }
}

double FbmNoiseTexture::Noise(const Eigen::Vector2d& uv_mm) const {
  double sum = 0.0;
  double amplitude = 1.0;
  double frequency = 1.0 / cell_size_mm_;
  int64_t period = period_cells_;
  for (int octave = 0; octave < options_.num_octaves; ++octave) {
    const uint64_t octave_seed = HashCombine(options_.seed, octave);
    // A per-octave shift keeps lattice points of different octaves apart.
    const double shift_u = HashToUnit(HashCombine(octave_seed, 11));
    const double shift_v = HashToUnit(HashCombine(octave_seed, 12));
    const double x = uv_mm.x() * frequency + shift_u;
    const double y = uv_mm.y() * frequency + shift_v;
    const int64_t i = FloorToInt(x);
    const int64_t j = FloorToInt(y);
    const double fx = Fade(x - static_cast<double>(i));
    const double fy = Fade(y - static_cast<double>(j));
    const int64_t i0 = WrapIndex(i, period);
    const int64_t i1 = WrapIndex(i + 1, period);
    auto lattice = [&](int64_t ii, int64_t jj) {
      return 2.0 * HashToUnit(HashCell(octave_seed, ii, jj)) - 1.0;
    };
    const double bottom = Mix(lattice(i0, j), lattice(i1, j), fx);
    const double top = Mix(lattice(i0, j + 1), lattice(i1, j + 1), fx);
    sum += amplitude * Mix(bottom, top, fy);
    amplitude *= options_.gain;
    frequency *= 2.0;
    period *= 2;
  }
  return sum / normalization_;
}

double FbmNoiseTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  return Clamp01(options_.mean + options_.contrast * Noise(uv_mm));
}

bool RandomSpotsOptions::Check() const {
  CHECK_OPTION_GT(cell_size_mm, 0.0);
  CHECK_OPTION_GE(probability, 0.0);
  CHECK_OPTION_LE(probability, 1.0);
  CHECK_OPTION_GT(min_radius_mm, 0.0);
  CHECK_OPTION_GE(max_radius_mm, min_radius_mm);
  CHECK_OPTION_LE(max_radius_mm, cell_size_mm);
  CHECK_OPTION_GE(edge_width_mm, 0.0);
  CHECK_OPTION_GE(u_period_mm, 0.0);
  return true;
}

RandomSpotsTexture::RandomSpotsTexture(TexturePtr base, const RandomSpotsOptions& options)
    : base_(std::move(base)), options_(options) {
  if (!base_) ThrowError("RandomSpotsTexture: null base texture");
  ThrowIfInvalid(options, "RandomSpotsOptions");
  cell_size_mm_ = options.cell_size_mm;
  if (options.u_period_mm > 0.0) {
    period_cells_ = CellsPerPeriod(options.u_period_mm, options.cell_size_mm);
    cell_size_mm_ = options.u_period_mm / static_cast<double>(period_cells_);
  }
  // Fitting the cell to the period may shrink it below the largest radius.
  options_.max_radius_mm = std::min(options_.max_radius_mm, cell_size_mm_);
  options_.min_radius_mm = std::min(options_.min_radius_mm, options_.max_radius_mm);
  const double reach = options_.max_radius_mm + options_.edge_width_mm;
  reach_squared_ = reach * reach;
}

double RandomSpotsTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  double albedo = base_->Albedo(uv_mm);
  const int64_t ci = FloorToInt(uv_mm.x() / cell_size_mm_);
  const int64_t cj = FloorToInt(uv_mm.y() / cell_size_mm_);
  // A spot lies inside its cell and is at most one cell wide, so only the
  // 3x3 neighbourhood can reach this point. Fixed order keeps overlaps stable.
  for (int64_t j = cj - 1; j <= cj + 1; ++j) {
    for (int64_t i = ci - 1; i <= ci + 1; ++i) {
      KeyedRandom random(HashCell(options_.seed, WrapIndex(i, period_cells_), j));
      if (random.Uniform() >= options_.probability) continue;
      const double du = uv_mm.x() - (static_cast<double>(i) + random.Uniform()) * cell_size_mm_;
      const double dv = uv_mm.y() - (static_cast<double>(j) + random.Uniform()) * cell_size_mm_;
      const double distance_squared = du * du + dv * dv;
      if (distance_squared > reach_squared_) continue;
      const double radius = Mix(options_.min_radius_mm, options_.max_radius_mm, random.Uniform());
      const double spot_albedo = Mix(options_.min_albedo, options_.max_albedo, random.Uniform());
      const double distance = std::sqrt(distance_squared) - radius;
      const double coverage = EdgeCoverage(distance, options_.edge_width_mm);
      if (coverage > 0.0) albedo = Mix(albedo, spot_albedo, coverage);
    }
  }
  return albedo;
}

bool StripesOptions::Check() const {
  CHECK_OPTION_GT(period_mm, 0.0);
  CHECK_OPTION_GT(duty, 0.0);
  CHECK_OPTION_LT(duty, 1.0);
  CHECK_OPTION_GE(opacity, 0.0);
  CHECK_OPTION_LE(opacity, 1.0);
  CHECK_OPTION_GE(edge_width_mm, 0.0);
  return true;
}

StripesTexture::StripesTexture(TexturePtr base, const StripesOptions& options)
    : base_(std::move(base)), options_(options) {
  if (!base_) ThrowError("StripesTexture: null base texture");
  ThrowIfInvalid(options, "StripesOptions");
}

double StripesTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  const double s =
      uv_mm.x() * std::cos(options_.angle_rad) + uv_mm.y() * std::sin(options_.angle_rad);
  const double period = options_.period_mm;
  const double x = s - period * std::floor(s / period);  // in [0, period)
  const double width = options_.duty * period;
  const double signed_distance =
      x < width ? -std::min(x, width - x) : std::min(x - width, period - x);
  const double coverage = options_.opacity * EdgeCoverage(signed_distance, options_.edge_width_mm);
  return Mix(base_->Albedo(uv_mm), options_.albedo, coverage);
}

bool HoleGridOptions::Check() const {
  CHECK_OPTION_GT(pitch_u_mm, 0.0);
  CHECK_OPTION_GT(pitch_v_mm, 0.0);
  CHECK_OPTION_LE(first_row, last_row);
  CHECK_OPTION_GT(radius_mm, 0.0);
  CHECK_OPTION_GE(rim_width_mm, 0.0);
  CHECK_OPTION_GE(edge_width_mm, 0.0);
  CHECK_OPTION_GE(u_period_mm, 0.0);
  return true;
}

HoleGridTexture::HoleGridTexture(TexturePtr base, const HoleGridOptions& options)
    : base_(std::move(base)), options_(options) {
  if (!base_) ThrowError("HoleGridTexture: null base texture");
  ThrowIfInvalid(options, "HoleGridOptions");
  pitch_u_mm_ = options.pitch_u_mm;
  if (options.u_period_mm > 0.0) {
    pitch_u_mm_ = options.u_period_mm /
                  static_cast<double>(CellsPerPeriod(options.u_period_mm, options.pitch_u_mm));
  }
}

double HoleGridTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  double albedo = base_->Albedo(uv_mm);
  const Eigen::Vector2d local = uv_mm - options_.origin_mm;
  const int64_t row = std::llround(local.y() / options_.pitch_v_mm);
  const double outer_radius = options_.radius_mm + options_.rim_width_mm;
  const double reach = outer_radius + options_.edge_width_mm;
  for (int64_t j = row - 1; j <= row + 1; ++j) {
    if (j < options_.first_row || j > options_.last_row) continue;
    const double shift = (j & 1) != 0 ? options_.stagger * pitch_u_mm_ : 0.0;
    const int64_t column = std::llround((local.x() - shift) / pitch_u_mm_);
    for (int64_t i = column - 1; i <= column + 1; ++i) {
      const double du = local.x() - (shift + static_cast<double>(i) * pitch_u_mm_);
      const double dv = local.y() - static_cast<double>(j) * options_.pitch_v_mm;
      const double distance_squared = du * du + dv * dv;
      if (distance_squared > reach * reach) continue;
      const double distance = std::sqrt(distance_squared);
      if (options_.rim_width_mm > 0.0) {
        albedo = Mix(albedo, options_.rim_albedo,
                     EdgeCoverage(distance - outer_radius, options_.edge_width_mm));
      }
      albedo = Mix(albedo, options_.albedo,
                   EdgeCoverage(distance - options_.radius_mm, options_.edge_width_mm));
    }
  }
  return albedo;
}

DiscDecalTexture::DiscDecalTexture(TexturePtr base, std::vector<DiscDecal> decals,
                                   double edge_width_mm)
    : base_(std::move(base)), decals_(std::move(decals)), edge_width_mm_(edge_width_mm) {
  if (!base_) ThrowError("DiscDecalTexture: null base texture");
  for (const DiscDecal& decal : decals_) {
    if (!(decal.radius_mm > 0.0)) ThrowError("DiscDecalTexture: decal radius must be > 0");
  }
}

double DiscDecalTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  double albedo = base_->Albedo(uv_mm);
  for (const DiscDecal& decal : decals_) {
    const double distance_squared = (uv_mm - decal.center_mm).squaredNorm();
    const double reach = decal.radius_mm + edge_width_mm_;
    if (distance_squared > reach * reach) continue;
    const double distance = std::sqrt(distance_squared) - decal.radius_mm;
    albedo = Mix(albedo, decal.albedo, EdgeCoverage(distance, edge_width_mm_));
  }
  return albedo;
}

RotationalRepeatTexture::RotationalRepeatTexture(TexturePtr inner, int num_copies)
    : inner_(std::move(inner)), num_copies_(num_copies) {
  if (!inner_) ThrowError("RotationalRepeatTexture: null inner texture");
  if (num_copies < 1) ThrowError("RotationalRepeatTexture: num_copies must be >= 1");
}

double RotationalRepeatTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  const double radius = uv_mm.norm();
  if (radius == 0.0) return inner_->Albedo(uv_mm);
  const double wedge = 2.0 * M_PI / num_copies_;
  double angle = std::atan2(uv_mm.y(), uv_mm.x());
  angle -= wedge * std::round(angle / wedge);
  return inner_->Albedo(Eigen::Vector2d(radius * std::cos(angle), radius * std::sin(angle)));
}

}  // namespace anchorloc
