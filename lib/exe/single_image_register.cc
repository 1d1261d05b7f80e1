#include "exe/single_image_register.h"

#include <algorithm>

#include <glog/logging.h>

#include "eval/trajectory_io.h"
#include "exe/anchor_register.h"
#include "exe/option_manager.h"
#include "exe/progress_line.h"
#include "exe/registration_outputs.h"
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
    std::string database_path;
    std::string input_path;
    std::string output_path;
    std::string image_list_path;
    std::string retrieval_list_path;
    bool overwrite = false;
    SingleImageRegistrationOptions o;
    internal::RegistrationCliExtras extras;
    const std::string s = "SingleImageRegistration.";

    OptionManager m(kCommand, kUsage);
    m.AddRequired("database_path", &database_path, "COLMAP database.db (read only)");
    m.AddRequired("input_path", &input_path,
                  "reference model folder (or anchor_register output); read only");
    m.AddRequired("output_path", &output_path, "output folder");
    m.AddDefault("image_list_path", &image_list_path,
                 "frames to register (default: database images outside the input model, "
                 "by name)");
    m.AddDefault("retrieval_list_path", &retrieval_list_path,
                 "retrieval candidates: colmap vocab_tree_retriever output or "
                 "'query reference' pairs (default: database verified partners)");
    m.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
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

    AtomicOutputDir output(output_path, overwrite);
    RequireFile(database_path, "--database_path");
    RequireDirectory(input_path, "--input_path");
    Reconstruction model = ReadReconstruction(input_path);
    SingleImageRegistrationSummary summary;
    {
      const Database database = Database::Open(database_path);
      const std::vector<std::string> frames =
          image_list_path.empty()
              ? DefaultFrameNames(database, model, input_path, /*require_anchor_list=*/false)
              : ReadFrameList(image_list_path, database);
      if (frames.empty()) ThrowError("no frames to register");
      std::map<image_t, std::vector<image_t>> retrieval;
      if (!retrieval_list_path.empty()) {
        retrieval = ReadRetrievalListIds(retrieval_list_path, database);
        LOG(INFO) << retrieval_list_path << ": retrieval lists of " << retrieval.size()
                  << " images";
      }
      LOG(INFO) << "input " << input_path << ": " << model.NumImages() << " images, "
                << model.NumPoints3D() << " points; " << frames.size() << " frames";
      ProgressLine progress(kCommand);
      summary =
          RegisterImagesIndependently(database, frames, o, &model, retrieval,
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
