// An annular combustion chamber of a jet engine, the borescope inspection
// scene of Taira et al. (the paper's test case): the annulus between an inner
// and an outer liner, closed by a dome carrying identical fuel-nozzle
// swirlers and by the exit to the turbine; rows of identical cooling holes,
// smooth low-contrast metal, slowly varying soot, and one distinctive insert
// point (the probe port with its guide tube). Millimetres; the engine axis
// is world z, the exit plane z = 0, the dome z = height_mm.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "synthetic/synthetic_scene.h"

namespace anchorloc {

struct CombustorOptions {
  // Geometry (mm).
  double inner_radius_mm = 100.0;
  double outer_radius_mm = 160.0;
  double height_mm = 80.0;
  // Repetition: identical swirlers on the dome (the liners carry 2 dilution
  // holes per swirler, the exit 2 vanes per swirler).
  int num_swirlers = 20;
  // Effusion cooling holes along each liner row: pitch (fitted so that each
  // swirler sector holds a whole number) and radius (mm).
  double cooling_hole_pitch_mm = 10.0;
  double cooling_hole_radius_mm = 0.6;
  double dilution_hole_radius_mm = 4.0;
  double dilution_hole_height_mm = 34.0;
  // Metal: mean albedo and the amplitude (albedo units) and coarsest cell
  // (mm) of its fine noise: what SIFT can tell places apart by.
  double metal_albedo = 0.5;
  double texture_contrast = 0.15;
  double texture_cell_mm = 2.0;
  // Deposits and pits: small spots (0.3 to 1.2 mm) of random albedo within
  // deposit_contrast of the metal, deposit_density per cm^2 of wall; what
  // lets SIFT tell one cooling hole from the next nearby.
  double deposit_density_per_cm2 = 1.5;
  double deposit_contrast = 0.25;
  // Slow soot field (largest albedo loss) and hot streaks behind each swirler.
  double soot_strength = 0.3;
  double streak_strength = 0.12;
  // The insert point: a port in the outer liner at this ring angle and
  // height, with a guide tube reaching into the annulus.
  double port_angle_deg = 0.0;
  double port_height_mm = 55.0;
  double probe_length_mm = 22.0;
  double probe_radius_mm = 3.0;
  // Textures are baked onto grids of this texel size (mm); the exit plane,
  // always far and dark, on texels twice as large.
  double texel_mm = 0.1;
  uint64_t seed = 1;
  // Threads used to bake the textures (0 = all cores); no effect on the result.
  int num_threads = 0;
  bool Check() const;
};

// A dark disc on a bright surround centred on a known scene point (e.g. a
// fuel-nozzle orifice), whose image position tests can check.
struct SceneLandmark {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // world (mm)
  double radius_mm = 0.0;                            // dark disc
  double ring_radius_mm = 0.0;                       // bright surround
  int surface_index = -1;
};

struct CombustorScene {
  SyntheticScene scene;
  // Surface indices of the parts.
  int outer_liner = -1;
  int inner_liner = -1;
  int dome = -1;
  int exit = -1;
  int probe_tube = -1;
  int probe_tip = -1;
  // The port centre on the outer liner, and points on its boss ring used to
  // decide whether a view sees the insert point (the tube hides the centre).
  Eigen::Vector3d insert_point = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> insert_point_ring;
  // One landmark per swirler nozzle, in swirler order.
  std::vector<SceneLandmark> landmarks;
};

// Builds the chamber; throws anchorloc::Error on invalid options.
CombustorScene MakeCombustorScene(const CombustorOptions& options);

// True if `point` lies on surface `surface_index` and nothing hides it from
// `eye` (the first hit along the ray is within tolerance_mm of the point).
bool PointVisibleFrom(const SyntheticScene& scene, const Eigen::Vector3d& eye,
                      const Eigen::Vector3d& point, int surface_index, double tolerance_mm = 0.05);

}  // namespace anchorloc
