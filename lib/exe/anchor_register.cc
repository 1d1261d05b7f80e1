#include "exe/anchor_register.h"

#include <fstream>
#include <iomanip>
#include <memory>

#include <glog/logging.h>

#include "eval/trajectory_io.h"
#include "exe/option_manager.h"
#include "scene/reconstruction_io.h"
#include "sfm/anchor_registration.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"
#include "util/timer.h"

namespace anchorloc {
namespace internal {

void AddMatchingOptions(const std::string& section, CandidateMatchingOptions* options,
                        OptionManager* manager) {
  const std::string s = section + ".";
  manager->AddDefault(s + "use_database_matches", &options->use_database_matches,
                      "take verified inlier matches from the database where the pair has them");
  manager->AddDefault(s + "compute_missing_matches", &options->compute_missing_matches,
                      "compute matches (in memory) for pairs the database lacks");
  manager->AddDefault(s + "min_num_matches", &options->min_num_matches,
                      "computed pairs with fewer matches are dropped");
  manager->AddDefault(s + "guided_search_radius_px", &options->guided.search_radius,
                      "guided matching: radius around a projected point, pixels");
  manager->AddDefault(s + "max_epipolar_error_px", &options->guided.max_epipolar_error,
                      "epipolar-guided matching and checks: Sampson error bound, pixels");
  manager->AddDefault(s + "guided_max_ratio", &options->guided.max_ratio,
                      "guided matching: Lowe ratio bound");
  manager->AddDefault(s + "guided_max_distance", &options->guided.max_distance,
                      "guided matching: descriptor distance bound, radians");
  manager->AddDefault(s + "guided_cross_check", &options->guided.cross_check,
                      "guided matching: mutual best only");
  manager->AddDefault(s + "brute_force_max_ratio", &options->brute_force.max_ratio,
                      "brute-force matching: Lowe ratio bound");
  manager->AddDefault(s + "brute_force_max_distance", &options->brute_force.max_distance,
                      "brute-force matching: descriptor distance bound, radians");
  manager->AddDefault(s + "brute_force_cross_check", &options->brute_force.cross_check,
                      "brute-force matching: mutual best only");
}

void AddPoseOptions(const std::string& section, FramePoseOptions* options,
                    RegistrationCliExtras* extras, OptionManager* manager) {
  const std::string s = section + ".";
  manager->AddDefault(s + "max_error_px", &options->max_error_px,
                      "RANSAC inlier threshold on the reprojection error, pixels");
  manager->AddDefault(s + "min_num_inliers", &options->min_num_inliers,
                      "fewest pose inliers for a frame to register");
  manager->AddDefault(s + "min_inlier_ratio", &options->min_inlier_ratio,
                      "worst inlier ratio RANSAC plans its trials for, (0, 1]");
  manager->AddDefault(s + "min_num_ransac_trials", &options->min_num_trials,
                      "fewest RANSAC trials");
  manager->AddDefault(s + "max_num_ransac_trials", &options->max_num_trials, "most RANSAC trials");
  extras->random_seed = static_cast<int>(options->random_seed);
  manager->AddDefault(s + "random_seed", &extras->random_seed,
                      "RANSAC sampler seed (>= 0 repeatable, -1 random)");
  manager->AddDefault(s + "refine_loss_scale_px", &options->refine_loss_scale,
                      "Cauchy loss scale of the pose refinement, pixels");
}

void AddTriangulationOptions(const std::string& section, FrameTriangulationOptions* options,
                             OptionManager* manager) {
  const std::string s = section + ".";
  manager->AddDefault(s + "min_tri_angle_deg", &options->triangulation.min_tri_angle_deg,
                      "new points: smallest triangulation angle, degrees");
  manager->AddDefault(s + "max_tri_reproj_error_px", &options->triangulation.max_reproj_error_px,
                      "new points: largest reprojection error in any view, pixels");
  manager->AddDefault(s + "max_link_error_px", &options->max_link_error_px,
                      "largest reprojection error to link a keypoint to an existing point, pixels");
  manager->AddDefault(s + "link_partner_keypoints", &options->link_partner_keypoints,
                      "link matched keypoints of earlier frames to the new frame's points");
}

void AddBundleOptions(const std::string& section, RegistrationBundleOptions* options,
                      RegistrationCliExtras* extras, OptionManager* manager) {
  const std::string s = section + ".";
  manager->AddDefault(s + "ba_max_reproj_error_px", &options->max_reproj_error_px,
                      "after bundle adjustment, observations above this error are unlinked, px");
  manager->AddDefault(s + "ba_loss_scale_px", &options->solver.loss_function_scale,
                      "Cauchy loss scale of bundle adjustment, pixels");
  manager->AddDefault(s + "ba_video_point_weight", &options->solver.variable_point_weight,
                      "weight of the observations of the points bundle adjustment refines "
                      "against those of the points it holds");
  manager->AddDefault(s + "ba_weight_by_keypoint_scale", &options->weight_by_keypoint_scale,
                      "weight each observation by its keypoint's noise, which grows with its "
                      "scale s over the image's median: sigma^2 ~ floor^2 + s^2");
  manager->AddDefault(s + "ba_keypoint_sigma_floor", &options->keypoint_sigma_floor,
                      "that noise's scale-independent part, in median keypoint scales");
  manager->AddDefault(s + "ba_refine_focal_length", &options->solver.refine_focal_length,
                      "with refine_intrinsics: refine the focal length");
  manager->AddDefault(s + "ba_refine_principal_point", &options->solver.refine_principal_point,
                      "with refine_intrinsics: refine the principal point");
  manager->AddDefault(s + "ba_refine_extra_params", &options->solver.refine_extra_params,
                      "with refine_intrinsics: refine the distortion");
  manager->AddDefault(s + "num_threads", &extras->num_threads,
                      "threads of bundle adjustment over more than 50 frames (<= 0: all "
                      "cores; smaller ones run on one)");
}

void ApplyExtras(const RegistrationCliExtras& extras, FramePoseOptions* pose,
                 RegistrationBundleOptions* bundle) {
  pose->random_seed = extras.random_seed;
  // Matching stays on one thread (pairs are small); the adjustments use these.
  bundle->solver.num_threads = extras.num_threads;
}

}  // namespace internal

namespace {

constexpr const char* kCommand = "anchor_register";

constexpr const char* kUsage =
    "anchor_register --database_path D --reference_path REF --anchor_list_path A\n"
    "                --output_path OUT [--place_image_list_path PLACE] [--overwrite 1]\n"
    "                [--AnchorRegistration.<option> ...]\n"
    "Registers anchor frames (A: 'anchor_name [reference_name ...]' a line) to the reference\n"
    "model REF and writes the augmented model (COLMAP binary) to OUT. The reference images\n"
    "an anchor is matched with: those on its line, else PLACE (the reference images of the\n"
    "anchors' known place), else its verified partners in D.";

}  // namespace

namespace internal {

std::string FailureReasons(const AnchorRegistrationSummary& summary) {
  constexpr size_t kMaxListed = 3;
  std::string reasons;
  size_t num_failed = 0;
  for (const AnchorResult& anchor : summary.anchors) {
    if (anchor.registered) continue;
    if (num_failed++ < kMaxListed) {
      reasons += StrCat(reasons.empty() ? "" : "; ", anchor.name, ": ", anchor.failure);
    }
  }
  if (num_failed > kMaxListed) reasons += StrCat("; and ", num_failed - kMaxListed, " more");
  return reasons;
}

void WriteAnchorLog(const AnchorRegistrationSummary& summary, const std::filesystem::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  stream << "name,registered,candidates,matched_candidates,matches_2d3d,inliers,"
            "mean_reproj_error_px,ms,failure\n"
         << std::setprecision(6);
  for (const AnchorResult& anchor : summary.anchors) {
    stream << anchor.name << ',' << (anchor.registered ? 1 : 0) << ',' << anchor.num_candidates
           << ',' << anchor.num_matched_candidates << ',' << anchor.num_correspondences << ','
           << anchor.num_inliers << ',' << anchor.mean_reproj_error_px << ',' << anchor.time_ms
           << ",\"" << anchor.failure << "\"\n";
  }
  stream.close();
  if (!stream) ThrowError(path.string(), ": write failed");
}

void AddAnchorRegistrationOptions(AnchorRegistrationOptions* options, RegistrationCliExtras* extras,
                                  OptionManager* manager) {
  AnchorRegistrationOptions& o = *options;
  OptionManager& m = *manager;
  const std::string s = "AnchorRegistration";
  m.AddDefault(s + ".max_num_candidates", &o.max_num_candidates,
               "anchors without listed images: verified partners tried, best first");
  m.AddDefault(s + ".max_correspondences_per_keypoint", &o.max_correspondences_per_keypoint,
               "3D points kept per keypoint (by votes) for RANSAC");
  internal::AddMatchingOptions(s, &o.matching, manager);
  internal::AddPoseOptions(s, &o.pose, extras, manager);
  m.AddDefault(s + ".triangulate", &o.triangulate,
               "triangulate new points among anchors and reference images");
  internal::AddTriangulationOptions(s, &o.triangulation, manager);
  m.AddDefault(s + ".bundle_adjust", &o.bundle_adjust,
               "bundle-adjust anchors and new points (reference frozen)");
  m.AddDefault(s + ".ba_max_num_iterations", &o.bundle.solver.max_num_iterations,
               "bundle adjustment iterations");
  internal::AddBundleOptions(s, &o.bundle, extras, manager);
  m.AddDefault(s + ".intrinsics_from_reference", &o.intrinsics_from_reference,
               "an anchor camera missing from REF takes the intrinsics of the reference "
               "camera of its model and size");
  m.AddDefault(s + ".refine_intrinsics", &o.refine_intrinsics,
               "refine intrinsics of anchor cameras that no reference image uses");
  m.AddDefault(s + ".feature_cache_size", &o.feature_cache_size,
               "images whose features stay in memory");
  m.AddDefault(s + ".reject_inconsistent", &o.reject_inconsistent,
               "reject anchors whose pose disagrees with a better supported group of "
               "anchors near them in time (a repeated part elsewhere)");
  m.AddDefault(s + ".consistency_max_frame_gap", &o.consistency.max_frame_gap,
               "anchors at most this many frames apart (name order) are compared");
  m.AddDefault(s + ".consistency_max_rotation_deg", &o.consistency.max_rotation_deg,
               "consistent anchors: rotations within this angle (degrees)");
  m.AddDefault(s + ".consistency_max_distance_depth_ratio", &o.consistency.max_distance_depth_ratio,
               "consistent anchors: centres within this fraction of the scene depth");
  m.AddDefault(s + ".consistency_min_support_ratio", &o.consistency.min_support_ratio,
               "a group rejects an anchor only with this many times its group's inliers");
  m.AddCheck(s, [&] { return o.Check(); });
}

}  // namespace internal

int RunAnchorRegister(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    std::string database_path;
    std::string reference_path;
    std::string anchor_list_path;
    std::string output_path;
    std::string place_image_list_path;
    bool overwrite = false;
    AnchorRegistrationOptions options;
    internal::RegistrationCliExtras extras;

    OptionManager manager(kCommand, kUsage);
    manager.AddRequired("database_path", &database_path, "COLMAP database.db (read only)");
    manager.AddRequired("reference_path", &reference_path, "reference model folder");
    manager.AddRequired("anchor_list_path", &anchor_list_path,
                        "anchor list: 'anchor_name [reference_name ...]' a line");
    manager.AddRequired("output_path", &output_path, "folder of the augmented model");
    manager.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
    manager.AddDefault("place_image_list_path", &place_image_list_path,
                       "optional image list: reference images that see the anchors' known place "
                       "(e.g. those annotated as seeing the insert point); matched with every "
                       "anchor whose line lists none, instead of its database partners");
    internal::AddAnchorRegistrationOptions(&options, &extras, &manager);
    const ParseStatus status = manager.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;
    internal::ApplyExtras(extras, &options.pose, &options.bundle);

    AtomicOutputDir output(output_path, overwrite);
    RequireFile(database_path, "--database_path");
    RequireDirectory(reference_path, "--reference_path");
    std::vector<AnchorSpec> anchors = ReadAnchorList(anchor_list_path);
    const Database database = Database::Open(database_path);
    Reconstruction model = ReadReconstruction(reference_path);
    if (!place_image_list_path.empty()) {
      const std::vector<std::string> place_names = ReadImageList(place_image_list_path);
      if (place_names.empty()) ThrowError(place_image_list_path, ": the image list is empty");
      const std::vector<std::string> missing = ListPlaceImages(model, place_names, &anchors);
      LOG(INFO) << "place images " << place_image_list_path << ": "
                << place_names.size() - missing.size() << " of " << place_names.size()
                << " in the reference"
                << (missing.empty() ? "" : StrCat(" (skipped, first: ", missing[0], ")"));
    }
    LOG(INFO) << "reference " << reference_path << ": " << model.NumImages() << " images, "
              << model.NumPoints3D() << " points; " << anchors.size() << " anchors";
    Timer timer;
    const AnchorRegistrationSummary summary = RegisterAnchors(database, anchors, options, &model);
    if (summary.num_registered == 0) {
      ThrowError("none of the ", anchors.size(),
                 " anchors could be registered: ", internal::FailureReasons(summary));
    }
    WriteReconstructionBinary(model, output.path());
    internal::WriteAnchorLog(summary, output.path() / "anchor_log.csv");
    // The registered anchors, for sequential_register without --image_list_path.
    std::ofstream names(output.path() / "anchors.txt");
    for (const AnchorResult& anchor : summary.anchors) {
      if (anchor.registered) names << anchor.name << '\n';
    }
    names.close();
    if (!names) ThrowError((output.path() / "anchors.txt").string(), ": write failed");
    output.Commit();
    LOG(INFO) << summary.num_registered << " of " << anchors.size() << " anchors registered, "
              << summary.num_new_points << " new points, " << timer.ElapsedSeconds() << " s; wrote "
              << output.final_path().string();
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
