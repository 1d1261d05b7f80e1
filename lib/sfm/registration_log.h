// What a registration run reports per frame: FrameRecord (one row of
// registration_log.csv), how the frame was registered, what became of an
// anchor that tracking reached, and the progress after each frame.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "util/types.h"

namespace anchorloc {

// How a frame was registered (kSingleImage: single_image_register, no
// tracking). The values are stored in checkpoints: append, never reorder.
enum class RegistrationMethod {
  kNone,
  kAnchor,
  kForward,
  kBackward,
  kRetry,
  kRelocalized,
  kSingleImage,
  kBridged  // in a floating piece with the frame before a gap (FloatingPiece)
};
const char* RegistrationMethodName(RegistrationMethod method);

// What the pass found when it reached an anchor: not checked (other frames
// and the earliest anchor), no tracked pose, the tracked pose within the
// yield bounds, beyond them with the anchor kept, beyond them with the anchor
// replaced by tracking; or the anchor was dropped, a later anchor having
// contradicted the tracking from it before a second anchor confirmed it.
enum class AnchorCheck { kNotChecked, kNoTrackedPose, kAgreed, kKept, kYielded, kDropped };
const char* AnchorCheckName(AnchorCheck check);  // "" for kNotChecked

// How far a registered frame's place is to be trusted: its track began at an
// anchor or was confirmed by one (kTrusted), or it began at a relocalised
// frame no anchor has confirmed (kUnconfirmed: it may be on a repeated
// part). kNone: not registered, or not tracked (single_image_register).
enum class TrackConfidence { kNone, kTrusted, kUnconfirmed };
const char* TrackConfidenceName(TrackConfidence confidence);  // "" for kNone

// What a registered frame's place rests on, for an inspector: an anchor; tracking
// from a trusted track's last frames (forward or backward); a retry in a gap,
// placed between registered frames on both sides or from one; a relocalisation
// (retrieval alone) on a track an anchor later confirmed; or kUncertain: any
// frame of a track no anchor confirmed, which may lie on a repeated part.
// kNone: not registered, or not tracked (single_image_register).
enum class PlaceState { kNone, kAnchor, kTracked, kRetried, kRelocalized, kUncertain, kBridged };
const char* PlaceStateName(PlaceState state);  // "" for kNone

// One row of registration_log.csv.
struct FrameRecord {
  std::string name;
  image_t image_id = kInvalidImageId;
  bool registered = false;
  RegistrationMethod method = RegistrationMethod::kNone;
  size_t num_spatial = 0;  // candidates per kind (with matches)
  size_t num_retrieval = 0;
  size_t num_temporal = 0;
  size_t num_correspondences = 0;  // 2D-3D
  size_t num_inliers = 0;
  double mean_reproj_error_px = 0.0;
  double time_ms = 0.0;
  // The pose came from the correspondences near the prediction (the normal
  // case while tracking); false: from all of them (no prior, or the gated
  // ones gave no plausible pose).
  bool prior_gated = false;
  // Anchors reached by tracking: distance (model units) and rotation (deg)
  // between the tracked pose and the anchor's own.
  std::optional<double> anchor_jump;
  std::optional<double> anchor_jump_deg;
  AnchorCheck anchor_check = AnchorCheck::kNotChecked;
  TrackConfidence confidence = TrackConfidence::kNone;  // set when the run ends
  // Set when the run ends (PlaceConfidence, sfm/motion_model.h): the state,
  // a confidence in [0, 1] (0 unregistered), and for a frame of an unconfirmed
  // track whose first frame found another place nearly as strong, that
  // place's inliers over the chosen place's (rival_ratio) and where this frame
  // would be had the track started there (alternative_center, world).
  PlaceState state = PlaceState::kNone;
  double place_confidence = 0.0;
  std::optional<double> rival_ratio;
  std::optional<Eigen::Vector3d> alternative_center;
};

// Progress after each frame.
struct RegistrationProgress {
  size_t num_done = 0;
  size_t num_frames = 0;
  size_t num_registered = 0;
  double elapsed_s = 0.0;
};

// Writes registration_log.csv: a header, then one line per frame.
void WriteRegistrationLog(const std::vector<FrameRecord>& frames,
                          const std::filesystem::path& path);

// Reads registration_log.csv (columns found by their header names; those a
// reader does not know are skipped). Throws anchorloc::Error naming the file
// and line if it cannot be read, lacks the name, registered or how column,
// or holds a malformed number or an unknown method.
std::vector<FrameRecord> ReadRegistrationLog(const std::filesystem::path& path);

}  // namespace anchorloc
