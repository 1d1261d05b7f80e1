// SequentialRegistrar, the state machine behind RegisterSequence
// (sfm/sequential_registration.h); internal to lib/sfm. Its state is a
// RegistrationState (sfm/registration_checkpoint.h), which checkpoints save
// as it is. registrar.cc runs the passes, retries and bundle adjustments;
// registrar_anchors.cc decides between an anchor and the tracking that
// reaches it; registrar_frame.cc estimates one frame's pose.
#pragma once

#include <memory>
#include <optional>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "sfm/feature_cache.h"
#include "sfm/floating_piece.h"
#include "sfm/motion_model.h"
#include "sfm/pair_index.h"
#include "sfm/reference_index.h"
#include "sfm/registration_bundle.h"
#include "sfm/registration_checkpoint.h"
#include "sfm/sequential_registration.h"
#include "util/timer.h"

namespace anchorloc::internal {

class SequentialRegistrar {
 public:
  SequentialRegistrar(const Database& database, const std::vector<std::string>& frame_names,
                      const SequentialRegistrationOptions& options, Reconstruction* model,
                      const std::map<image_t, std::vector<image_t>>& retrieval,
                      const SequentialRegistrationHooks& hooks);

  SequentialRegistrationSummary Run();

  // Live (LiveSequenceRegistration): the frames so far, forward from the
  // earliest anchor and then backward before it; one more frame at the end,
  // registered as the forward pass would; the retries left and the final
  // adjustment.
  void StartLive();
  void AppendLive(const DatabaseImage& image);
  SequentialRegistrationSummary FinishLive();
  bool IsRegistered(size_t index) const { return state_.frames[index].registered; }
  size_t NumFrames() const { return state_.frames.size(); }
  const Rigid3d& Pose(size_t index) const;

 private:
  // What a frame attempt may use.
  enum class Mode { kTrack, kRetry, kRelocalize, kAnchorCheck };

  // The outcome of estimating one frame's pose (nothing committed yet).
  struct Attempt {
    bool success = false;
    FramePoseEstimate estimate;
    std::vector<Correspondence2D3D> correspondences;
    std::vector<CandidateMatches> matches;
    // A retry farther than retry_max_near_steps from both sides (FarRetry).
    bool far_retry = false;
    // Tracking from a frame more than bridge_window_frames back
    // (far_tracking_starts_track).
    bool far_track = false;
    // The pose over all correspondences, where the reference alone
    // re-acquired the frame (correct_drift_on_reacquisition).
    std::optional<Rigid3d> drifted_cam_from_world;
  };

  // Passes and adjustments (registrar.cc).
  // A frame at the end of the sequence (an anchor if the model has it).
  void AddFrame(const DatabaseImage& image);
  // The retries left, the final adjustment and the summary.
  SequentialRegistrationSummary Finish();
  // A registered frame's track confidence, place state, confidence and, on
  // an unconfirmed track whose first frame had a rival place, the rival
  // ratio and alternative centre.
  void DescribePlace(size_t index, FrameRecord* record) const;
  void StartFromAnchors();
  void ResumeFrom(const RegistrationState& state);
  void RunPass(int direction);
  void MaybeCheckpoint();
  // The farthest frame reached from the registered `index` walking `step`
  // (+1 or -1) over registered frames; `index` if its neighbour is not.
  size_t RegisteredRunEnd(size_t index, int step) const;
  // A frame that registers after bridge_min_frames or more failures (and
  // whatever bridging registered beside it): the failed frames behind it
  // tracked from it, away from the pass, while they register
  // (track_back_after_gaps).
  void TrackBack(size_t index);
  // Estimates and commits one frame's pose; true if it stays registered.
  // `dropped` (may be null) tells a retried frame whose piece was dropped
  // (DropPieceContradictingBothSides) from one that found no pose.
  bool RegisterFrame(size_t index, Mode mode, RegistrationMethod method, bool* dropped = nullptr);
  void RetryPending(size_t current, bool all);
  // At the end: each frame still unregistered that now lies between two
  // frames of one track (Sandwiched) is retried once more, while any such
  // retry registers (its own retry may have come before a neighbour did).
  void RetrySandwiched();
  // Registers again, as retries, the weak frames tracked across a gap that
  // was filled later (options retry_weak_frames); keeps the pose with more
  // inliers.
  void RetryWeakFrames();
  // What a trial registration changes (the model, the state, the matches
  // computed meanwhile), kept to undo it.
  struct Snapshot {
    Reconstruction model;
    RegistrationState state;
    SequentialRegistrationSummary summary;
  };
  Snapshot TakeSnapshot() const;
  void Restore(Snapshot snapshot);
  void Commit(size_t index, Attempt* attempt);
  // Before a re-acquired frame `index` on the track `root` commits: its
  // correction spread over the frames tracked to it since the last one the
  // reference held, an anchor or a held frame (SpreadDriftCorrection); its
  // inliers counted again at its pose. Returns the frames moved.
  std::vector<image_t> CorrectDrift(size_t index, long root, Attempt* attempt);
  // Adjusts the poses of `frames` (those of the others constant) and the
  // points of this run they see, within the windowed adjustment's bounds:
  // the windowed adjustment, and after a re-acquired frame commits the frames
  // CorrectDrift moved.
  RegistrationBundleSummary AdjustWindow(const std::vector<image_t>& frames);
  // True for a point of the reference (not one anchor_register or this run
  // triangulated): ids up to max_reference_point3D_id.
  bool IsReferencePoint(point3D_t point3D_id) const;
  // True for a match with a reference image that reaches a reference point:
  // what a held pose is refined on.
  bool IsReferenceCorrespondence(const Correspondence2D3D& correspondence) const;
  // The largest point id a match with `image_id` may propose: a reference
  // image proposes only the points the model had before the run, not the new
  // ones it joined (triangulate_with_reference), which the frames that made
  // them propose. Else a copy the video passed would offer more points than
  // an unvisited true place to a relocalisation.
  point3D_t MaxProposedPoint3DId(image_t image_id) const;
  // True if the frame observes at least min_num_reference_inliers reference
  // points: the reference holds its pose, which the adjustments refine only
  // with local_ba_refines_held_poses and final_ba_refines_held_poses.
  bool HeldByReference(image_t image_id) const;
  void LocalBundleAdjustment();
  void FinalBundleAdjustment();
  void ReportProgress();

  // Anchors reached by tracking (registrar_anchors.cc).
  void CheckAnchor(size_t index);
  // Replaces an anchor's pose and links by the tracked attempt's.
  void YieldAnchorToTracking(size_t index, Attempt* attempt);
  // True if the tracked pose of an anchor's record is beyond the yield bounds.
  bool AnchorFarFromTracking(const FrameRecord& record) const;
  // The track root of the registered frame a `mode` prior for `index` comes
  // from (for retries the nearer side); `index` itself if there is none.
  long PriorRoot(size_t index, Mode mode) const;
  // Removes the frames tracked from `root` (an anchor among them stops being
  // one) and registers them again from `kept`, moving `step` (+1 or -1)
  // away from it over them.
  void RetrackFrom(size_t kept, long root, int step);
  // True if the track from `root` is trusted: an anchor placed it, or an
  // anchor it reached agreed.
  bool Trusted(long root) const;
  // Takes a registered frame out of the model: its observations go, points
  // left with fewer than two observations too, and it counts as unregistered.
  void Deregister(size_t index);
  // After `index` is registered (or an anchor reached): the nearest
  // registered frame on either side whose track is another one that no
  // anchor confirmed, if the motion from it cannot reach `index`, is on a
  // wrong place or `index` is. That piece is put on trial: registered again
  // from `index` (RetrackFrom), and kept so if as many of its frames
  // register, observing more than revision_min_support_ratio times the
  // reference points they did; else restored as it was.
  void ReviseContradictedPieces(size_t index);
  // After a retry registers `index`: its piece (the registered frames around
  // it at most max_velocity_gap apart), if retries registered all of it and
  // it has two frames or more, is taken out again when the motion at each of
  // its ends reaches neither registered frame beside it. A retry in a gap of
  // up to twice retry_max_near_steps is predicted by interpolating the two
  // sides, which assumes the probe went straight; where it went out and
  // back, a repeated part can sit at the interpolation, and frames placed
  // there move against both sides. A true piece may turn back on one side,
  // rarely on both. True if taken out (its
  // frames are then not retried again).
  bool DropPieceContradictingBothSides(size_t index);
  // The nearest registered frame on `side` (-1 or +1) of `index` and its
  // motion check of `index`, if that motion cannot reach it; else nothing.
  struct Contradiction {
    size_t neighbor = 0;
    MotionCheckResult check;
  };
  std::optional<Contradiction> ContradictingNeighbor(size_t index, int side) const;
  // After a retry registers `index` with fewer than weak_frame_max_inliers
  // inliers, and the revisions left it: taken out again if a registered
  // frame beside it still cannot reach it. A few inliers fit a wrong pose
  // within a sparse sampling's wide bound from one side; the other side's
  // frames stood when registered again from it. True if taken out.
  bool DropWeakRetryContradicted(size_t index);
  // Observations of reference points by the registered frames among `frames`.
  size_t ReferenceSupport(const std::vector<size_t>& frames) const;

  // Bridging (registrar_bridge.cc): the failed frames next to the
  // registered frame `side`, walking `outward` (+1 or -1; at most max_frames
  // and bridge_window_frames), as a floating piece (BuildFloatingPiece on
  // the database's verified matches among them), placed by their keypoints'
  // reference points and those of frames on trusted tracks (PlacePiece,
  // through the database's verified matches). Kept if it starts within
  // bridge_max_side_gap frames of `side`, the motion from `side` reaches it
  // (CheckMotion), and its place has at least
  // relocalization_bound.min_inlier_ratio times the inliers of the strongest
  // other place (a second placement without the first's inliers): each
  // placed frame is then registered (kBridged) on a new, unconfirmed track
  // rooted at the piece's frame nearest `side`, which keeps that other place
  // as its rival; the piece's points join the model. True if kept.
  bool BridgeGap(size_t side, int outward, size_t max_frames);
  // Relocalisation by a piece (relocalize_pieces): the bridge_window_frames
  // failed frames up to `index` (walking back, none registered), unless they
  // start within bridge_window_frames of a trusted track, as a floating
  // piece placed by their pooled correspondences, kept if the placement has
  // relocalization_min_num_inliers inliers and ChooseRelocalization takes it
  // over the strongest other place, both judged at the piece's frame nearest
  // the last registered frame before the gap (the prior's speed at least the
  // reference's step: the probe may have set off in the gap). Its frames are
  // registered as relocalised on a new, unconfirmed track rooted at its
  // frame nearest `index`. True if kept.
  bool RelocalizePiece(size_t index);
  // A piece built from the failed frames `members` (the first where it
  // starts) and placed as a whole; nullopt if none joins or it is not placed.
  struct PieceTrial {
    std::vector<size_t> members;
    std::vector<PieceFrame> frames;
    FloatingPiece piece;
    // Pooled correspondences (PooledCorrespondences), over the piece and per
    // member.
    std::vector<PieceWorldCorrespondence> correspondences;
    std::vector<std::vector<Correspondence2D3D>> frame_correspondences;
    PiecePlacement placement;  // the strongest
    size_t first = 0;          // the first member in the piece
    double depth = 0.0;        // its median point depth once placed (world units)
  };
  // `pooled`, if not empty, holds each member's PooledCorrespondences,
  // computed by the caller (in the model's present state).
  std::optional<PieceTrial> BuildPieceTrial(
      std::vector<size_t> members, const std::string& context,
      std::vector<std::vector<Correspondence2D3D>> pooled = {});
  // The unregistered frames from `start` walking `step` (+1 or -1), at most
  // max_frames, up to the first registered one.
  std::vector<size_t> FailedRun(long start, int step, size_t max_frames) const;
  // The strongest placement without the correspondences `used` marks (with
  // at least half the inliers a rival of the strongest needs to count).
  std::optional<PiecePlacement> PlacePieceWithout(const PieceTrial& trial,
                                                  const std::vector<char>& used) const;
  // True if both placements put the piece's first frame farther apart than
  // same_place_depth_ratio times its depth.
  bool PlacesApart(const PieceTrial& trial, const std::optional<PiecePlacement>& a,
                   const std::optional<PiecePlacement>& b) const;
  // Registers the placed frames from the first up to the last with
  // bridge_min_end_inliers inliers (as `method`, on a new, unconfirmed track
  // rooted at the first, which keeps `rival` if another place), and adds the
  // piece's points; false if no frame has those inliers.
  bool CommitPiece(PieceTrial* trial, const PiecePlacement& chosen,
                   const std::optional<PiecePlacement>& rival, RegistrationMethod method,
                   const std::string& context);
  // A look round on the spot (BridgeTurn): the failed frames next to `side`,
  // walking `outward` (at most max_frames and bridge_window_frames), where
  // `side` was about still (its recent speed at most
  // turn_max_speed_depth_ratio of its scene depth a frame): each frame's
  // rotation from its matches with one of the last two frames of the chain
  // (EstimatePureRotation, which parallax from a move fails), its centre the
  // side's. At least turn_min_frames such frames are registered (kBridged)
  // on the side's track; true if so.
  bool BridgeTurn(size_t side, int outward, size_t max_frames);
  // The attempt of frame `index` at `cam_from_world` with `correspondences`:
  // those that reproject within pose.max_error_px are its inliers.
  Attempt AttemptAtPose(size_t index, const Rigid3d& cam_from_world,
                        std::vector<Correspondence2D3D> correspondences);
  // Commits a bridged frame's attempt (kBridged) on the track `root`, held
  // in adjustments if `held`.
  void CommitBridged(size_t index, long root, bool held, Attempt* attempt);
  // A frame's correspondences through its verified pairs with reference
  // images and (bridge_through_trusted_frames) frames on trusted tracks.
  std::vector<Correspondence2D3D> PooledCorrespondences(size_t index) const;
  // True if `image_id` is a frame registered on a trusted track.
  bool OnTrustedTrack(image_t image_id) const;

  // One frame (registrar_frame.cc).
  std::optional<MotionPrior> MakePrior(size_t index, Mode mode) const;
  MotionPrior PriorFromSide(size_t index, size_t last) const;
  // `gap_prior` (a bounded relocalisation's) adds the reference images
  // nearest its prediction, so that every place within the bound competes.
  std::vector<FrameCandidate> SelectCandidates(size_t index, const MotionPrior* prior, Mode mode,
                                               const MotionPrior* gap_prior);
  // True if a retry with this prior lies more than retry_max_near_steps
  // from the registered frames on both sides.
  bool FarRetry(const MotionPrior& retry_prior) const;
  // True if `index` lies between two registered frames of one track at most
  // sandwich_max_span frames apart: a retry there is bounded by both.
  bool Sandwiched(size_t index) const;
  // The prior from the last registered frame before `index` in pass order
  // (else after it), however far: the prediction a relocalisation is bounded by.
  std::optional<MotionPrior> GapPrior(size_t index) const;
  Attempt EstimatePose(size_t index, Mode mode);
  // True if tracking shows the turn to `estimate`: of the 3D points that the
  // frame's `matches` with its nearest registered temporal candidate reach
  // (at least turn_check_min_num_points), at least turn_check_min_inlier_share
  // reproject within max_error_px (verify_turns_by_tracking).
  bool TurnSeenByTracking(size_t index, const FramePoseEstimate& estimate,
                          const std::vector<CandidateMatches>& matches, double max_error_px);
  // Relocalisation bounded by the motion before the gap: a pose per place of
  // the candidates (and one over all of them), ChooseRelocalization between
  // them. The chosen pose, its correspondences put in `attempt`; or nullopt
  // (nothing chosen, `attempt` unchanged). Unbounded (the pose over all
  // correspondences) without a gap prior (no frame registered to predict from).
  std::optional<FramePoseEstimate> RelocalizeWithinBound(size_t index, const Camera& camera,
                                                         const KeypointPositionList& keypoints,
                                                         const FramePoseOptions& pose_options,
                                                         const MotionPrior* gap_prior,
                                                         Attempt* attempt);
  // Candidates grouped into places: centres within `same_place` (model units)
  // of a group's first are one place.
  std::vector<std::vector<const CandidateMatches*>> GroupByPlace(
      const std::vector<CandidateMatches>& matches, double same_place) const;
  std::vector<Correspondence2D3D> PlaceCorrespondences(
      const std::vector<const CandidateMatches*>& place) const;
  // The strongest pose (most inliers) from one place of the candidates whose
  // centre lies farther than same_place_depth_ratio times the chosen pose's
  // median inlier depth from it: another copy of a repeated part, say.
  // `chosen_correspondences` are the chosen pose's (its inlier mask's
  // order). nullopt if no other place gives a pose.
  std::optional<PoseHypothesis> PlaceRival(
      const Camera& camera, const KeypointPositionList& keypoints,
      const FramePoseOptions& pose_options, const std::vector<CandidateMatches>& matches,
      const FramePoseEstimate& chosen,
      const std::vector<Correspondence2D3D>& chosen_correspondences) const;
  void Triangulate(size_t index, Attempt* attempt);
  // ReprojectionSqrtInformation of each correspondence at cam_from_world; the
  // video's points only if held_pose_uses_video_points (else zero).
  std::vector<Eigen::Matrix2d> InlierWeights(const Camera& camera, const Rigid3d& cam_from_world,
                                             const std::vector<Correspondence2D3D>& correspondences,
                                             const std::vector<char>& trusted);
  void RecordComputedMatches(size_t index, const std::vector<CandidateMatches>& matches);
  // Nearest registered frame before (step -1) or after (+1) `index` within
  // max_temporal_gap, if any.
  std::optional<size_t> NearestRegistered(size_t index, int step, int max_gap) const;

  const Database& database_;
  const SequentialRegistrationOptions options_;
  Reconstruction* model_;
  const std::map<image_t, std::vector<image_t>>& retrieval_;
  SequentialRegistrationHooks hooks_;

  std::vector<DatabaseImage> images_;  // of the frames, in frame order
  std::unordered_map<image_t, size_t> frame_of_image_;
  std::unordered_set<image_t> reference_ids_;
  std::vector<image_t> reference_list_;
  // Median step between reference images in name order: the speed of a prior
  // whose velocity is unknown.
  MotionStep reference_step_;
  VerifiedPairIndex pairs_;
  FeatureCache features_;
  std::unique_ptr<ReferenceCameraIndex> reference_index_;
  std::unique_ptr<CandidateMatcher> matcher_;
  // PointCovariance of reference points from the reference images' views
  // (the reference never changes), filled as they are first used.
  std::unordered_map<point3D_t, std::optional<Eigen::Matrix3d>> reference_covariances_;

  // Everything a checkpoint saves; elapsed_s is that of the run a resume
  // continues (timer_ adds this run's).
  RegistrationState state_;
  int direction_ = 1;  // of the current pass
  size_t earliest_anchor_ = 0;
  int num_since_checkpoint_ = 0;
  bool revising_ = false;  // inside ReviseContradictedPieces
  bool live_started_ = false;
  Timer timer_;
  SequentialRegistrationSummary summary_;
};

}  // namespace anchorloc::internal
