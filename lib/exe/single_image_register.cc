#include "exe/single_image_register.h"

#include <algorithm>

#include <glog/logging.h>

#include "eval/trajectory_io.h"
#include "exe/anchor_register.h"
#include "exe/option_manager.h"
#include "exe/progress_line.h"
#include "exe/registration_io.h"
#include "scene/reconstruction_io.h"
#include "sfm/retrieval_candidates.h"
#include "sfm/single_image_registration.h"
#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace {

constexpr const char* kCommand = "single_image_register";
constexpr const char* kUsage =
    "single_image_register --database_path D --input_path MODEL --output_path OUT\n"
    "                      [--image_list_path FRAMES] [--retrieval_list_path LIST]\n"
    "                      [--overwrite 1] [--SingleImageRegistration.<option> ...]\n"
    "The single-image baseline: registers each frame (FRAMES, else the database images\n"
    "outside MODEL, by name) on its own into MODEL (the reference or anchor_register's\n"
    "output): retrieval, matching, P3P LO-RANSAC, refinement; no prior, no new points,\n"
    "no bundle adjustment (the guided_* options have no effect). Writes\n"
    "OUT/{cameras,images,points3D}.bin, trajectory.txt (TUM), registration_log.csv.";

}  // namespace

int RunSingleImageRegister(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    RegistrationPaths paths;
    SingleImageRegistrationOptions o;
    internal::RegistrationCliExtras extras;
    const std::string s = "SingleImageRegistration.";

    OptionManager m(kCommand, kUsage);
    AddRegistrationPathOptions(
        "COLMAP database.db (read only)",
        "reference model folder (or anchor_register output); read only",
        "frames to register (default: database images outside the input model, by name)", &paths,
        &m);
    m.AddDefault(s + "num_retrieval_candidates", &o.num_retrieval_candidates,
                 "reference images matched to each frame (paper: 20)");
    m.AddDefault(s + "max_correspondences_per_keypoint", &o.max_correspondences_per_keypoint,
                 "3D points kept per keypoint (by votes) for RANSAC");
    internal::AddMatchingOptions("SingleImageRegistration", &o.matching, &m);
    internal::AddPoseOptions("SingleImageRegistration", &o.pose, &extras, &m);
    m.AddDefault(s + "intrinsics_from_reference", &o.intrinsics_from_reference,
                 "a frame camera missing from the model takes the intrinsics of the reference "
                 "camera of its model and size");
    m.AddDefault(s + "feature_cache_size", &o.feature_cache_size,
                 "images whose features stay in memory");
    m.AddCheck("SingleImageRegistration", [&] { return o.Check(); });
    const ParseStatus status = m.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;
    o.pose.random_seed = extras.random_seed;

    AtomicOutputDir output(paths.output_path, paths.overwrite);
    RequireFile(paths.database_path, "--database_path");
    RequireDirectory(paths.input_path, "--input_path");
    Reconstruction model = ReadReconstruction(paths.input_path);
    SingleImageRegistrationSummary summary;
    {
      const Database database = Database::Open(paths.database_path);
      const RegistrationInputs inputs =
          ReadRegistrationInputs(paths, database, model, /*require_anchor_list=*/false);
      ProgressLine progress(kCommand);
      summary =
          RegisterImagesIndependently(database, inputs.frames, o, &model, inputs.retrieval,
                                      [&](const RegistrationProgress& p) { progress.Update(p); });
    }
    WriteRegistrationOutputs(model, summary.frames, output.path());
    output.Commit();
    const size_t num_frames = summary.frames.size();
    LOG(INFO) << summary.num_registered << " of " << num_frames << " frames registered ("
              << 100.0 * summary.num_registered / std::max<size_t>(1, num_frames) << "%) in "
              << summary.registration_time_s << " s ("
              << num_frames / std::max(1e-9, summary.registration_time_s) << " frames/s); wrote "
              << output.final_path().string();
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
