#include "synthetic/combustor_textures.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

constexpr double kEdgeWidthMm = 0.15;
constexpr double kDegree = M_PI / 180.0;

double Mix(double a, double b, double weight) { return (1.0 - weight) * a + weight * b; }

// `angle` reduced to [-period / 2, period / 2) about `origin`.
double FoldAngle(double angle, double origin, double period) {
  const double offset = angle - origin;
  return offset - period * std::floor(offset / period + 0.5);
}

FbmNoiseOptions SootNoiseOptions(const SootOptions& options) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = options.cell_size_deg;  // the noise runs over (angle in deg, height in mm)
  noise.num_octaves = 2;
  noise.gain = 0.5;
  noise.mean = 0.0;
  noise.contrast = 1.0;
  noise.u_period_mm = 360.0;
  noise.seed = options.seed;
  return noise;
}

// Coverage of a disc of `radius` (mm) at distance `distance` from its centre.
double Disc(double distance, double radius) {
  return EdgeCoverage(distance - radius, kEdgeWidthMm);
}

}  // namespace

ProductTexture::ProductTexture(TexturePtr base, TexturePtr factor)
    : base_(std::move(base)), factor_(std::move(factor)) {
  if (!base_ || !factor_) ThrowError("ProductTexture: null texture");
}

double ProductTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  return base_->Albedo(uv_mm) * factor_->Albedo(uv_mm);
}

PatchTexture::PatchTexture(TexturePtr base, TexturePtr patch, const Eigen::Vector2d& center_mm,
                           double radius_mm, double edge_width_mm)
    : base_(std::move(base)),
      patch_(std::move(patch)),
      center_mm_(center_mm),
      radius_mm_(radius_mm),
      edge_width_mm_(edge_width_mm) {
  if (!base_ || !patch_) ThrowError("PatchTexture: null texture");
  if (!(radius_mm > 0.0)) ThrowError("PatchTexture: radius must be > 0");
}

double PatchTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  const double coverage = EdgeCoverage((uv_mm - center_mm_).norm() - radius_mm_, edge_width_mm_);
  if (coverage <= 0.0) return base_->Albedo(uv_mm);
  if (coverage >= 1.0) return patch_->Albedo(uv_mm);
  return Mix(base_->Albedo(uv_mm), patch_->Albedo(uv_mm), coverage);
}

bool SootOptions::Check() const {
  CHECK_OPTION_GE(strength, 0.0);
  CHECK_OPTION_LE(strength, 1.0);
  CHECK_OPTION_GT(cell_size_deg, 0.0);
  CHECK_OPTION_GE(streak_strength, 0.0);
  CHECK_OPTION_LE(streak_strength, 1.0);
  CHECK_OPTION_GT(streak_width_deg, 0.0);
  CHECK_OPTION_GE(num_swirlers, 1);
  return true;
}

SootTexture::SootTexture(const SootOptions& options, RingCoordinates coordinates, double radius_mm,
                         double height_mm)
    : options_(options),
      coordinates_(coordinates),
      radius_mm_(radius_mm),
      height_mm_(height_mm),
      noise_(SootNoiseOptions(options)) {
  ThrowIfInvalid(options, "SootOptions");
  if (coordinates == RingCoordinates::kCylinder && !(radius_mm > 0.0)) {
    ThrowError("SootTexture: radius must be > 0");
  }
}

double SootTexture::Factor(double angle_rad, double height_mm) const {
  double angle_deg = angle_rad / kDegree;
  angle_deg -= 360.0 * std::floor(angle_deg / 360.0);
  const double soot = 0.5 + 0.5 * std::clamp(noise_.Noise({angle_deg, height_mm}), -1.0, 1.0);
  const double wedge_deg = 360.0 / options_.num_swirlers;
  const double streak_origin =
      options_.swirler_angle_deg +
      options_.streak_slant_deg_per_mm * std::max(0.0, options_.dome_height_mm - height_mm);
  const double delta = FoldAngle(angle_deg, streak_origin, wedge_deg) / options_.streak_width_deg;
  const double streak = std::exp(-delta * delta);
  return (1.0 - options_.strength * soot) * (1.0 - options_.streak_strength * streak);
}

double SootTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  if (coordinates_ == RingCoordinates::kCylinder) {
    return Factor(uv_mm.x() / radius_mm_, uv_mm.y());
  }
  return Factor(std::atan2(uv_mm.y(), uv_mm.x()), height_mm_);
}

bool SwirlerDomeOptions::Check() const {
  CHECK_OPTION_GE(num_swirlers, 1);
  CHECK_OPTION_GT(swirler_circle_radius_mm, 0.0);
  CHECK_OPTION_GT(orifice_radius_mm, 0.0);
  CHECK_OPTION_GT(tip_radius_mm, orifice_radius_mm);
  CHECK_OPTION_GT(vane_inner_radius_mm, tip_radius_mm);
  CHECK_OPTION_GT(cup_radius_mm, vane_inner_radius_mm);
  CHECK_OPTION_GT(cup_rim_radius_mm, cup_radius_mm);
  CHECK_OPTION_GT(cooling_ring_radius_mm, cup_rim_radius_mm);
  CHECK_OPTION_GE(num_vanes, 1);
  CHECK_OPTION_GE(num_cooling_ring_holes, 0);
  CHECK_OPTION_GT(hole_radius_mm, 0.0);
  CHECK_OPTION_GT(hole_row_pitch_mm, 0.0);
  return true;
}

SwirlerDomeTexture::SwirlerDomeTexture(TexturePtr base, const SwirlerDomeOptions& options)
    : base_(std::move(base)), options_(options) {
  if (!base_) ThrowError("SwirlerDomeTexture: null base texture");
  ThrowIfInvalid(options, "SwirlerDomeOptions");
}

Eigen::Vector2d SwirlerDomeTexture::SwirlerCenter(int k) const {
  const double angle =
      options_.first_swirler_angle_deg * kDegree + 2.0 * M_PI * k / options_.num_swirlers;
  return options_.swirler_circle_radius_mm * Eigen::Vector2d(std::cos(angle), std::sin(angle));
}

double SwirlerDomeTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  const SwirlerDomeOptions& o = options_;
  double albedo = base_->Albedo(uv_mm);
  const double radius = uv_mm.norm();
  const double angle = std::atan2(uv_mm.y(), uv_mm.x());
  const double wedge = 2.0 * M_PI / o.num_swirlers;
  const double first = o.first_swirler_angle_deg * kDegree;

  // Rows of holes around the axis; hole counts are multiples of the swirler
  // count so that every wedge is identical.
  for (size_t row = 0; row < o.hole_row_radii_mm.size(); ++row) {
    const double row_radius = o.hole_row_radii_mm[row];
    if (std::abs(radius - row_radius) > o.hole_radius_mm + kEdgeWidthMm) continue;
    const double per_wedge = std::max(1.0, std::round(row_radius * wedge / o.hole_row_pitch_mm));
    const double pitch = wedge / per_wedge;
    const double stagger = (row % 2 == 1) ? 0.5 * pitch : 0.0;
    const double local = FoldAngle(angle, first + stagger, pitch);
    const Eigen::Vector2d offset(radius * std::cos(local) - row_radius, radius * std::sin(local));
    albedo = Mix(albedo, 0.05, Disc(offset.norm(), o.hole_radius_mm));
  }

  // The swirler of this wedge, in its own polar coordinates (d, theta).
  const double local_angle = FoldAngle(angle, first, wedge);
  const Eigen::Vector2d p(radius * std::cos(local_angle) - o.swirler_circle_radius_mm,
                          radius * std::sin(local_angle));
  const double d = p.norm();
  if (d > o.cooling_ring_radius_mm + o.hole_radius_mm + kEdgeWidthMm) return albedo;
  const double theta = std::atan2(p.y(), p.x());
  if (o.num_cooling_ring_holes > 0) {
    const double hole_pitch = 2.0 * M_PI / o.num_cooling_ring_holes;
    const double hole_angle = hole_pitch * std::round(theta / hole_pitch);
    const Eigen::Vector2d hole =
        o.cooling_ring_radius_mm * Eigen::Vector2d(std::cos(hole_angle), std::sin(hole_angle));
    albedo = Mix(albedo, 0.05, Disc((p - hole).norm(), o.hole_radius_mm));
  }
  if (d > o.cup_rim_radius_mm + kEdgeWidthMm) return albedo;
  albedo = Mix(albedo, 0.78, Disc(d, o.cup_rim_radius_mm));    // cup rim
  albedo = Mix(albedo, 0.18, Disc(d, o.cup_radius_mm + 0.4));  // a dark seam inside the rim
  // Vanes: num_vanes bright blades twisted with the radius, dark slots between.
  const double phase =
      (theta + o.vane_twist_rad_per_mm * (d - o.vane_inner_radius_mm)) * o.num_vanes / (2.0 * M_PI);
  const double fraction = phase - std::floor(phase);  // in [0, 1): blade below 0.5
  const double blade_distance = (fraction < 0.5 ? -std::min(fraction, 0.5 - fraction)
                                                : std::min(fraction - 0.5, 1.0 - fraction)) *
                                2.0 * M_PI * std::max(d, 1e-3) / o.num_vanes;
  const double vane = Mix(0.08, 0.7, EdgeCoverage(blade_distance, kEdgeWidthMm));
  albedo = Mix(albedo, vane, Disc(d, o.cup_radius_mm));
  albedo = Mix(albedo, 0.12, Disc(d, o.vane_inner_radius_mm));  // gap around the nozzle
  albedo = Mix(albedo, 0.88, Disc(d, o.tip_radius_mm));         // bright nozzle tip
  albedo = Mix(albedo, 0.04, Disc(d, o.orifice_radius_mm));     // dark orifice
  return albedo;
}

ExitVanesTexture::ExitVanesTexture(TexturePtr base, int num_vanes, double vane_width_mm,
                                   double slant_rad_per_mm, double vane_albedo)
    : base_(std::move(base)),
      num_vanes_(num_vanes),
      vane_width_mm_(vane_width_mm),
      slant_rad_per_mm_(slant_rad_per_mm),
      vane_albedo_(vane_albedo) {
  if (!base_) ThrowError("ExitVanesTexture: null base texture");
  if (num_vanes < 1 || !(vane_width_mm > 0.0)) {
    ThrowError("ExitVanesTexture: need num_vanes >= 1 and vane_width_mm > 0");
  }
}

double ExitVanesTexture::Albedo(const Eigen::Vector2d& uv_mm) const {
  const double radius = uv_mm.norm();
  const double angle = std::atan2(uv_mm.y(), uv_mm.x()) - slant_rad_per_mm_ * radius;
  const double lateral_mm = FoldAngle(angle, 0.0, 2.0 * M_PI / num_vanes_) * radius;
  return Mix(base_->Albedo(uv_mm), vane_albedo_,
             EdgeCoverage(std::abs(lateral_mm) - 0.5 * vane_width_mm_, kEdgeWidthMm));
}

}  // namespace anchorloc
