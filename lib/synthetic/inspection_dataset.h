// The borescope inspection benchmark: the combustor scene, a borescope
// camera and three passes (db1, db2: reference; query: the video to
// localize), rendered to a folder with exact ground truth (docs/benchmark.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "scene/camera.h"
#include "scene/reconstruction.h"
#include "synthetic/combustor_scene.h"
#include "synthetic/inspection_pass.h"
#include "synthetic/renderer.h"

namespace anchorloc {

struct InspectionDatasetOptions {
  CombustorOptions combustor;
  InspectionPassOptions db1;
  InspectionPassOptions db2;
  InspectionPassOptions query;
  // Borescope camera (SIMPLE_RADIAL): image size (px), focal length as a
  // fraction of the width (0.5: 90 degrees across before distortion), radial
  // distortion k (< 0: barrel). The image corners must stay inside the radius
  // where the model folds back (normalized radius 1 / sqrt(-3 k)).
  int width = 640;
  int height = 480;
  double focal_length_ratio = 0.5;
  double radial_distortion = -0.05;
  // Light at the camera (1/d^2), vignetting, gamma, sensor noise, samples;
  // the noise seed is derived from `seed` for each pass.
  RenderOptions render;
  // A frame sees the insert point if a point of the port's boss ring is in
  // the image, unoccluded and at most this far from the camera (mm).
  double anchor_max_distance_mm = 100.0;
  // Seeds the scene, the passes and the sensor noise: same seed, same bytes.
  uint64_t seed = 1;
  bool Check() const;
};

// Options of a named preset: "test" (about 80 frames a pass at 320 x 240,
// for unit and CI tests), "default" (about 600 frames a pass at 640 x 480,
// the benchmark), or issue #16's stresses on the test preset: "test_dash"
// (from 2 s a 1.2 s dash in the query: three times the speed, a 0.08 s
// shutter), "test_faint_dash" (a 1.5 s dash among swirlers that differ
// only by faint noise) and "test_blurred_dash" (test_dash at twice the speed
// with a 0.04 s shutter: blurred frames that keep a few features, matched
// with each other but hardly with the reference). Throws anchorloc::Error
// for another name.
InspectionDatasetOptions InspectionPreset(const std::string& name);

// The pass folder names, in image-id and camera-id order.
const std::vector<std::string>& InspectionPassNames();

// The scene, cameras and frames of a dataset, before rendering.
struct InspectionDataset {
  CombustorScene combustor;
  std::vector<Camera> cameras;                      // camera_id 1, 2, 3: db1, db2, query
  std::vector<std::vector<SyntheticFrame>> passes;  // frames of db1, db2, query
  std::vector<RenderOptions> render_options;        // per pass (noise seeds differ)
  // The ground truth: the three cameras, every frame as an image (ids from
  // 1 in pass and frame order, names "<pass>/<frame>.png"), no points.
  Reconstruction ground_truth;
  // For every frame in the same order: whether it sees the insert point.
  std::vector<std::pair<std::string, bool>> anchor_labels;
};

// Builds (but does not render) the dataset; throws on invalid options.
InspectionDataset MakeInspectionDataset(const InspectionDatasetOptions& options);

// The borescope camera of a dataset (camera_id given).
Camera MakeBorescopeCamera(const InspectionDatasetOptions& options, camera_t camera_id);

// True if the frame sees the insert point (InspectionDatasetOptions::anchor_max_distance_mm).
bool SeesInsertPoint(const CombustorScene& combustor, const Camera& camera,
                     const Rigid3d& cam_from_world, double max_distance_mm);

// Renders every frame and writes the dataset folder:
//   images/{db1,db2,query}/000000.png ..., ground_truth/ (COLMAP text model),
//   anchor_labels.txt ("<image name> <0|1>"), scene.txt (every parameter).
// `preset` is recorded in scene.txt. Returns the dataset.
// @throws anchorloc::Error if the options are invalid or a file cannot be written.
InspectionDataset WriteInspectionDataset(const InspectionDatasetOptions& options,
                                         const std::string& preset,
                                         const std::filesystem::path& output_dir);

}  // namespace anchorloc
