// Fuzzes the TUM trajectory reader (and the image list reader, which shares
// the line conventions). First byte: 0 TUM file, 1 image list; the rest is the
// file. A trajectory that reads must survive a write and a second read with
// the same frames in the same order.
#include <cstdint>
#include <cstdlib>

#include "eval/trajectory_io.h"
#include "fuzz_support.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace anchorloc;
  static const std::filesystem::path kInput = fuzz::ScratchDir() / "input.txt";
  static const std::filesystem::path kRewritten = fuzz::ScratchDir() / "rewritten.txt";
  if (size == 0) return 0;
  fuzz::WriteBytes(kInput, data + 1, size - 1);
  if (data[0] % 2 == 1) {
    try {
      (void)ReadImageList(kInput);
    } catch (const Error&) {
    }
    return 0;
  }
  Trajectory trajectory;
  try {
    trajectory = ReadTumTrajectory(kInput);
  } catch (const Error&) {
    return 0;
  }
  // Not caught: a trajectory we read but cannot write back is a bug.
  WriteTumTrajectory(trajectory, kRewritten);
  const Trajectory reread = ReadTumTrajectory(kRewritten);
  if (reread.Names() != trajectory.Names()) std::abort();
  return 0;
}
