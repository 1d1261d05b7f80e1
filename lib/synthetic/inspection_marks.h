// Defect marks with exact truth for locate_points' tests: spots on the
// part's surface, each marked in several query frames that see it, with the
// reference frame that sees it best.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "synthetic/inspection_dataset.h"

namespace anchorloc {

struct InspectionMarkOptions {
  int num_labels = 0;       // spots (labels "mark_000", ...)
  int views_per_label = 3;  // query frames marking each spot, at most
  // Marks keep this fraction of the width and height off the image border
  // (px fraction), where the borescope's distortion is strongest.
  double border_fraction = 0.15;
  // The reference frame that sees a spot best shows it at least this
  // fraction of the width and height inside its border: a defect at the very
  // edge of an image is not one an inspector can look at.
  double view_border_fraction = 0.05;
  // The frames marking one spot lie at least this many frames apart.
  int min_frame_gap = 5;
  // Each marking frame sees the spot at most this far from its surface
  // normal (deg): an inspector marks what faces the camera.
  double max_incidence_deg = 70.0;
  // ... and at most this far from it (mm): close enough to inspect.
  double max_distance_mm = 80.0;
  uint64_t seed = 1;
  bool Check() const;
};

// One mark: a pixel of a query frame (COLMAP convention) and the spot it shows.
struct InspectionMark {
  std::string frame;  // image name, "query/000123.png"
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  std::string label;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // the spot (world, mm)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // its surface normal
  // The reference (db1, db2) frame that sees the spot best: unoccluded, in
  // the image, the most pixels per mm of surface (cos(incidence) / distance).
  std::string best_reference;
};

// The marks of a dataset: for each label, a random pixel of a random query
// frame whose ray hits the part (not the probe), then the other query frames
// that see the spot unoccluded (their pixel is its projection).
std::vector<InspectionMark> MakeInspectionMarks(const InspectionDataset& dataset,
                                                const InspectionMarkOptions& options);

// Writes DIR/marks.txt ("frame x y label": locate_points' input) and
// DIR/ground_truth/marks.txt (also X Y Z, the normal and the best reference
// frame). Throws anchorloc::Error if a file cannot be written.
void WriteInspectionMarks(const std::vector<InspectionMark>& marks,
                          const std::filesystem::path& dir);

}  // namespace anchorloc
