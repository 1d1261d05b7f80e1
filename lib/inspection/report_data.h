// What the inspection report shows, gathered once for the page and the
// static figures.
#pragma once

#include <optional>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "inspection/coverage.h"
#include "inspection/mark_outputs.h"
#include "scene/reconstruction.h"
#include "sfm/registration_log.h"

namespace anchorloc {

// A frame of the video, in time order.
struct ReportFrame {
  FrameRecord record;
  image_t image_id = kInvalidImageId;  // in the registered model; invalid if not registered
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // viewing axis
  Eigen::Vector3d up = -Eigen::Vector3d::UnitY();        // image up
  // Reference images sharing the most 3D points with it, most first.
  std::vector<std::pair<image_t, size_t>> views;
};

struct ReportData {
  Reconstruction model;  // registered: reference and frames
  std::vector<ReportFrame> frames;
  std::vector<image_t> reference_images;  // in the model, the reference's order
  std::unordered_set<image_t> reference_set;
  std::vector<point3D_t> reference_points;  // the reference's, in the model
  Coverage coverage;
  std::optional<PlacedMarks> marks;
};

// The colour of a frame's registration method on the timeline and in the
// figures (failed frames red), as "#rrggbb".
const char* MethodColor(const FrameRecord& frame);

}  // namespace anchorloc
