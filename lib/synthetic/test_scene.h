// A small, strongly textured scene and camera path whose frames real COLMAP
// (SIFT + mapper) reconstructs completely: a camera sweeping inside a box
// with a pillar and a drum, walls covered by fBm noise, spots and markers.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "scene/camera.h"
#include "scene/reconstruction.h"
#include "synthetic/renderer.h"
#include "synthetic/sequence.h"
#include "synthetic/synthetic_scene.h"

namespace anchorloc {

struct TestSceneOptions {
  // Frames along the camera sweep (>= 1).
  int num_frames = 30;
  // Image size in pixels; the focal length scales with the width.
  int width = 320;
  int height = 240;
  // Seeds the textures and the sensor noise.
  uint64_t seed = 1;
  bool Check() const;
};

// A dark disc (on a bright ring) centred on a known scene point: a landmark
// whose image position tests can check.
struct SceneMarker {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // world (mm)
  double radius_mm = 0.0;                            // of the dark disc
  double ring_radius_mm = 0.0;                       // of the bright ring around it
  int surface_index = -1;                            // surface it is painted on
};

// Everything needed to render the sequence and to check it.
struct TestScene {
  SyntheticScene scene;
  Camera camera;  // SIMPLE_RADIAL, camera_id 1
  RenderOptions render_options;
  std::vector<SyntheticFrame> frames;
  std::vector<SceneMarker> markers;
};

// Builds the scene, camera, lighting and frames; throws on invalid options.
TestScene MakeTestScene(const TestSceneOptions& options);

// Renders the test scene to <output_dir>/images/frame_NNNN.png and writes
// its ground truth to <output_dir>/ground_truth/ (COLMAP text model).
// Returns the ground truth.
Reconstruction RenderTestScene(const TestSceneOptions& options,
                               const std::filesystem::path& output_dir);

}  // namespace anchorloc
