#include "synthetic/test_scene.h"

#include <cmath>
#include <cstdio>
#include <memory>

#include "synthetic/random.h"
#include "synthetic/trajectory.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// The room: x in [-kHalfX, kHalfX], y in [-kHalfY, kHalfY], z in [0, kHeight] (mm).
constexpr double kHalfX = 300.0;
constexpr double kHalfY = 250.0;
constexpr double kHeight = 300.0;

// Strong multi-scale texture: fBm plus scattered spots of random albedo, so
// SIFT finds many distinctive blobs at every scale the camera sees.
TexturePtr WallTexture(uint64_t seed, double u_period_mm) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = 60.0;
  noise.num_octaves = 6;
  noise.gain = 0.55;
  noise.mean = 0.5;
  noise.contrast = 0.9;
  noise.u_period_mm = u_period_mm;
  noise.seed = HashCombine(seed, 1);
  RandomSpotsOptions spots;
  spots.cell_size_mm = 14.0;
  spots.probability = 0.7;
  spots.min_radius_mm = 1.5;
  spots.max_radius_mm = 5.0;
  spots.min_albedo = 0.05;
  spots.max_albedo = 0.95;
  spots.u_period_mm = u_period_mm;
  spots.seed = HashCombine(seed, 2);
  return std::make_shared<RandomSpotsTexture>(std::make_shared<FbmNoiseTexture>(noise), spots);
}

int AddRectangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal,
                 const Eigen::Vector3d& u_axis, double half_u, double half_v, TexturePtr texture,
                 SyntheticScene* scene) {
  return scene->AddSurface(std::make_shared<RectangleSurface>(
      SurfaceFrame::FromNormal(origin, normal, u_axis), half_u, half_v, std::move(texture)));
}

// Markers on the far wall (y = kHalfY), in its surface coordinates (x, z - h/2).
std::vector<DiscDecal> FarWallMarkerDecals(std::vector<Eigen::Vector2d>* centers) {
  constexpr double kRadius = 5.0;
  constexpr double kRingRadius = 10.0;
  std::vector<DiscDecal> decals;
  for (const double u : {-180.0, -60.0, 60.0, 180.0}) {
    for (const double v : {-70.0, 50.0}) {
      const Eigen::Vector2d center(u, v);
      centers->push_back(center);
      decals.push_back({center, kRingRadius, 0.95});
      decals.push_back({center, kRadius, 0.02});
    }
  }
  return decals;
}

// A pattern repeated 8 times around the drum's lid (a stand-in for the
// swirlers of a combustor dome).
TexturePtr LidTexture(uint64_t seed) {
  FbmNoiseOptions noise;
  noise.cell_size_mm = 20.0;
  noise.num_octaves = 4;
  noise.contrast = 0.6;
  noise.seed = HashCombine(seed, 3);
  const TexturePtr base = std::make_shared<FbmNoiseTexture>(noise);
  const std::vector<DiscDecal> wedge_pattern = {
      {{36.0, 0.0}, 9.0, 0.9}, {{36.0, 0.0}, 5.0, 0.1}, {{18.0, 0.0}, 3.0, 0.95}};
  const TexturePtr wedge = std::make_shared<DiscDecalTexture>(base, wedge_pattern);
  return std::make_shared<RotationalRepeatTexture>(wedge, 8);
}

}  // namespace

bool TestSceneOptions::Check() const {
  CHECK_OPTION_GE(num_frames, 1);
  CHECK_OPTION_GE(width, 16);
  CHECK_OPTION_GE(height, 16);
  return true;
}

TestScene MakeTestScene(const TestSceneOptions& options) {
  ThrowIfInvalid(options, "TestSceneOptions");
  TestScene test;
  SyntheticScene& scene = test.scene;
  const uint64_t seed = options.seed;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();

  // Room: floor, ceiling and four walls, each with its own texture.
  AddRectangle({0, 0, 0}, z, x, kHalfX, kHalfY, WallTexture(HashCombine(seed, 10), 0), &scene);
  AddRectangle({0, 0, kHeight}, -z, x, kHalfX, kHalfY, WallTexture(HashCombine(seed, 11), 0),
               &scene);
  std::vector<Eigen::Vector2d> marker_uvs;
  const TexturePtr far_wall = std::make_shared<DiscDecalTexture>(
      WallTexture(HashCombine(seed, 12), 0), FarWallMarkerDecals(&marker_uvs));
  const SurfaceFrame far_frame = SurfaceFrame::FromNormal({0, kHalfY, kHeight / 2}, -y, x);
  const int far_index = scene.AddSurface(
      std::make_shared<RectangleSurface>(far_frame, kHalfX, kHeight / 2, far_wall));
  AddRectangle({0, -kHalfY, kHeight / 2}, y, -x, kHalfX, kHeight / 2,
               WallTexture(HashCombine(seed, 13), 0), &scene);
  AddRectangle({-kHalfX, 0, kHeight / 2}, x, y, kHalfY, kHeight / 2,
               WallTexture(HashCombine(seed, 14), 0), &scene);
  AddRectangle({kHalfX, 0, kHeight / 2}, -x, -y, kHalfY, kHeight / 2,
               WallTexture(HashCombine(seed, 15), 0), &scene);
  for (const Eigen::Vector2d& uv : marker_uvs) {
    SceneMarker marker;
    marker.center = scene.GetSurface(far_index).PointAt(uv);
    marker.radius_mm = 5.0;
    marker.ring_radius_mm = 10.0;
    marker.surface_index = far_index;
    test.markers.push_back(marker);
  }

  // A floor-to-ceiling pillar with rows of holes, and a drum with a lid:
  // depth discontinuities and curved surfaces in view.
  {
    constexpr double kRadius = 30.0;
    HoleGridOptions holes;
    holes.pitch_u_mm = 20.0;
    holes.pitch_v_mm = 25.0;
    holes.origin_mm = Eigen::Vector2d(0.0, 40.0);
    holes.first_row = 0;
    holes.last_row = 9;
    holes.radius_mm = 3.0;
    holes.rim_width_mm = 1.5;
    holes.u_period_mm = 2.0 * M_PI * kRadius;
    const TexturePtr texture = std::make_shared<HoleGridTexture>(
        WallTexture(HashCombine(seed, 16), holes.u_period_mm), holes);
    scene.AddSurface(
        std::make_shared<CylinderSurface>(SurfaceFrame::FromNormal({100, 130, 0}, z, x), kRadius,
                                          0.0, kHeight, CylinderSide::kOutside, texture));
  }
  {
    constexpr double kRadius = 55.0;
    constexpr double kTop = 90.0;
    const Eigen::Vector3d center(-150, 110, 0);
    scene.AddSurface(std::make_shared<CylinderSurface>(
        SurfaceFrame::FromNormal(center, z, x), kRadius, 0.0, kTop, CylinderSide::kOutside,
        WallTexture(HashCombine(seed, 17), 2.0 * M_PI * kRadius)));
    scene.AddSurface(
        std::make_shared<AnnulusSurface>(SurfaceFrame::FromNormal(center + kTop * z, z, x), 0.0,
                                         kRadius, LidTexture(HashCombine(seed, 18))));
  }

  // SIMPLE_RADIAL camera, about 71 x 56 degrees field of view.
  const double focal_length = 0.7 * options.width;
  test.camera =
      Camera::Create(1, CameraModelId::kSimpleRadial, focal_length, options.width, options.height);
  test.camera.params[3] = -0.02;

  RenderOptions& render = test.render_options;
  render.supersampling = 2;
  render.light_power = 0.6;
  render.light_reference_distance_mm = 350.0;
  render.ambient = 0.25;
  render.vignetting = 0.3;
  render.gamma = 2.2;
  render.noise_stddev = 1.0;
  render.seed = HashCombine(seed, 100);

  // A sideways sweep along the room, gently bobbing and turning, looking at
  // the far wall past the pillar.
  for (int k = 0; k < options.num_frames; ++k) {
    const double s = options.num_frames > 1 ? k / (options.num_frames - 1.0) : 0.5;
    const Eigen::Vector3d eye(-140.0 + 280.0 * s, -170.0 + 30.0 * std::sin(M_PI * s),
                              150.0 + 15.0 * std::sin(2.0 * M_PI * s));
    const Eigen::Vector3d target(-60.0 + 120.0 * s, kHalfY, 110.0);
    SyntheticFrame frame;
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%04d.png", k);
    frame.name = name;
    frame.cam_from_world = LookAt(eye, target, z);
    test.frames.push_back(frame);
  }
  return test;
}

Reconstruction RenderTestScene(const TestSceneOptions& options,
                               const std::filesystem::path& output_dir) {
  const TestScene test = MakeTestScene(options);
  return RenderSequence(test.scene, test.camera, test.frames, test.render_options, output_dir);
}

}  // namespace anchorloc
