#include "exe/locate_points.h"

#include <cstdlib>
#include <filesystem>
#include <unordered_set>

#include <glog/logging.h>

#include "eval/trajectory_io.h"
#include "exe/option_manager.h"
#include "inspection/mark_outputs.h"
#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "sfm/registration_common.h"
#include "sfm/registration_log.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr const char* kCommand = "locate_points";
constexpr const char* kUsage =
    "locate_points --input_path REGISTERED --database_path D --point_list_path MARKS\n"
    "              --output_path OUT [--reference_image_list_path L]\n"
    "              [--LocatePoints.<option> V ...]\n"
    "Places each mark ('frame x y [label]' a line, pixels in COLMAP's convention) on the\n"
    "part: its ray met with a plane fitted to the model's points around it, the marks of\n"
    "one label combined (rays and planes), an uncertainty (model units) from the fit and\n"
    "the frame's pose covariance, and the reference images that see the spot best.\n"
    "The reference images: --reference_image_list_path, else the model's images but the\n"
    "frames of REGISTERED/registration_log.csv. A mark that cannot be placed (unknown or\n"
    "unregistered frame, outside the image, too few points) is listed in skipped.csv.";

// The reference images of `model`: those of the list, or every image but the
// frames of INPUT/registration_log.csv (all if there is none).
std::unordered_set<image_t> ReferenceImages(const Reconstruction& model, const fs::path& input,
                                            const std::string& list_path) {
  std::unordered_set<image_t> reference;
  if (!list_path.empty()) {
    for (const std::string& name : ReadImageList(list_path)) {
      const Image* image = model.FindImageWithName(name);
      if (image == nullptr) {
        ThrowError(list_path, ": ", name, " is not an image of the model in ", input.string());
      }
      reference.insert(image->image_id);
    }
    return reference;
  }
  std::unordered_set<std::string> frames;
  const fs::path log = input / "registration_log.csv";
  if (fs::exists(log)) {
    for (const FrameRecord& frame : ReadRegistrationLog(log)) frames.insert(frame.name);
  } else {
    LOG(WARNING) << input.string()
                 << " has no registration_log.csv: every image is taken for a reference image";
  }
  for (const image_t image_id : model.ImageIds()) {
    if (frames.count(model.GetImage(image_id).name) == 0) reference.insert(image_id);
  }
  return reference;
}

}  // namespace

void AddLocatePointsOptions(MarkLocationOptions* options, OptionManager* manager) {
  manager->AddDefault("LocatePoints.search_radius_px", &options->search_radius_px,
                      "model points projecting this close to a mark are its surface (px)");
  manager->AddDefault("LocatePoints.min_surface_points", &options->min_surface_points,
                      "fewer surface points (plane inliers): the mark is not placed");
  manager->AddDefault("LocatePoints.max_surface_points", &options->max_surface_points,
                      "surface points used at most, nearest in the image first");
  manager->AddDefault("LocatePoints.num_local_points", &options->num_local_points,
                      "the plane is found among this many surface points nearest the mark");
  manager->AddDefault("LocatePoints.min_patch_points", &options->min_patch_points,
                      "with this many plane inliers, a quadratic patch is met by the ray");
  manager->AddDefault("LocatePoints.plane_max_error_depth_ratio",
                      &options->plane_max_error_depth_ratio,
                      "plane inliers lie within this share of the mark's depth of it");
  manager->AddDefault("LocatePoints.mark_sigma_px", &options->mark_sigma_px,
                      "how precisely a mark is placed (px, 1 sigma)");
  manager->AddDefault("LocatePoints.num_views", &options->num_views,
                      "reference views listed for each label");
  manager->AddDefault("LocatePoints.max_view_angle_deg", &options->max_view_angle_deg,
                      "a view sees the spot at most this far from its normal (deg)");
  manager->AddDefault("LocatePoints.min_view_visibility", &options->min_view_visibility,
                      "a view observes at least this share of the spot's surface points");
  manager->AddDefault("LocatePoints.view_border_fraction", &options->view_border_fraction,
                      "a view shows the spot at least this share of its size inside its border");
}

int RunLocatePoints(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    std::string input_path, database_path, point_list_path, output_path, reference_list_path;
    bool overwrite = false;
    MarkLocationOptions options;
    OptionManager manager(kCommand, kUsage);
    manager.AddRequired("input_path", &input_path,
                        "registered model (sequential_register's output, or any COLMAP model)");
    manager.AddRequired("database_path", &database_path, "the database the model was built from");
    manager.AddRequired("point_list_path", &point_list_path, "marks: 'frame x y [label]' a line");
    manager.AddRequired("output_path", &output_path, "folder to write");
    manager.AddDefault("reference_image_list_path", &reference_list_path,
                       "the reference images, one name a line (default: see above)");
    manager.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
    AddLocatePointsOptions(&options, &manager);
    const ParseStatus status = manager.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;
    manager.ThrowIfInvalid("LocatePoints", [&] { return options.Check(); });

    AtomicOutputDir output(output_path, overwrite);
    const Database database = Database::Open(database_path);
    Reconstruction model = ReadReconstruction(input_path);
    ConformModelToDatabase(database, input_path, &model);
    const std::unordered_set<image_t> reference =
        ReferenceImages(model, input_path, reference_list_path);

    const PlacedMarks placed = PlaceMarks(model, ReadMarkList(point_list_path), reference, options);
    WriteMarkOutputs(model, placed, point_list_path, output.path());
    const size_t num_located = placed.NumLocated();
    const size_t num_lines = placed.list.marks.size() + placed.list.errors.size();
    if (num_located == 0) {
      ThrowError(point_list_path, ": none of its ", num_lines, " marks could be placed (see ",
                 output.final_path().string(), "/skipped.csv after a run that places one)");
    }
    output.Commit();
    LOG(INFO) << "placed " << num_located << " of " << num_lines << " marks, "
              << placed.labels.size() << " labels, in " << output.final_path().string();
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
