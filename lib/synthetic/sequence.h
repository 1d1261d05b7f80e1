// Rendering a sequence of frames to disk with its exact ground truth.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "geometry/rigid3.h"
#include "scene/camera.h"
#include "scene/reconstruction.h"
#include "synthetic/renderer.h"
#include "synthetic/synthetic_scene.h"

namespace anchorloc {

// One frame of a synthetic sequence.
struct SyntheticFrame {
  std::string name;        // image file name, e.g. "frame_0000.png"
  Rigid3d cam_from_world;  // ground truth (mm), the pose at mid-exposure
  // Poses averaged over the exposure (motion blur); empty = cam_from_world.
  std::vector<Rigid3d> exposure_cam_from_world;
};

// The ground truth as a model: `camera` (its camera_id must be valid) and one
// image per frame with ids 1..N in frame order, names and poses; no points3D.
Reconstruction MakeGroundTruth(const Camera& camera, const std::vector<SyntheticFrame>& frames);

// Renders every frame to <output_dir>/images/<name> (PNG) and writes the
// ground truth as a COLMAP text model to <output_dir>/ground_truth/. Frame k
// keys the sensor noise with k. Returns the ground truth.
// @throws anchorloc::Error if a folder or file cannot be written.
Reconstruction RenderSequence(const SyntheticScene& scene, const Camera& camera,
                              const std::vector<SyntheticFrame>& frames,
                              const RenderOptions& options,
                              const std::filesystem::path& output_dir);

}  // namespace anchorloc
