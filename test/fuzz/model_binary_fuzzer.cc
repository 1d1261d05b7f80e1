// Fuzzes the COLMAP binary model reader. The first input byte picks the file
// that the rest of the input replaces (0: cameras.bin, 1: images.bin,
// 2: points3D.bin); the other two are the colmap-written files of
// corpus/model, so the fuzzed file is checked against a consistent model.
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "scene/reconstruction_io.h"
#include "util/binary_io.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace anchorloc;
  static const std::string kSeeds[3] = {fuzz::ReadSeed("model/cameras.bin"),
                                        fuzz::ReadSeed("model/images.bin"),
                                        fuzz::ReadSeed("model/points3D.bin")};
  if (size == 0) return 0;
  const int which = data[0] % 3;
  std::string files[3] = {kSeeds[0], kSeeds[1], kSeeds[2]};
  files[which].assign(reinterpret_cast<const char*>(data + 1), size - 1);
  BinaryReader cameras(std::move(files[0]), "cameras.bin");
  BinaryReader images(std::move(files[1]), "images.bin");
  BinaryReader points3D(std::move(files[2]), "points3D.bin");
  try {
    const Reconstruction model = internal::ReadReconstructionBinary(&cameras, &images, &points3D);
    // A model that reads back must also be one the writer can write.
    (void)internal::NumObservationsOfImages(model);
  } catch (const Error&) {
    // Malformed input is expected to end here, with a message.
  }
  return 0;
}
