// The anchor_register command (docs/usage.md): registers anchor frames to a
// reference model and writes the augmented model. The option groups shared
// with sequential_register are registered by the helpers below.
#pragma once

#include <filesystem>
#include <string>

#include "sfm/anchor_registration.h"
#include "sfm/candidate_matching.h"
#include "sfm/frame_pose.h"
#include "sfm/frame_triangulation.h"
#include "sfm/registration_bundle.h"

namespace anchorloc {

class OptionManager;

// anchor_register --database_path D --reference_path REF --anchor_list_path A
// --output_path OUT [--AnchorRegistration.<option> ...]. Returns 0 on
// success (or after -h), non-zero on error.
int RunAnchorRegister(int argc, char** argv);

namespace internal {

// Values that the OptionManager cannot bind directly (signed 64-bit seed,
// one thread count for several groups), applied after parsing.
struct RegistrationCliExtras {
  int random_seed = 0;
  int num_threads = -1;
};

// Registers `--<section>.<name>` options bound to each field of the groups.
void AddMatchingOptions(const std::string& section, CandidateMatchingOptions* options,
                        OptionManager* manager);
void AddPoseOptions(const std::string& section, FramePoseOptions* options,
                    RegistrationCliExtras* extras, OptionManager* manager);
void AddTriangulationOptions(const std::string& section, FrameTriangulationOptions* options,
                             OptionManager* manager);
void AddBundleOptions(const std::string& section, RegistrationBundleOptions* options,
                      RegistrationCliExtras* extras, OptionManager* manager);
// Registers the AnchorRegistration.* options of anchor_register (and their
// check).
void AddAnchorRegistrationOptions(AnchorRegistrationOptions* options, RegistrationCliExtras* extras,
                                  OptionManager* manager);
// "name: why; name: why; ..." for the first anchors that failed (the log
// lists them all).
std::string FailureReasons(const AnchorRegistrationSummary& summary);
// Writes anchor_log.csv: per anchor its candidates, matches, inliers, error
// and why it failed.
void WriteAnchorLog(const AnchorRegistrationSummary& summary, const std::filesystem::path& path);
// Copies the extras into the groups.
void ApplyExtras(const RegistrationCliExtras& extras, FramePoseOptions* pose,
                 RegistrationBundleOptions* bundle);

}  // namespace internal
}  // namespace anchorloc
