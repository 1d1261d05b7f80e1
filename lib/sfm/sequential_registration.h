// Sequential registration (Taira et al., Sec. 2.2, "recursive 3D
// reconstruction"): starting at the earliest registered anchor, each frame is
// matched with spatial neighbours of its predicted pose, retrieval candidates
// and the last registered frames; its 2D-3D correspondences (reference points
// and points triangulated from earlier frames) give a P3P LO-RANSAC pose that
// must be a plausible motion from the prediction; new points are triangulated
// with the temporal frames; a windowed bundle adjustment runs every few
// registered frames and a final one over all frames, the reference frozen.
// Beyond the paper: a backward pass for frames before the earliest anchor,
// one retry of failed frames once later frames added points, relocalisation
// by retrieval alone after consecutive failures, later anchors as drift checks
// (an anchor that contradicts confirmed tracking yields to it; one that
// contradicts unconfirmed tracking has that tracking redone from it).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimators/pure_rotation.h"
#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/candidate_matching.h"
#include "sfm/floating_piece.h"
#include "sfm/frame_pose.h"
#include "sfm/frame_triangulation.h"
#include "sfm/motion_model.h"
#include "sfm/registration_bundle.h"
#include "sfm/registration_log.h"

namespace anchorloc {

struct SequentialRegistrationOptions {
  // Spatial candidates: reference images nearest the predicted pose.
  bool use_spatial_candidates = true;
  int num_spatial_neighbors = 10;       // images
  double spatial_max_angle_deg = 60.0;  // between optical axes
  int spatial_num_searched = 50;        // nearest centres examined
  // Retrieval candidates: reference images with the most verified matches
  // in the database (or from --retrieval_list_path), paper: 20.
  bool use_retrieval_candidates = true;
  int num_retrieval_candidates = 20;
  // Temporal candidates: registered frames nearest in time, paper: 25.
  bool use_temporal_candidates = true;
  int num_temporal_neighbors = 25;
  // Registered frames farther away in the sequence (frames) are not used as
  // temporal candidates, nor for the velocity of the prediction.
  int max_temporal_gap = 50;
  int max_velocity_gap = 5;

  // Matching: database inliers where present, else guided (radius 20 px) or
  // brute force; computed pairs need >= 15 matches.
  CandidateMatchingOptions matching;
  // 3D points kept per keypoint (by votes) for RANSAC to choose from.
  int max_correspondences_per_keypoint = 4;
  // Pose: RANSAC threshold 8 px, >= 30 inliers.
  FramePoseOptions pose;
  // Motion plausibility bounds (degrees, fraction of scene depth, factors
  // on the recent speed).
  MotionCheckOptions motion;
  // A pose that turned beyond the motion check's rotation bound, its centre
  // within the translation bound, is taken where tracking shows that turn:
  // of the 3D points that the frame's matches with its nearest registered
  // temporal candidate reach (at least turn_check_min_num_points), at least
  // turn_check_min_inlier_share reproject within the pose's inlier threshold.
  // Sparsely sampled frames turn further a step than the bound allows (21 to
  // 29 degrees on Herz-Jesus-P25 with 1 image in 5 as the reference); a pose
  // at a copy round a ring fits none of the points the frame before it saw.
  bool verify_turns_by_tracking = true;
  int turn_check_min_num_points = 30;
  double turn_check_min_inlier_share = 0.5;
  // RANSAC first on the correspondences within this radius (pixels) of the
  // prediction; on all of them if that gives no plausible pose.
  double prior_gate_radius_px = 60.0;
  // A prior-gated pose with inliers for under half of the keypoints with
  // correspondences is kept only if it has at least this share of the
  // inliers of the best pose over all correspondences (that pose replaces it
  // if plausible; else the frame fails this attempt).
  double min_gated_inlier_share = 0.25;
  // A pose with at least this many inliers among the reference's points
  // (not those anchor_register triangulated) is refined on those alone, as a single image would be,
  // and stays constant while the frame is registered (the adjustments refine it with
  // local_ba_refines_held_poses and final_ba_refines_held_poses); points triangulated from the
  // video only count and link its inliers. 0: all inliers refine every pose and every frame is
  // adjusted.
  int min_num_reference_inliers = 50;
  // The refinement of a held pose weights each inlier by its 3D point's
  // uncertainty, propagated from the point's track (ReprojectionSqrtInformation):
  // a reference point seen by two nearby images counts less than one that
  // many images fix. With held_pose_uses_video_points, the video's points
  // (and the anchors') refine a held pose too, weighted alike; their poses'
  // errors are not in the weight (docs/benchmark.md section 4: this helps
  // the wide-baseline photo series and costs the drive).
  bool weight_by_point_uncertainty = false;
  bool held_pose_uses_video_points = false;
  // A frame with at least min_num_reference_inliers correspondences to the
  // reference's points within prior_gate_radius_px of its pose also gets a
  // pose from RANSAC on those alone; the held pose is refined from whichever
  // of it and the pose over all correspondences has more reference inliers.
  // The latter can follow a misplaced anchor's points, and its reference
  // inliers are then only those a wrong pose still explains
  // (docs/benchmark.md section 4, session 24).
  bool held_pose_from_reference_ransac = true;
  // A tracked frame that the reference alone re-acquires (the pose above from
  // the reference's RANSAC, where the pose over all correspondences kept at
  // most drift_max_reference_share of its reference inliers) shows how far
  // the video's points drifted since the last frame the reference held. That
  // correction is spread over the frames between by the path travelled, the
  // points they observe with it (SpreadDriftCorrection); the frame then links
  // the video's points it would otherwise leave, and after it commits those
  // frames are adjusted (docs/benchmark.md section 4, session 32).
  bool correct_drift_on_reacquisition = true;
  double drift_max_reference_share = 0.5;

  // New points from matches with the temporal frames (angle >= 1.5 deg,
  // reprojection <= 4 px).
  bool triangulate = true;
  // New points from the frame's database matches with its spatial reference
  // candidates too: their keypoints without a point join new points, their
  // poses and points staying as they are (as colmap's mapper does with fixed
  // existing images). Ties the video's points to the reference's constant
  // views (docs/benchmark.md section 4, session 23).
  bool triangulate_with_reference = true;
  FrameTriangulationOptions triangulation;
  // Temporal frames without database matches get epipolar-guided matches for
  // triangulation while the frame has fewer than this many temporal partners
  // with matches (the database's count first): the GEMM over all descriptors
  // is most of a frame's cost where the database holds the nearest pairs.
  int max_num_computed_triangulation_pairs = 3;

  // Windowed bundle adjustment every local_ba_interval registered frames
  // over the last local_ba_window registered frames; final one over all.
  int local_ba_interval = 10;
  int local_ba_window = 10;
  int local_ba_max_iterations = 10;
  // Constant-pose observations a free point brings in from frames outside the
  // window, at most (< 0: all); bounds the windowed adjustment's cost.
  int local_ba_max_outside_observations = 3;
  // The windowed adjustments refine the poses held by the reference too (not
  // the bridged or turned frames held by the gap logic), as the final one
  // does. Off: on the real sequences the final output gains little (the drive
  // 20.09 -> 18.38 mm median; with 19 frames and no reference image, mean 48.1
  // -> 44.2 mm, median 19.3 -> 19.7), and the drive's registration takes
  // twice as long (docs/benchmark.md section 4, session 28).
  bool local_ba_refines_held_poses = false;
  bool final_ba = true;
  int final_ba_max_iterations = 50;
  // The final adjustment refines the poses held by the reference too (not
  // the bridged or turned frames held by the gap logic).
  bool final_ba_refines_held_poses = true;
  // The final adjustment refines the points anchor_register triangulated,
  // as it does the video's own: they carry the anchor's pose error, and
  // frozen, they hold an anchor that is off where it is (the anchor's pose is
  // free). The reference's points stay constant.
  bool final_ba_refines_anchor_points = true;
  // The final adjustment refines the points of the input model (the
  // reference's and the anchors') too, its poses still constant, as colmap's
  // mapper with fixed existing images does. Off: the paper's frozen reference
  // (the output's reference points are the input's, bit for bit).
  bool final_ba_refines_reference_points = false;
  RegistrationBundleOptions bundle;

  // Beyond the paper.
  // An anchor whose pose is farther from the pose tracking finds for it than
  // these bounds (degrees; centre distance over the median depth of the
  // frame's points) disagrees with tracking. Tracking is confirmed if the
  // anchor (or relocalised frame) it started from was met by an anchor that
  // agreed. If so, the anchor is taken for a repeated part and gives way to
  // tracking (its observations unlinked, the tracked pose's inliers linked).
  // If not, the anchor is kept and the frames tracked from that start (it
  // too, if an anchor) are removed and registered again backwards from it.
  // Off: anchors are always kept, and nothing is registered again.
  bool anchors_yield_to_tracking = true;
  double anchor_yield_rotation_deg = 10.0;
  double anchor_yield_distance_depth_ratio = 0.5;
  bool backward_pass = true;  // frames before the earliest anchor
  bool retry_failed = true;   // retry a failed frame once
  int retry_delay = 5;        // ... after this many later frames
  // A retry farther than this from the registered frames on both sides
  // (frames) rests on an interpolation over a long gap, which a dash or a
  // turn breaks, and a repeated part can sit there: it needs
  // relocalization_min_num_inliers and starts a track of its own, as a
  // relocalisation does (nearer, it joins the nearer side's track).
  int retry_max_near_steps = 5;
  // A retry between two registered frames of one track at most
  // sandwich_max_span frames apart (a frame or two passed over in a weak
  // moment: a blurred frame, one whose matches reach only later frames) has
  // both to bound it. It needs only sandwich_min_num_inliers, and its pose
  // must also pass the motion check from their interpolation with the
  // tighter floors below (`motion`'s speed factors and caps): a few inliers
  // fix a pose loosely, and only a pose close to the interpolation is taken.
  int sandwich_max_span = 4;  // frames from one side to the other
  // The two sides may be of two tracks that agree across the gap: each a
  // plausible motion from the other (`motion`'s bounds), as where a
  // relocalisation came back onto the path a track had left.
  bool sandwich_across_agreeing_tracks = true;
  int sandwich_min_num_inliers = 12;
  double sandwich_max_translation_change_depth_ratio = 0.05;
  double sandwich_max_rotation_change_deg = 3.0;
  // A frame tracked across a gap (forward or backward, the frame it would
  // have been tracked from registered after it by a retry or a
  // relocalisation) with fewer than weak_frame_max_inliers inliers is
  // registered once more as a retry at the end; the new pose replaces it if
  // it has more inliers. It had only the points of frames before the gap,
  // and a few of those can fit a wrong pose within the gap's wide motion
  // bound (docs/benchmark.md section 4, session 25).
  bool retry_weak_frames = true;
  int weak_frame_max_inliers = 60;
  bool relocalize = true;  // retrieval alone after failures
  int max_consecutive_failures = 5;
  int relocalization_min_num_inliers = 60;
  // Relocalisation bounded by the motion before the gap (ChooseRelocalization):
  // retrieval and the reference images nearest the prediction as candidates,
  // one pose per place of them, taken only within the bound and clearly the
  // strongest; else the frame stays unregistered this attempt. Off (the
  // default): retrieval alone, the pose over all its correspondences,
  // anywhere. Off because it does not yet fix what it is for: on the faint
  // dash stress (docs/benchmark.md section 6) the true place, beyond a
  // prediction the dash outran, is never among the candidates.
  bool bounded_relocalization = false;
  // Bridging (issue #16; BridgeGap): a weak stretch's failed frames, at least
  // bridge_min_frames and at most bridge_window_frames of them, next to a
  // registered frame (its side), as a floating piece placed as a whole by
  // their correspondences (at least bridge_placement.min_num_inliers over
  // the piece, and relocalization_bound.min_inlier_ratio times those of any
  // other place), kept only if it starts within bridge_max_side_gap frames
  // of its side and the motion from the side reaches it (`motion`'s bounds).
  // Tried on the pass while 5 to 10 frames have failed since the last
  // registered frame (the side), and backwards from a frame that registers
  // after 5 or more failures, again from the far end of each piece kept. Its
  // frames are registered as "bridged", on a track of their own
  // (unconfirmed, as a relocalisation's).
  bool bridge_gaps = true;
  int bridge_min_frames = 5;
  int bridge_window_frames = 10;
  double bridge_max_side_gap = 2.0;  // frames
  // Matches of a pair of the piece's frames it is built from, at most.
  int bridge_max_matches_per_pair = 500;
  // The piece's frames are registered from the side up to its farthest frame
  // with this many inliers of its own (beyond, its shape is extrapolated).
  int bridge_min_end_inliers = 5;
  // A piece is placed by its verified matches with registered frames of a
  // trusted track too (their points, reference or the video's), not only
  // with reference images: the frames beside the gap fix its true place
  // where the reference's evidence is faint and a copy's nearly as strong.
  bool bridge_through_trusted_frames = true;
  // Relocalisation by a piece (RelocalizePiece): once bridge_window_frames
  // frames have failed in a row, tracking and relocalisation with them,
  // every bridge_min_frames-th failure tries those frames as a floating
  // piece with no side (not within bridge_window_frames of a trusted track,
  // which bridges from its side or not at all), placed by their
  // correspondences; kept if it has relocalization_min_num_inliers inliers
  // over the piece, beats every other place by
  // relocalization_bound.min_inlier_ratio, and lies within the
  // relocalisation bound of the motion before the gap (its speed at least
  // the reference's step) and, after a trusted track, within its translation
  // bound. Registered as relocalised, unconfirmed.
  bool relocalize_pieces = true;
  // A frame that registers after bridge_min_frames or more failures in a row
  // (tracked, relocalised, an anchor; not a piece in a gap): the failed
  // frames behind it are tracked from it, backwards from the pass, while
  // they register (a backward pass from the new point), after any bridging
  // from it.
  bool track_back_after_gaps = true;
  // Tracking from a registered frame more than bridge_window_frames back
  // needs relocalization_min_num_inliers and starts a track of its own
  // (unconfirmed, as a far retry's): a prediction that old neither keeps a
  // copy out nor carries its track's trust.
  bool far_tracking_starts_track = true;
  // Where a piece cannot start because the probe only turned (no baseline),
  // the failed frames after a frame that was about still (recent speed at
  // most turn_max_speed_depth_ratio of the scene depth a frame) are chained
  // by their rotations (turn_rotation), the centre held; at least
  // turn_min_frames of them (BridgeTurn).
  bool bridge_turns = true;
  double turn_max_speed_depth_ratio = 0.02;
  int turn_min_frames = 3;
  // A frame with turn_min_correspondences or more ends the turn where its
  // inliers fit the held pose worse than turn_max_mean_error_px on average
  // (pixels): the probe has set off.
  int turn_min_correspondences = 10;
  double turn_max_mean_error_px = 2.5;
  PureRotationOptions turn_rotation;
  FloatingPieceOptions bridge_piece;
  PiecePlacementOptions bridge_placement;
  RelocalizationBoundOptions relocalization_bound;
  // A registered frame (or anchor) that the motion from the registered frame
  // beside it cannot reach, where that frame's track no anchor confirmed,
  // puts that track on trial: its frames are registered again from the
  // frame, and stay so if as many register and they observe more than
  // revision_min_support_ratio times the reference points they did; else
  // they are restored.
  bool revise_contradicted_tracks = true;
  double revision_min_support_ratio = 1.0;
  // ... and only if the motion from the piece's frame nearest `index` then
  // reaches it: registered again where they were, the piece stands on its
  // own, and `index` is what is off.
  bool revision_must_resolve_contradiction = true;
  // A retry with fewer than weak_frame_max_inliers inliers that the motion
  // from a registered frame beside it cannot reach, once the revisions are
  // done, is taken out (and not relocalised): with a sparse sampling a few
  // inliers fit a wrong pose within the wide bound of the side it was
  // retried from (docs/benchmark.md section 4, session 27).
  bool drop_contradicted_weak_retries = true;
  // Retried frames that a gap's interpolated prediction placed, two or more
  // in a row, are taken out again if the motion at the piece's ends misses
  // both registered frames beside it by more than the translation bound (out
  // and back unseen on both sides: a repeated part at the interpolation); the
  // gap's frames are then not retried again.
  bool drop_contradicted_retries = true;

  // A frame camera missing from the model takes the intrinsics of the
  // reference camera of its model and size (see AddCameraIfMissing).
  bool intrinsics_from_reference = true;
  // Refine, in the final adjustment, the intrinsics of frame cameras that no
  // reference image uses.
  bool refine_intrinsics = false;
  // Images whose features stay in memory.
  int feature_cache_size = 256;
  // Keep the matches computed here for output (matches.txt / database).
  bool record_computed_matches = false;
  // Hand a checkpoint (model + RegistrationState) to the hook every this many
  // processed frames; 0: never.
  int checkpoint_interval = 100;

  bool Check() const;
};

struct SequentialRegistrationSummary {
  std::vector<FrameRecord> frames;  // in frame order
  size_t num_registered = 0;
  size_t num_new_points = 0;
  size_t num_local_bundle_adjustments = 0;
  RegistrationBundleSummary final_bundle;
  double registration_time_s = 0.0;  // passes (without the final BA)
  double final_ba_time_s = 0.0;
  // Tracks registered again from a frame that contradicted them, and trials
  // that left them as they were (ReviseContradictedPieces).
  size_t num_revisions = 0;
  size_t num_revision_trials_lost = 0;
  // Retried frames taken out again (DropPieceContradictingBothSides).
  size_t num_retried_frames_dropped = 0;
  // Weak tracked frames whose pose a retry at the end replaced (RetryWeakFrames).
  size_t num_weak_frames_replaced = 0;
  // Computed matches (if recorded): (frame, other) -> matches from frame.
  std::map<std::pair<image_t, image_t>, std::vector<FeatureMatch>> computed_matches;
};

struct RegistrationState;

// Callbacks of a run and the state to resume from.
struct SequentialRegistrationHooks {
  // After each frame.
  std::function<void(const RegistrationProgress&)> progress;
  // Every options.checkpoint_interval frames, between two frames.
  std::function<void(const Reconstruction&, const RegistrationState&)> checkpoint;
  // Continue this state (from ReadCheckpoint; `model` must be the checkpoint's
  // model and `frame_names` the same list) instead of starting at the anchors.
  const RegistrationState* resume = nullptr;
};

// Registers `frame_names` (in time order) into `model`, which holds the
// reference and the registered anchors (the frames already in it). Every
// image of the model not among the frames is reference: its pose, camera
// and points are never changed; all points of the input model stay constant.
// Throws anchorloc::Error if a frame is not in the database, no frame is
// registered in the model, or the model does not belong to the database.
// `retrieval` (may be empty) maps a frame to its retrieval list (image ids,
// best first), replacing the database ranking.
SequentialRegistrationSummary RegisterSequence(
    const Database& database, const std::vector<std::string>& frame_names,
    const SequentialRegistrationOptions& options, Reconstruction* model,
    const std::map<image_t, std::vector<image_t>>& retrieval = {},
    const SequentialRegistrationHooks& hooks = SequentialRegistrationHooks());

namespace internal {
class SequentialRegistrar;
}

// Sequential registration of frames that arrive one at a time (a live video):
// Start registers the frames so far, forward from the earliest anchor in the
// model and then backward before it; Add registers one more frame as the
// forward pass would (and the retries due by then); Finish runs the retries
// left and the final adjustment. What RegisterSequence does, but the forward
// pass waits for its frames. A frame the model holds when added is an anchor,
// checked against tracking as later anchors are. The database must hold each
// frame before it is added, and outlive this object, as the model must.
class LiveSequenceRegistration {
 public:
  // Throws as RegisterSequence does. `retrieval` as RegisterSequence's, for
  // the frames so far.
  LiveSequenceRegistration(const Database& database, const std::vector<std::string>& frame_names,
                           const SequentialRegistrationOptions& options, Reconstruction* model,
                           std::map<image_t, std::vector<image_t>> retrieval = {});
  ~LiveSequenceRegistration();

  void Start();
  // Throws if the frame is not in the database, is a reference image or was
  // added before, or after Finish. `retrieval`: the frame's retrieval list
  // (image ids, best first; empty: the database's ranking).
  void Add(const std::string& frame_name, const std::vector<image_t>& retrieval = {});
  // The frames (indices, in the order given and added) registered since the
  // last call, in frame order.
  std::vector<size_t> TakeNewlyRegistered();
  // A registered frame's current pose.
  const Rigid3d& CamFromWorld(size_t index) const;
  SequentialRegistrationSummary Finish();

 private:
  // The frames' lists, grown by Add (the registrar reads it as it goes).
  std::map<image_t, std::vector<image_t>> retrieval_;
  std::unique_ptr<internal::SequentialRegistrar> registrar_;
  const Database* database_;
  std::vector<char> reported_;  // per frame: returned by TakeNewlyRegistered
};

}  // namespace anchorloc
