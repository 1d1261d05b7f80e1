#include "exe/inspection_report.h"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include <glog/logging.h>

#include "exe/locate_points.h"
#include "exe/option_manager.h"
#include "inspection/inspection_report.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr const char* kCommand = "inspection_report";
constexpr const char* kUsage =
    "inspection_report --input_path REGISTERED --reference_path REF [--point_list_path MARKS]\n"
    "                  [--image_path IMAGES] --output_path REPORT_DIR\n"
    "                  [--Coverage.<option> V ...] [--LocatePoints.<option> V ...]\n"
    "Writes REPORT_DIR/index.html (open it from disk; no network): a 3D view of the reference,\n"
    "the trajectory coloured by confidence and the marks; a timeline of every frame; a frame's\n"
    "thumbnail beside its best reference views; the coverage map (a ring part: set\n"
    "--Coverage.map ring and its axis) with the unseen areas. Also overview.png, timeline.png,\n"
    "coverage.png, coverage.csv, unseen_areas.csv and, with MARKS, marks/ (locate_points').";

// "x,y,z" as a vector; throws naming the option otherwise.
Eigen::Vector3d ParseVector(const std::string& text, const std::string& option) {
  const std::vector<std::string> fields = StringSplit(text, ",");
  Eigen::Vector3d vector;
  bool ok = fields.size() == 3;
  for (size_t k = 0; ok && k < 3; ++k) {
    char* end = nullptr;
    vector(k) = std::strtod(fields[k].c_str(), &end);
    ok = end != fields[k].c_str() && *end == '\0';
  }
  if (!ok) ThrowError("--", option, " must be three numbers 'x,y,z', got '", text, "'");
  return vector;
}

}  // namespace

int RunInspectionReport(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    InspectionReportInputs inputs;
    std::string input_path, reference_path, point_list_path, image_path, output_path;
    std::string map = "plane", axis = "0,0,1", axis_point = "0,0,0";
    bool overwrite = false;
    InspectionReportOptions options;
    OptionManager manager(kCommand, kUsage);
    manager.AddRequired("input_path", &input_path,
                        "registered model (sequential_register's output, or any COLMAP model)");
    manager.AddRequired("reference_path", &reference_path,
                        "the reference model REGISTERED was registered against");
    manager.AddRequired("output_path", &output_path, "report folder to write");
    manager.AddDefault("point_list_path", &point_list_path,
                       "marks: 'frame x y [label]' a line (placed as locate_points does)");
    manager.AddDefault("image_path", &image_path, "the images, for thumbnails");
    manager.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
    manager.AddDefault("three_js_dir", &options.three_js_dir,
                       "Debian's libjs-three, copied into the report");
    manager.AddDefault("InspectionReport.thumbnail_width", &options.thumbnail_width,
                       "thumbnail width (px)");
    manager.AddDefault("InspectionReport.num_frame_views", &options.num_frame_views,
                       "reference images shown beside a frame (those sharing most points)");
    manager.AddDefault("InspectionReport.max_points", &options.max_points,
                       "reference points drawn in the 3D view at most");
    CoverageOptions& coverage = options.coverage;
    manager.AddDefault("Coverage.map", &map,
                       "ring (angle around --Coverage.axis by height or radius) or plane");
    manager.AddDefault("Coverage.axis", &axis, "ring: the part's axis direction 'x,y,z'");
    manager.AddDefault("Coverage.axis_point", &axis_point,
                       "ring: a point on the axis 'x,y,z' (model units)");
    manager.AddDefault("Coverage.patch_size", &coverage.patch_size,
                       "a patch's side (model units); 0: 1/40 of the points' extent");
    manager.AddDefault("Coverage.min_patch_points", &coverage.min_patch_points,
                       "reference points a patch needs to be part of the surface");
    manager.AddDefault("Coverage.max_distance_ratio", &coverage.max_distance_ratio,
                       "usable distance: this times the reference's median viewing distance");
    manager.AddDefault("Coverage.max_angle_deg", &coverage.max_angle_deg,
                       "usable angle: at most this far from the surface normal (deg)");
    manager.AddDefault("Coverage.min_seen_fraction", &coverage.min_seen_fraction,
                       "a patch is seen when this share of its points is");
    manager.AddDefault("Coverage.occlusion_radius_px", &coverage.occlusion_radius_px,
                       "observed points this close in the image may hide a point (px)");
    AddLocatePointsOptions(&options.marks, &manager);
    const ParseStatus status = manager.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;
    if (map == "ring") {
      coverage.map = CoverageMap::kRing;
    } else if (map != "plane") {
      ThrowError("--Coverage.map must be ring or plane, got '", map, "'");
    }
    coverage.axis = ParseVector(axis, "Coverage.axis");
    coverage.axis_point = ParseVector(axis_point, "Coverage.axis_point");
    manager.ThrowIfInvalid("Coverage", [&] { return coverage.Check(); });
    manager.ThrowIfInvalid("LocatePoints", [&] { return options.marks.Check(); });
    manager.ThrowIfInvalid("InspectionReport", [&] { return options.Check(); });

    inputs.input_path = input_path;
    inputs.reference_path = reference_path;
    inputs.point_list_path = point_list_path;
    inputs.image_path = image_path;
    if (!point_list_path.empty()) RequireFile(point_list_path, "mark list (--point_list_path)");
    AtomicOutputDir output(output_path, overwrite);
    const InspectionReportSummary summary = WriteInspectionReport(inputs, options, output.path());
    output.Commit();
    LOG(INFO) << summary.num_registered << " of " << summary.num_frames << " frames registered; "
              << "coverage " << 100.0 * summary.coverage << "% of " << summary.num_patches
              << " patches, " << summary.num_unseen_regions << " unseen areas; "
              << summary.num_marks_placed << " of " << summary.num_mark_lines << " marks placed ("
              << summary.num_labels << " labels); " << summary.num_thumbnails << " thumbnails; "
              << summary.warnings.size() << " warnings";
    std::cout << (output.final_path() / "index.html").string() << std::endl;
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
