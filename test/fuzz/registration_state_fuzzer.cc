// Fuzzes the reader of a checkpoint's state.txt (sequential_register --resume
// 1 reads it). The input is the file. A state that reads must survive a write
// and a second read with the same frames and lists.
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.h"
#include "sfm/registration_checkpoint.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace anchorloc;
  static const std::filesystem::path kInput = fuzz::ScratchDir() / "state.txt";
  static const std::filesystem::path kRewritten = fuzz::ScratchDir() / "rewritten_state.txt";
  fuzz::WriteBytes(kInput, data, size);
  RegistrationState state;
  try {
    state = ReadRegistrationState(kInput);
  } catch (const Error&) {
    return 0;
  }
  // Not caught: a state we read but cannot write back is a bug.
  WriteRegistrationState(state, kRewritten);
  const RegistrationState reread = ReadRegistrationState(kRewritten);
  if (reread.frames.size() != state.frames.size() ||
      reread.registration_order != state.registration_order ||
      reread.pending_retries != state.pending_retries) {
    std::abort();
  }
  for (size_t i = 0; i < state.frames.size(); ++i) {
    if (reread.frames[i].record.name != state.frames[i].record.name) std::abort();
  }
  return 0;
}
