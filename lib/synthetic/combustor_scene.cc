#include "synthetic/combustor_scene.h"

#include <cmath>
#include <memory>

#include "synthetic/baked_texture.h"
#include "synthetic/combustor_textures.h"
#include "synthetic/random.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

constexpr double kDegree = M_PI / 180.0;
constexpr double kPanelHeightMm = 20.0;      // liner panels between seams
constexpr double kPortPlateRadiusMm = 24.0;  // the distinctive patch around the port

// The smooth liner and dome metal: fine low-contrast noise times a faint
// coarse mottling, periodic in u when u_period_mm > 0.
TexturePtr MetalTexture(const CombustorOptions& options, uint64_t seed, double u_period_mm) {
  FbmNoiseOptions fine;
  fine.cell_size_mm = options.texture_cell_mm;
  fine.num_octaves = 3;
  fine.gain = 0.6;
  fine.mean = options.metal_albedo;
  fine.contrast = options.texture_contrast;
  fine.u_period_mm = u_period_mm;
  fine.seed = HashCombine(seed, 1);
  FbmNoiseOptions coarse;
  coarse.cell_size_mm = 25.0;
  coarse.num_octaves = 2;
  coarse.mean = 0.94;
  coarse.contrast = 0.06;
  coarse.u_period_mm = u_period_mm;
  coarse.seed = HashCombine(seed, 2);
  TexturePtr metal = std::make_shared<ProductTexture>(std::make_shared<FbmNoiseTexture>(fine),
                                                      std::make_shared<FbmNoiseTexture>(coarse));
  if (options.deposit_density_per_cm2 <= 0.0 || options.deposit_contrast <= 0.0) return metal;
  // One candidate spot per 4 mm cell; the probability sets the density.
  RandomSpotsOptions deposits;
  deposits.cell_size_mm = 4.0;
  deposits.probability = std::min(1.0, options.deposit_density_per_cm2 * 0.16);
  deposits.min_radius_mm = 0.3;
  deposits.max_radius_mm = 1.2;
  deposits.min_albedo = std::max(0.0, options.metal_albedo - options.deposit_contrast);
  deposits.max_albedo = std::min(1.0, options.metal_albedo + options.deposit_contrast);
  deposits.edge_width_mm = 0.25;
  deposits.u_period_mm = u_period_mm;
  deposits.seed = HashCombine(seed, 3);
  return std::make_shared<RandomSpotsTexture>(metal, deposits);
}

SootOptions MakeSootOptions(const CombustorOptions& options) {
  SootOptions soot;
  soot.strength = options.soot_strength;
  soot.streak_strength = options.streak_strength;
  soot.num_swirlers = options.num_swirlers;
  soot.swirler_angle_deg = 180.0 / options.num_swirlers;  // swirlers sit mid-sector
  soot.dome_height_mm = options.height_mm;
  soot.seed = HashCombine(options.seed, 50);
  return soot;
}

// The port plate around the insert point: speckled, engraved metal with a
// boss, an opening and five bolts at irregular angles; unique in the scene.
TexturePtr PortPlateTexture(const CombustorOptions& options, const Eigen::Vector2d& center) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = 3.0;
  noise.num_octaves = 3;
  noise.mean = 0.6;
  noise.contrast = 0.15;
  noise.seed = HashCombine(options.seed, 60);
  RandomSpotsOptions spots;
  spots.cell_size_mm = 2.5;
  spots.probability = 0.55;
  spots.min_radius_mm = 0.3;
  spots.max_radius_mm = 1.0;
  spots.min_albedo = 0.1;
  spots.max_albedo = 0.9;
  spots.seed = HashCombine(options.seed, 61);
  const TexturePtr speckled =
      std::make_shared<RandomSpotsTexture>(std::make_shared<FbmNoiseTexture>(noise), spots);
  std::vector<DiscDecal> decals = {
      {center, 16.0, 0.3},   // plate edge groove
      {center, 15.3, 0.72},  // plate
      {center, 9.6, 0.15},   // groove around the boss
      {center, 9.0, 0.85},   // boss
      {center, 5.0, 0.04},   // the opening
  };
  for (const double angle_deg : {17.0, 88.0, 151.0, 236.0, 301.0}) {
    const Eigen::Vector2d bolt = center + 12.3 * Eigen::Vector2d(std::cos(angle_deg * kDegree),
                                                                 std::sin(angle_deg * kDegree));
    decals.push_back({bolt, 1.7, 0.9});
    decals.push_back({bolt, 0.7, 0.1});
  }
  // An asymmetric tag beside the boss (an engraved part number).
  decals.push_back({center + Eigen::Vector2d(-19.0, 6.0), 2.5, 0.08});
  decals.push_back({center + Eigen::Vector2d(-18.0, -7.0), 1.5, 0.92});
  const TexturePtr plate = std::make_shared<DiscDecalTexture>(speckled, decals, 0.15);
  return plate;
}

// A liner: panels with seams, two rows of effusion holes per panel, a row
// of dilution holes (2 per swirler), all identical around the ring; soot on top.
TexturePtr LinerTexture(const CombustorOptions& options, double radius_mm, uint64_t seed,
                        bool with_port) {
  const double circumference = 2.0 * M_PI * radius_mm;
  TexturePtr texture = MetalTexture(options, seed, circumference);
  StripesOptions seams;
  seams.period_mm = kPanelHeightMm;
  seams.duty = 0.6 / kPanelHeightMm;
  seams.angle_rad = 0.5 * M_PI;  // lines of constant height
  seams.albedo = 0.12;
  seams.opacity = 0.7;
  seams.edge_width_mm = 0.3;
  texture = std::make_shared<StripesTexture>(texture, seams);
  const int holes_per_sector =
      std::max(1, static_cast<int>(std::lround(circumference / options.num_swirlers /
                                               options.cooling_hole_pitch_mm)));
  const double sector_origin = radius_mm * (-M_PI);  // any fixed u; sectors repeat from it
  for (double panel = 0.0; panel + 10.0 <= options.height_mm; panel += kPanelHeightMm) {
    HoleGridOptions holes;
    holes.origin_mm = Eigen::Vector2d(sector_origin, panel + 4.0);
    holes.pitch_u_mm = circumference / (holes_per_sector * options.num_swirlers);
    holes.pitch_v_mm = 5.0;
    holes.stagger = 0.5;
    holes.first_row = 0;
    holes.last_row = 1;
    holes.radius_mm = options.cooling_hole_radius_mm;
    holes.albedo = 0.04;
    holes.rim_width_mm = 0.25;
    holes.rim_albedo = 0.7;
    holes.u_period_mm = circumference;
    texture = std::make_shared<HoleGridTexture>(texture, holes);
  }
  HoleGridOptions dilution;
  dilution.origin_mm = Eigen::Vector2d(0.0, options.dilution_hole_height_mm);
  dilution.pitch_u_mm = circumference / (2 * options.num_swirlers);
  dilution.pitch_v_mm = 100.0;  // one row: the pitch only has to exceed the hole
  dilution.first_row = 0;
  dilution.last_row = 0;
  dilution.radius_mm = options.dilution_hole_radius_mm;
  dilution.albedo = 0.03;
  dilution.rim_width_mm = 1.2;
  dilution.rim_albedo = 0.75;
  dilution.u_period_mm = circumference;
  texture = std::make_shared<HoleGridTexture>(texture, dilution);
  if (with_port) {
    const Eigen::Vector2d port(radius_mm * options.port_angle_deg * kDegree,
                               options.port_height_mm);
    texture = std::make_shared<PatchTexture>(texture, PortPlateTexture(options, port), port,
                                             kPortPlateRadiusMm);
  }
  return std::make_shared<ProductTexture>(
      texture, std::make_shared<SootTexture>(MakeSootOptions(options), RingCoordinates::kCylinder,
                                             radius_mm, options.height_mm));
}

SwirlerDomeOptions MakeDomeOptions(const CombustorOptions& options) {
  SwirlerDomeOptions dome;
  dome.num_swirlers = options.num_swirlers;
  dome.swirler_circle_radius_mm = 0.5 * (options.inner_radius_mm + options.outer_radius_mm);
  dome.first_swirler_angle_deg = 180.0 / options.num_swirlers;
  // Shrink the swirler to fit its sector (and the annulus) with a 1 mm margin.
  const double room = std::min(dome.swirler_circle_radius_mm * M_PI / options.num_swirlers,
                               0.5 * (options.outer_radius_mm - options.inner_radius_mm)) -
                      1.0;
  const double scale = std::min(1.0, room / (dome.cooling_ring_radius_mm + dome.hole_radius_mm));
  for (double* radius : {&dome.orifice_radius_mm, &dome.tip_radius_mm, &dome.vane_inner_radius_mm,
                         &dome.cup_radius_mm, &dome.cup_rim_radius_mm, &dome.cooling_ring_radius_mm,
                         &dome.hole_radius_mm}) {
    *radius *= scale;
  }
  dome.hole_radius_mm = std::max(dome.hole_radius_mm, 0.3);
  const double ri = options.inner_radius_mm, ro = options.outer_radius_mm;
  dome.hole_row_radii_mm = {ri + 4.0, ri + 8.0, ro - 8.0, ro - 4.0};
  dome.hole_radius_mm = std::min(dome.hole_radius_mm, options.cooling_hole_radius_mm);
  return dome;
}

std::shared_ptr<BakedTexture> BakeCylinder(const Texture& texture, double radius_mm,
                                           const CombustorOptions& options) {
  BakeGrid grid;
  grid.u_min_mm = -M_PI * radius_mm;
  grid.u_max_mm = M_PI * radius_mm;
  grid.v_min_mm = 0.0;
  grid.v_max_mm = options.height_mm;
  grid.periodic_u = true;
  grid.texel_mm = options.texel_mm;
  return std::make_shared<BakedTexture>(texture, grid, options.num_threads);
}

std::shared_ptr<BakedTexture> BakeRing(const Texture& texture, double texel_mm,
                                       const CombustorOptions& options) {
  BakeGrid grid;
  grid.mapping = BakeGrid::Mapping::kPolar;
  grid.v_min_mm = options.inner_radius_mm;
  grid.v_max_mm = options.outer_radius_mm;
  grid.texel_mm = texel_mm;
  return std::make_shared<BakedTexture>(texture, grid, options.num_threads);
}

}  // namespace

bool CombustorOptions::Check() const {
  const double port_reach = outer_radius_mm - probe_length_mm;
  CHECK_OPTION_GT(inner_radius_mm, 0.0);
  CHECK_OPTION_GT(outer_radius_mm, inner_radius_mm + 20.0);
  CHECK_OPTION_GE(height_mm, 30.0);
  CHECK_OPTION_GE(num_swirlers, 1);
  CHECK_OPTION_LE(num_swirlers, 360);
  CHECK_OPTION_GT(cooling_hole_pitch_mm, 0.0);
  CHECK_OPTION_GT(cooling_hole_radius_mm, 0.0);
  CHECK_OPTION(2.0 * cooling_hole_radius_mm < cooling_hole_pitch_mm, cooling_hole_radius_mm,
               StrCat("be < half of cooling_hole_pitch_mm (", cooling_hole_pitch_mm,
                      "), so that the holes do not touch"));
  CHECK_OPTION_GT(dilution_hole_radius_mm, 0.0);
  CHECK_OPTION_GE(metal_albedo, 0.0);
  CHECK_OPTION_LE(metal_albedo, 1.0);
  CHECK_OPTION_GE(texture_contrast, 0.0);
  CHECK_OPTION_GT(texture_cell_mm, 0.0);
  CHECK_OPTION_GE(deposit_density_per_cm2, 0.0);
  CHECK_OPTION_LE(deposit_density_per_cm2, 6.25);
  CHECK_OPTION_GE(deposit_contrast, 0.0);
  CHECK_OPTION_GE(soot_strength, 0.0);
  CHECK_OPTION_LE(soot_strength, 1.0);
  CHECK_OPTION_GE(streak_strength, 0.0);
  CHECK_OPTION_LE(streak_strength, 1.0);
  CHECK_OPTION(port_height_mm - kPortPlateRadiusMm >= 0.0, port_height_mm,
               StrCat("be >= the port plate radius (", kPortPlateRadiusMm, " mm)"));
  CHECK_OPTION(port_height_mm + kPortPlateRadiusMm <= height_mm, port_height_mm,
               StrCat("be <= height_mm (", height_mm, ") minus the port plate radius (",
                      kPortPlateRadiusMm, " mm)"));
  CHECK_OPTION_GT(probe_length_mm, 0.0);
  CHECK_OPTION_GT(probe_radius_mm, 0.0);
  CHECK_OPTION(port_reach > inner_radius_mm, probe_length_mm,
               StrCat("be < outer_radius_mm - inner_radius_mm (", outer_radius_mm - inner_radius_mm,
                      "), so that the probe does not reach the inner liner"));
  CHECK_OPTION_GT(texel_mm, 0.0);
  CHECK_OPTION_LE(texel_mm, 1.0);
  CHECK_OPTION_GE(num_threads, 0);
  return true;
}

CombustorScene MakeCombustorScene(const CombustorOptions& options) {
  ThrowIfInvalid(options, "CombustorOptions");
  CombustorScene combustor;
  SyntheticScene& scene = combustor.scene;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const double ri = options.inner_radius_mm, ro = options.outer_radius_mm;
  const double height = options.height_mm;
  // Every part's frame has u along world x and normal +z (or the axis), so
  // plane and cylinder coordinates share the world's ring angle.
  const SurfaceFrame axis_frame = SurfaceFrame::FromNormal(Eigen::Vector3d::Zero(), z, x);

  combustor.outer_liner = scene.AddSurface(std::make_shared<CylinderSurface>(
      axis_frame, ro, 0.0, height, CylinderSide::kInside,
      BakeCylinder(*LinerTexture(options, ro, HashCombine(options.seed, 10), true), ro, options)));
  combustor.inner_liner = scene.AddSurface(std::make_shared<CylinderSurface>(
      axis_frame, ri, 0.0, height, CylinderSide::kOutside,
      BakeCylinder(*LinerTexture(options, ri, HashCombine(options.seed, 11), false), ri, options)));

  const SwirlerDomeOptions dome_options = MakeDomeOptions(options);
  const auto dome_texture = std::make_shared<SwirlerDomeTexture>(
      MetalTexture(options, HashCombine(options.seed, 12), 0.0), dome_options);
  const ProductTexture sooty_dome(
      dome_texture, std::make_shared<SootTexture>(MakeSootOptions(options), RingCoordinates::kPlane,
                                                  0.0, height));
  const SurfaceFrame dome_frame = SurfaceFrame::FromNormal(height * z, z, x);
  combustor.dome = scene.AddSurface(std::make_shared<AnnulusSurface>(
      dome_frame, ri, ro, BakeRing(sooty_dome, options.texel_mm, options)));

  FbmNoiseOptions exit_noise;
  exit_noise.cell_size_mm = 4.0;
  exit_noise.mean = 0.2;
  exit_noise.contrast = 0.08;
  exit_noise.seed = HashCombine(options.seed, 13);
  const ExitVanesTexture exit_texture(std::make_shared<FbmNoiseTexture>(exit_noise),
                                      2 * options.num_swirlers, 2.5, 0.004, 0.55);
  combustor.exit = scene.AddSurface(std::make_shared<AnnulusSurface>(
      axis_frame, ri, ro, BakeRing(exit_texture, 2.0 * options.texel_mm, options)));

  // The guide tube: from just behind the port's wall out along the inward
  // radial direction, with a darker tip cap.
  const double port_angle = options.port_angle_deg * kDegree;
  const Eigen::Vector3d radial(std::cos(port_angle), std::sin(port_angle), 0.0);
  combustor.insert_point = ro * radial + options.port_height_mm * z;
  {
    FbmNoiseOptions sheath_noise;
    sheath_noise.cell_size_mm = 2.0;
    sheath_noise.mean = 0.55;
    sheath_noise.contrast = 0.2;
    sheath_noise.seed = HashCombine(options.seed, 70);
    StripesOptions braid;
    braid.period_mm = 1.5;
    braid.duty = 0.45;
    braid.angle_rad = 0.9;
    braid.albedo = 0.2;
    braid.opacity = 0.7;
    const TexturePtr sheath =
        std::make_shared<StripesTexture>(std::make_shared<FbmNoiseTexture>(sheath_noise), braid);
    const SurfaceFrame tube_frame = SurfaceFrame::FromNormal(combustor.insert_point, -radial, z);
    combustor.probe_tube = scene.AddSurface(
        std::make_shared<CylinderSurface>(tube_frame, options.probe_radius_mm, -2.0,
                                          options.probe_length_mm, CylinderSide::kOutside, sheath));
    const std::vector<DiscDecal> tip_decals = {{{0.0, 0.0}, 0.75 * options.probe_radius_mm, 0.8},
                                               {{0.0, 0.0}, 0.45 * options.probe_radius_mm, 0.05}};
    const SurfaceFrame tip_frame = SurfaceFrame::FromNormal(
        combustor.insert_point - options.probe_length_mm * radial, -radial, z);
    combustor.probe_tip = scene.AddSurface(std::make_shared<AnnulusSurface>(
        tip_frame, 0.0, options.probe_radius_mm,
        std::make_shared<DiscDecalTexture>(std::make_shared<ConstantTexture>(0.35), tip_decals)));
  }
  // Points on the port's boss ring (radius 7 mm: between the opening and the
  // groove), on the liner around the tube.
  const auto& outer = scene.GetSurface(combustor.outer_liner);
  const Eigen::Vector2d port_uv = outer.SurfaceCoordinates(combustor.insert_point);
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * M_PI * k / 8;
    combustor.insert_point_ring.push_back(
        outer.PointAt(port_uv + 7.0 * Eigen::Vector2d(std::cos(a), std::sin(a))));
  }
  const SurfaceFrame plain_dome_frame = dome_frame;
  for (int k = 0; k < options.num_swirlers; ++k) {
    SceneLandmark landmark;
    landmark.name = "swirler_" + std::to_string(k);
    const Eigen::Vector2d uv = dome_texture->SwirlerCenter(k);
    landmark.center = plain_dome_frame.origin + uv.x() * plain_dome_frame.u_axis +
                      uv.y() * plain_dome_frame.v_axis;
    landmark.radius_mm = dome_options.orifice_radius_mm;
    landmark.ring_radius_mm = dome_options.tip_radius_mm;
    landmark.surface_index = combustor.dome;
    combustor.landmarks.push_back(landmark);
  }
  return combustor;
}

bool PointVisibleFrom(const SyntheticScene& scene, const Eigen::Vector3d& eye,
                      const Eigen::Vector3d& point, int surface_index, double tolerance_mm) {
  const Eigen::Vector3d offset = point - eye;
  const double distance = offset.norm();
  if (!(distance > 0.0)) return false;
  Ray ray;
  ray.origin = eye;
  ray.direction = offset / distance;
  const std::optional<SurfaceHit> hit = scene.Intersect(ray);
  return hit && hit->surface_index == surface_index && (hit->point - point).norm() <= tolerance_mm;
}

}  // namespace anchorloc
