#include "exe/sequential_register.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>

#include <glog/logging.h>

#include "eval/trajectory_io.h"
#include "exe/anchor_register.h"
#include "exe/option_manager.h"
#include "exe/progress_line.h"
#include "exe/registration_io.h"
#include "scene/reconstruction_io.h"
#include "sfm/registration_checkpoint.h"
#include "sfm/retrieval_candidates.h"
#include "sfm/sequential_registration.h"
#include "util/error.h"
#include "util/file.h"
#include "util/timer.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr const char* kCommand = "sequential_register";
constexpr const char* kUsage =
    "sequential_register --database_path D --input_path AUGMENTED --output_path OUT\n"
    "                    [--image_list_path FRAMES] [--retrieval_list_path LIST]\n"
    "                    [--overwrite 1] [--SequentialRegistration.<option> ...]\n"
    "Registers the frames (FRAMES in time order, else the database images outside the\n"
    "reference sorted by name) into AUGMENTED (anchor_register's output) and writes\n"
    "OUT/{cameras,images,points3D}.bin, trajectory.txt (TUM), registration_log.csv.";

void WriteMatchList(const Reconstruction& model,
                    const std::map<std::pair<image_t, image_t>, std::vector<FeatureMatch>>& matches,
                    const fs::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  for (const auto& [pair, list] : matches) {
    stream << model.GetImage(pair.first).name << ' ' << model.GetImage(pair.second).name << '\n';
    for (const FeatureMatch& match : list) {
      stream << match.point2D_idx1 << ' ' << match.point2D_idx2 << '\n';
    }
    stream << '\n';
  }
  stream.close();
  if (!stream) ThrowError(path.string(), ": write failed");
}

}  // namespace

namespace internal {

size_t WriteMatchesToDatabase(
    const fs::path& database_path,
    const std::map<std::pair<image_t, image_t>, std::vector<FeatureMatch>>& matches) {
  Database database = Database::Open(database_path, Database::Mode::kReadWrite);
  DatabaseTransaction transaction(&database);
  size_t num_written = 0;
  for (const auto& [pair, list] : matches) {
    if (database.ExistsTwoViewGeometry(pair.first, pair.second)) continue;
    const FeatureMatches matrix = ToMatchMatrix(list);
    if (!database.ExistsMatches(pair.first, pair.second)) {
      database.WriteMatches(pair.first, pair.second, matrix);
    }
    TwoViewGeometry geometry;
    geometry.config = TwoViewGeometryConfig::kCalibrated;
    geometry.inlier_matches = matrix;
    database.WriteTwoViewGeometry(pair.first, pair.second, geometry);
    ++num_written;
  }
  transaction.Commit();
  return num_written;
}

void AddSequentialRegistrationOptions(SequentialRegistrationOptions* options,
                                      RegistrationCliExtras* extras, OptionManager* manager) {
  SequentialRegistrationOptions& o = *options;
  OptionManager& m = *manager;
  const std::string s = "SequentialRegistration.";
  m.AddDefault(s + "use_spatial_candidates", &o.use_spatial_candidates,
               "match reference images nearest the predicted pose");
  m.AddDefault(s + "num_spatial_neighbors", &o.num_spatial_neighbors, "spatial candidates");
  m.AddDefault(s + "spatial_max_angle_deg", &o.spatial_max_angle_deg,
               "spatial candidates: largest angle between optical axes, degrees");
  m.AddDefault(s + "spatial_num_searched", &o.spatial_num_searched,
               "spatial candidates: nearest camera centres examined");
  m.AddDefault(s + "use_retrieval_candidates", &o.use_retrieval_candidates,
               "match the best retrieved reference images");
  m.AddDefault(s + "num_retrieval_candidates", &o.num_retrieval_candidates,
               "retrieval candidates (paper: 20)");
  m.AddDefault(s + "use_temporal_candidates", &o.use_temporal_candidates,
               "match the registered frames nearest in time");
  m.AddDefault(s + "num_temporal_neighbors", &o.num_temporal_neighbors,
               "temporal candidates (paper: 25)");
  m.AddDefault(s + "max_temporal_gap", &o.max_temporal_gap,
               "registered frames farther away (frames) are no temporal candidates or priors");
  m.AddDefault(s + "max_velocity_gap", &o.max_velocity_gap,
               "largest gap (frames) between the two frames giving the velocity");
  m.AddDefault(s + "max_correspondences_per_keypoint", &o.max_correspondences_per_keypoint,
               "3D points kept per keypoint (by votes) for RANSAC");
  internal::AddMatchingOptions("SequentialRegistration", &o.matching, &m);
  internal::AddPoseOptions("SequentialRegistration", &o.pose, extras, &m);
  m.AddDefault(s + "max_rotation_change_deg", &o.motion.max_rotation_change_deg,
               "motion check: rotation allowed beyond the prediction, degrees");
  m.AddDefault(s + "rotation_speed_factor", &o.motion.rotation_speed_factor,
               "motion check: plus this times the recent rotation per frame times the gap");
  m.AddDefault(s + "max_translation_change_depth_ratio",
               &o.motion.max_translation_change_depth_ratio,
               "motion check: translation allowed, as a fraction of the scene depth");
  m.AddDefault(s + "translation_speed_factor", &o.motion.translation_speed_factor,
               "motion check: plus this times the recent speed times the gap");
  m.AddDefault(s + "rotation_bound_cap_deg", &o.motion.rotation_bound_cap_deg,
               "motion check: the rotation bound never exceeds this (or the speed factor "
               "times one step's recent rotation, if larger), degrees");
  m.AddDefault(s + "translation_bound_cap_depth_ratio", &o.motion.translation_bound_cap_depth_ratio,
               "motion check: the translation bound never exceeds this times the scene depth "
               "(or the speed factor times one step's recent motion, if larger)");
  m.AddDefault(s + "verify_turns_by_tracking", &o.verify_turns_by_tracking,
               "motion check: a pose beyond the rotation bound (within the translation bound) "
               "stands if it fits the points its matches with the nearest registered frame reach");
  m.AddDefault(s + "turn_check_min_num_points", &o.turn_check_min_num_points,
               "... at least this many such points");
  m.AddDefault(s + "turn_check_min_inlier_share", &o.turn_check_min_inlier_share,
               "... and at least this share of them within the pose's inlier threshold");
  m.AddDefault(s + "prior_gate_radius_px", &o.prior_gate_radius_px,
               "implausible pose: retry with correspondences this close to the prediction, px");
  m.AddDefault(s + "min_gated_inlier_share", &o.min_gated_inlier_share,
               "a prior-gated pose with inliers for under half of the keypoints with "
               "correspondences needs this share of the inliers of the best pose over all");
  m.AddDefault(s + "min_num_reference_inliers", &o.min_num_reference_inliers,
               "a pose with this many inliers among the reference's points is refined on "
               "them alone and kept constant in the windowed adjustments (0: off)");
  m.AddDefault(s + "weight_by_point_uncertainty", &o.weight_by_point_uncertainty,
               "weight each inlier of a held pose's refinement by its point's uncertainty "
               "from the point's track");
  m.AddDefault(s + "held_pose_uses_video_points", &o.held_pose_uses_video_points,
               "a held pose's refinement uses the video's points too (weighted by their "
               "uncertainty; needs weight_by_point_uncertainty)");
  m.AddDefault(s + "held_pose_from_reference_ransac", &o.held_pose_from_reference_ransac,
               "a held pose also starts from RANSAC on the reference's correspondences near "
               "the frame's pose when that finds more reference inliers");
  m.AddDefault(s + "correct_drift_on_reacquisition", &o.correct_drift_on_reacquisition,
               "a frame the reference alone re-acquires spreads its correction over the "
               "frames tracked since the reference last held one, and their points");
  m.AddDefault(s + "drift_max_reference_share", &o.drift_max_reference_share,
               "a re-acquisition: the pose over all correspondences kept at most this share "
               "of the reference-alone pose's reference inliers");
  m.AddDefault(s + "triangulate", &o.triangulate, "triangulate new points with temporal frames");
  m.AddDefault(s + "triangulate_with_reference", &o.triangulate_with_reference,
               "new points also from matches with spatial reference candidates (their poses "
               "and points constant)");
  internal::AddTriangulationOptions("SequentialRegistration", &o.triangulation, &m);
  m.AddDefault(s + "max_num_computed_triangulation_pairs", &o.max_num_computed_triangulation_pairs,
               "temporal frames without database matches matched epipolar-guided until a frame "
               "has this many temporal partners with matches (database pairs count first)");
  m.AddDefault(s + "local_ba_interval", &o.local_ba_interval,
               "windowed bundle adjustment every this many registered frames (paper: 10)");
  m.AddDefault(s + "local_ba_window", &o.local_ba_window, "frames of the windowed adjustment");
  m.AddDefault(s + "local_ba_max_iterations", &o.local_ba_max_iterations,
               "iterations of the windowed adjustment");
  m.AddDefault(s + "local_ba_max_outside_observations", &o.local_ba_max_outside_observations,
               "windowed adjustment: a free point's observations outside the window, at "
               "most (-1 = all)");
  m.AddDefault(s + "local_ba_refines_held_poses", &o.local_ba_refines_held_poses,
               "the windowed adjustments refine the poses held by the reference too");
  m.AddDefault(s + "final_ba", &o.final_ba, "final adjustment over all frames and new points");
  m.AddDefault(s + "final_ba_max_iterations", &o.final_ba_max_iterations,
               "iterations of the final adjustment");
  m.AddDefault(s + "final_ba_refines_held_poses", &o.final_ba_refines_held_poses,
               "the final adjustment refines the poses held by the reference too");
  m.AddDefault(s + "final_ba_refines_anchor_points", &o.final_ba_refines_anchor_points,
               "the final adjustment refines the points anchor_register triangulated (the "
               "reference's stay constant)");
  m.AddDefault(s + "final_ba_refines_reference_points", &o.final_ba_refines_reference_points,
               "the final adjustment refines the input model's points too (its poses "
               "constant; off: the reference frozen, as in the paper)");
  internal::AddBundleOptions("SequentialRegistration", &o.bundle, extras, &m);
  m.AddDefault(s + "anchors_yield_to_tracking", &o.anchors_yield_to_tracking,
               "an anchor far from the pose tracking finds for it gives way to tracking, "
               "if tracking comes from an anchor that agreed with it");
  m.AddDefault(s + "anchor_yield_rotation_deg", &o.anchor_yield_rotation_deg,
               "... far: rotation beyond this, degrees");
  m.AddDefault(s + "anchor_yield_distance_depth_ratio", &o.anchor_yield_distance_depth_ratio,
               "... or centre distance beyond this fraction of the median scene depth");
  m.AddDefault(s + "backward_pass", &o.backward_pass,
               "register frames before the earliest anchor backwards");
  m.AddDefault(s + "retry_failed", &o.retry_failed, "retry each failed frame once");
  m.AddDefault(s + "retry_delay", &o.retry_delay, "... after this many later frames");
  m.AddDefault(s + "retry_max_near_steps", &o.retry_max_near_steps,
               "a retry farther from both sides (frames) needs a relocalisation's inliers and "
               "starts its own track");
  m.AddDefault(s + "sandwich_max_span", &o.sandwich_max_span,
               "a retry between two registered frames of one track at most this many frames "
               "apart is bounded by both (the sandwich options below)");
  m.AddDefault(s + "sandwich_across_agreeing_tracks", &o.sandwich_across_agreeing_tracks,
               "... or of two tracks each of whose sides is a plausible motion from the other");
  m.AddDefault(s + "sandwich_min_num_inliers", &o.sandwich_min_num_inliers,
               "pose inliers such a retry needs");
  m.AddDefault(s + "sandwich_max_translation_change_depth_ratio",
               &o.sandwich_max_translation_change_depth_ratio,
               "its translation floor from the interpolation, as a fraction of the scene depth");
  m.AddDefault(s + "sandwich_max_rotation_change_deg", &o.sandwich_max_rotation_change_deg,
               "its rotation floor from the interpolation, degrees");
  m.AddDefault(s + "retry_weak_frames", &o.retry_weak_frames,
               "at the end, register again a frame tracked across a gap (filled later by a "
               "retry or relocalisation) with few inliers; more inliers replace its pose");
  m.AddDefault(s + "weak_frame_max_inliers", &o.weak_frame_max_inliers,
               "... few: below this many inliers");
  m.AddDefault(s + "relocalize", &o.relocalize,
               "after consecutive failures, register by retrieval alone");
  m.AddDefault(s + "max_consecutive_failures", &o.max_consecutive_failures,
               "failures before relocalisation");
  m.AddDefault(s + "relocalization_min_num_inliers", &o.relocalization_min_num_inliers,
               "pose inliers a relocalised frame needs");
  m.AddDefault(s + "relocalize_pieces", &o.relocalize_pieces,
               "after bridge_window_frames failures, place the failed frames as a floating "
               "piece within the motion bound from before the gap, if clearly at one place");
  m.AddDefault(s + "track_back_after_gaps", &o.track_back_after_gaps,
               "a frame that registers after a gap of failures: track the failed frames behind "
               "it from it, backwards, while they register");
  m.AddDefault(s + "far_tracking_starts_track", &o.far_tracking_starts_track,
               "tracking from a frame more than bridge_window_frames back needs a "
               "relocalisation's inliers and starts an unconfirmed track of its own");
  m.AddDefault(s + "bridge_gaps", &o.bridge_gaps,
               "register the frames that failed tracking beside a registered frame against "
               "each other as a floating piece, placed as a whole where that frame's motion "
               "reaches");
  m.AddDefault(s + "bridge_min_frames", &o.bridge_min_frames,
               "consecutive failures before a bridge is tried");
  m.AddDefault(s + "bridge_window_frames", &o.bridge_window_frames,
               "latest failed frames a bridge is built from, at most");
  m.AddDefault(s + "bridge_max_side_gap", &o.bridge_max_side_gap,
               "frames from its registered side a piece may start, at most");
  m.AddDefault(s + "bridge_min_end_inliers", &o.bridge_min_end_inliers,
               "a piece is registered up to its farthest frame with this many own inliers");
  m.AddDefault(s + "bridge_through_trusted_frames", &o.bridge_through_trusted_frames,
               "place a piece by its matches with frames of a trusted track too");
  m.AddDefault(s + "bridge_turns", &o.bridge_turns,
               "chain the failed frames after a frame that was about still by their rotations "
               "(a look round on the spot), the centre held");
  m.AddDefault(s + "turn_max_speed_depth_ratio", &o.turn_max_speed_depth_ratio,
               "a turn starts where the recent speed is at most this fraction of the scene depth "
               "a frame");
  m.AddDefault(s + "turn_max_error_px", &o.turn_rotation.max_error_px,
               "rotation inlier threshold (pixels): parallax beyond it is a move");
  m.AddDefault(s + "turn_max_mean_error_px", &o.turn_max_mean_error_px,
               "a turn ends at a frame whose own correspondences fit the held pose worse (pixels)");
  m.AddDefault(s + "bridge_min_num_inliers", &o.bridge_placement.min_num_inliers,
               "reference correspondences over the whole piece for its placement");
  m.AddDefault(s + "bounded_relocalization", &o.bounded_relocalization,
               "relocalise only within a radius of the motion before the gap, to the one "
               "retrieved place that clearly beats the others");
  m.AddDefault(s + "relocalization_floor_depth_ratio", &o.relocalization_bound.floor_depth_ratio,
               "radius: this fraction of the scene depth ...");
  m.AddDefault(s + "relocalization_speed_factor", &o.relocalization_bound.speed_factor,
               "... plus this times the recent speed times the frames since the last pose");
  m.AddDefault(s + "relocalization_rotation_floor_deg", &o.relocalization_bound.rotation_floor_deg,
               "rotation from the prediction allowed: this (degrees) plus the speed factor times "
               "the recent rotation per frame times the frames");
  m.AddDefault(s + "relocalization_same_place_depth_ratio",
               &o.relocalization_bound.same_place_depth_ratio,
               "poses closer than this fraction of the scene depth are one place");
  m.AddDefault(s + "relocalization_min_inlier_ratio", &o.relocalization_bound.min_inlier_ratio,
               "the place taken needs this many times the inliers of any other in the radius");
  m.AddDefault(s + "revise_contradicted_tracks", &o.revise_contradicted_tracks,
               "a frame the motion cannot reach from an unconfirmed track beside it puts that "
               "track on trial: registered again from the frame, kept so if as many frames "
               "register observing more reference points, else restored");
  m.AddDefault(s + "revision_min_support_ratio", &o.revision_min_support_ratio,
               "the re-registered track needs more than this times the reference observations "
               "it had");
  m.AddDefault(s + "revision_must_resolve_contradiction", &o.revision_must_resolve_contradiction,
               "the re-registered track is kept only if the motion from it then reaches the "
               "frame");
  m.AddDefault(s + "drop_contradicted_retries", &o.drop_contradicted_retries,
               "retried frames, two or more in a row, whose motion reaches neither registered "
               "frame beside them (beyond the translation bound) are taken out again, and "
               "their gap is not retried");
  m.AddDefault(s + "drop_contradicted_weak_retries", &o.drop_contradicted_weak_retries,
               "a retry with fewer than weak_frame_max_inliers inliers that the motion from a "
               "registered frame beside it cannot reach is taken out again");
  m.AddDefault(s + "intrinsics_from_reference", &o.intrinsics_from_reference,
               "a frame camera missing from the model takes the intrinsics of the reference "
               "camera of its model and size");
  m.AddDefault(s + "refine_intrinsics", &o.refine_intrinsics,
               "final adjustment: refine intrinsics of frame cameras no reference image uses");
  m.AddDefault(s + "feature_cache_size", &o.feature_cache_size,
               "images whose features stay in memory");
  m.AddDefault(s + "checkpoint_interval", &o.checkpoint_interval,
               "write OUT.checkpoint (model + state) every this many frames; 0: never");
  m.AddCheck("SequentialRegistration", [&] { return o.Check(); });
}

}  // namespace internal

int RunSequentialRegister(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    RegistrationPaths paths;
    bool write_computed_matches = false;
    bool write_matches_to_database = false;
    bool resume = false;
    SequentialRegistrationOptions o;
    internal::RegistrationCliExtras extras;

    OptionManager m(kCommand, kUsage);
    AddRegistrationPathOptions(
        "COLMAP database.db (read only unless --write_matches_to_database 1)",
        "augmented model folder (anchor_register output)",
        "frames in time order, anchors included (default: database images outside the "
        "reference, by name)",
        &paths, &m);
    m.AddDefault("resume", &resume,
                 "continue from OUT.checkpoint (left by an interrupted run) if it exists");
    m.AddDefault("write_computed_matches", &write_computed_matches,
                 "write the matches computed here to OUT/matches.txt (matches_importer format)");
    m.AddDefault("write_matches_to_database", &write_matches_to_database,
                 "store the computed matches in the database (opens it read-write)");
    internal::AddSequentialRegistrationOptions(&o, &extras, &m);
    const ParseStatus status = m.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;
    internal::ApplyExtras(extras, &o.pose, &o.bundle);
    o.record_computed_matches = write_computed_matches || write_matches_to_database;

    AtomicOutputDir output(paths.output_path, paths.overwrite);
    RequireFile(paths.database_path, "--database_path");
    RequireDirectory(paths.input_path, "--input_path");
    const fs::path checkpoint_path =
        fs::path(fs::path(paths.output_path).lexically_normal().string() + ".checkpoint");
    Reconstruction model = ReadReconstruction(paths.input_path);
    SequentialRegistrationSummary summary;
    {
      const Database database = Database::Open(paths.database_path);
      // Frames from the input model (a checkpoint's model holds frames too).
      const RegistrationInputs inputs =
          ReadRegistrationInputs(paths, database, model, /*require_anchor_list=*/true);
      std::unique_ptr<RegistrationState> resume_state;
      if (resume && fs::exists(checkpoint_path)) {
        resume_state = std::make_unique<RegistrationState>(ReadCheckpoint(checkpoint_path, &model));
        LOG(INFO) << "resuming from " << checkpoint_path.string();
      } else if (resume) {
        LOG(INFO) << "no " << checkpoint_path.string() << ": starting from the anchors";
      }
      ProgressLine progress(kCommand);
      SequentialRegistrationHooks hooks;
      hooks.progress = [&](const RegistrationProgress& p) { progress.Update(p); };
      hooks.checkpoint = [&](const Reconstruction& current, const RegistrationState& state) {
        WriteCheckpoint(current, state, checkpoint_path);
      };
      hooks.resume = resume_state.get();
      summary = RegisterSequence(database, inputs.frames, o, &model, inputs.retrieval, hooks);
    }
    WriteRegistrationOutputs(model, summary.frames, output.path());
    if (write_computed_matches) {
      WriteMatchList(model, summary.computed_matches, output.path() / "matches.txt");
    }
    if (write_matches_to_database) {
      const size_t num =
          internal::WriteMatchesToDatabase(paths.database_path, summary.computed_matches);
      LOG(INFO) << "wrote " << num << " computed pairs to " << paths.database_path;
    }
    output.Commit();
    fs::remove_all(checkpoint_path);
    RemoveStaleTempSiblings(checkpoint_path);  // a checkpoint write a kill cut short
    const size_t num_frames = summary.frames.size();
    LOG(INFO) << summary.num_registered << " of " << num_frames << " frames registered ("
              << 100.0 * summary.num_registered / std::max<size_t>(1, num_frames) << "%), "
              << summary.num_new_points << " new points; registration "
              << summary.registration_time_s << " s ("
              << num_frames / std::max(1e-9, summary.registration_time_s)
              << " frames/s), final adjustment " << summary.final_ba_time_s << " s; wrote "
              << output.final_path().string();
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
