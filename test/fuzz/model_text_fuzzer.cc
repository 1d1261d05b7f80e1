// Fuzzes the COLMAP text model reader. The first input byte picks the file
// that the rest of the input replaces (0: cameras.txt, 1: images.txt,
// 2: points3D.txt); the other two are the colmap-written files of
// corpus/model. The three files are written to a scratch folder and read
// with ReadReconstructionText, as the commands read them.
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "scene/reconstruction_io.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace anchorloc;
  static const char* kNames[3] = {"cameras.txt", "images.txt", "points3D.txt"};
  static const std::string kSeeds[3] = {fuzz::ReadSeed("model/cameras.txt"),
                                        fuzz::ReadSeed("model/images.txt"),
                                        fuzz::ReadSeed("model/points3D.txt")};
  static const std::filesystem::path kFolder = fuzz::ScratchDir() / "model_text";
  auto restore_seed = [&](int i) {
    fuzz::WriteBytes(kFolder / kNames[i], reinterpret_cast<const uint8_t*>(kSeeds[i].data()),
                     kSeeds[i].size());
  };
  // The file that holds the previous input; the others hold their seeds.
  static int fuzzed = [&] {
    std::filesystem::create_directories(kFolder);
    for (int i = 0; i < 3; ++i) restore_seed(i);
    return 0;
  }();
  if (size == 0) return 0;
  const int which = data[0] % 3;
  if (which != fuzzed) restore_seed(fuzzed);
  fuzz::WriteBytes(kFolder / kNames[which], data + 1, size - 1);
  fuzzed = which;
  try {
    const Reconstruction model = ReadReconstructionText(kFolder);
    (void)internal::NumObservationsOfImages(model);
  } catch (const Error&) {
  }
  return 0;
}
