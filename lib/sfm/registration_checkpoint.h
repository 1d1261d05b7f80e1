// Where a sequential registration stands between two frames, written every
// few frames with the model so that an interrupted run can continue
// (sequential_register --resume 1) instead of starting over.
#pragma once

#include <filesystem>
#include <vector>

#include "scene/reconstruction.h"
#include "sfm/registration_log.h"

namespace anchorloc {

// Where one frame of the sequence stands.
struct FrameState {
  bool anchor = false;  // registered in the input model (and not dropped)
  bool registered = false;
  bool retried = false;
  double scene_depth = 0.0;  // median depth of its points when registered
  // The anchor or relocalised frame whose tracking placed this frame (itself
  // for those; -1 while unregistered), and, for such a root, whether an
  // anchor reached by that tracking agreed with it.
  long track_root = -1;
  bool confirmed = false;
  // Kept as placed in every adjustment: a frame of a turn on the spot, whose
  // centre is its side's and whose few observations cannot fix one.
  bool held = false;
  // Another place this frame (or the track it roots) could be at: how strong
  // it is against the chosen one (0: none measured), and the rigid motion of
  // the world that takes the chosen pose there. Set by a relocalisation (the
  // strongest pose elsewhere, PlaceRival: inliers over the chosen pose's) and
  // by a lost trial (the pose it found: its reference observations over the
  // kept track's).
  double rival_ratio = 0.0;
  Rigid3d rival_from_world;
  FrameRecord record;
};

// The whole state of a sequential registration run: the registrar works on
// it, and a checkpoint writes it as it is.
struct RegistrationState {
  enum class Stage : int { kForward = 0, kBackward = 1, kRetries = 2, kDone = 3 };
  Stage stage = Stage::kForward;
  long next_index = 0;  // next frame of the current pass
  int consecutive_failures = 0;
  // Points with larger ids were created by this run (the rest are frozen).
  point3D_t max_input_point3D_id = 0;
  // Points up to this id are the reference's own (trusted by the pose hold).
  point3D_t max_reference_point3D_id = 0;

  std::vector<FrameState> frames;  // in frame order
  std::vector<size_t> registration_order;
  std::vector<size_t> pending_retries;
  int num_since_local_ba = 0;
  size_t num_done = 0;
  size_t num_registered = 0;
  size_t num_local_bundle_adjustments = 0;
  double elapsed_s = 0.0;  // registration time up to this state, seconds
};

const char* StageName(RegistrationState::Stage stage);  // "forward", ...

// Writes / reads the state as text (state.txt); numbers round-trip exactly.
// Reading throws anchorloc::Error naming the file and line on malformed input.
void WriteRegistrationState(const RegistrationState& state, const std::filesystem::path& path);
RegistrationState ReadRegistrationState(const std::filesystem::path& path);

// A checkpoint folder: the model (COLMAP binary) and state.txt. Written to a
// temporary folder beside `folder` and renamed over it, so a crash during the
// write leaves the previous checkpoint.
void WriteCheckpoint(const Reconstruction& model, const RegistrationState& state,
                     const std::filesystem::path& folder);
RegistrationState ReadCheckpoint(const std::filesystem::path& folder, Reconstruction* model);

}  // namespace anchorloc
