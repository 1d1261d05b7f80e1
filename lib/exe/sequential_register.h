// The sequential_register command (docs/usage.md): registers every frame of a
// video in time order into an augmented model (reference + anchors) and
// writes the model, the trajectory (TUM) and a per-frame log.
#pragma once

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

}  // namespace internal
}  // namespace anchorloc
