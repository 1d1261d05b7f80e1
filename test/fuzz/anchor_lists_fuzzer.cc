// Fuzzes the readers of the small text lists around anchor registration.
// First byte: 0 anchor list (ReadAnchorList), 1 anchor labels
// (ReadAnchorLabels), 2 anchor scores (ReadAnchorScores), 3 retrieval list
// (ReadRetrievalList: vocab_tree_retriever output or pairs); the rest is the
// file.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "anchors/anchor_io.h"
#include "fuzz_support.h"
#include "sfm/anchor_registration.h"
#include "sfm/retrieval_list.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace anchorloc;
  static const std::filesystem::path kInput = fuzz::ScratchDir() / "input.txt";
  if (size == 0) return 0;
  fuzz::WriteBytes(kInput, data + 1, size - 1);
  try {
    switch (data[0] % 4) {
      case 0: {
        const std::vector<AnchorSpec> anchors = ReadAnchorList(kInput);
        for (const AnchorSpec& anchor : anchors) {
          if (anchor.name.empty()) std::abort();
        }
        break;
      }
      case 1: (void)ReadAnchorLabels(kInput); break;
      case 2: {
        std::vector<std::string> names;
        std::vector<float> scores;
        ReadAnchorScores(kInput, &names, &scores);
        if (names.size() != scores.size()) std::abort();
        break;
      }
      default: (void)ReadRetrievalList(kInput); break;
    }
  } catch (const Error&) {
  }
  return 0;
}
