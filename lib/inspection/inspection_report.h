// The inspector's report of a registered video: a self-contained HTML page
// (an interactive 3D view of the reference, the trajectory and the marks; a
// timeline of every frame; the frame's thumbnail beside its best reference
// views; the coverage map with the unseen areas), static PNGs of the same
// views, coverage.csv and unseen_areas.csv.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "inspection/coverage.h"
#include "inspection/mark_location.h"

namespace anchorloc {

struct InspectionReportOptions {
  CoverageOptions coverage;
  MarkLocationOptions marks;
  // Thumbnails of the frames and reference views (px wide).
  int thumbnail_width = 240;
  // Reference images shown beside a frame: those sharing the most points.
  int num_frame_views = 3;
  // Reference points drawn in the 3D view at most (evenly thinned).
  int max_points = 200000;
  // Debian's libjs-three (three.js r111): build/three.min.js and
  // examples/js/controls/OrbitControls.js are copied into the report.
  std::string three_js_dir = "/usr/share/javascript/three";
  bool Check() const;
};

struct InspectionReportInputs {
  std::filesystem::path input_path;       // registered model (+ registration_log.csv)
  std::filesystem::path reference_path;   // the reference model it was registered against
  std::filesystem::path point_list_path;  // marks ("frame x y [label]"), optional
  std::filesystem::path image_path;       // the images, for thumbnails, optional
};

// What the report holds, and what it could not show.
struct InspectionReportSummary {
  size_t num_frames = 0;
  size_t num_registered = 0;
  double coverage = 0.0;  // share of the surface patches seen
  size_t num_patches = 0;
  size_t num_unseen_regions = 0;
  size_t num_mark_lines = 0;  // marks read (and lines that could not be)
  size_t num_marks_placed = 0;
  size_t num_labels = 0;
  size_t num_thumbnails = 0;
  std::vector<std::string> warnings;  // also logged
};

// Writes the report into `folder` (created if missing): index.html (open it
// from disk), report.js, data.js, js/ (three.js), thumbs/, overview.png,
// timeline.png, coverage.png, coverage.csv, unseen_areas.csv and, with
// marks, marks/ (locate_points' outputs). The frames are those of
// INPUT/registration_log.csv, else the model's images not in the reference.
// Throws anchorloc::Error naming the file for unreadable inputs, a model not
// registered against the reference, or missing three.js files.
InspectionReportSummary WriteInspectionReport(const InspectionReportInputs& inputs,
                                              const InspectionReportOptions& options,
                                              const std::filesystem::path& folder);

}  // namespace anchorloc
