// The sequential_register command (docs/usage.md): registers every frame of a
// video in time order into an augmented model (reference + anchors) and
// writes the model, the trajectory (TUM) and a per-frame log.
#pragma once

#include <filesystem>
#include <map>
#include <utility>
#include <vector>

#include "exe/anchor_register.h"
#include "sfm/sequential_registration.h"

namespace anchorloc {

// sequential_register --database_path D --input_path AUGMENTED --output_path
// OUT [--image_list_path FRAMES] [--SequentialRegistration.<option> ...].
// Returns 0 on success (or after -h), non-zero on error.
int RunSequentialRegister(int argc, char** argv);

namespace internal {

// Registers the SequentialRegistration.* options of sequential_register (and
// their check).
void AddSequentialRegistrationOptions(SequentialRegistrationOptions* options,
                                      RegistrationCliExtras* extras, OptionManager* manager);

// Stores the computed pairs the database at `database_path` lacks, as
// matches and inlier matches (a calibrated two-view geometry); the number
// written.
size_t WriteMatchesToDatabase(
    const std::filesystem::path& database_path,
    const std::map<std::pair<image_t, image_t>, std::vector<FeatureMatch>>& matches);

}  // namespace internal
}  // namespace anchorloc
