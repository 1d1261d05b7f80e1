// The anchor inputs the end-to-end tests give anchor_register, from the
// generator's labels: as the paper's user would, with the place known.
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>

#include "anchors/anchor_io.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/string.h"

namespace anchorloc::test {

// Writes DIR/anchors.txt, the first `max_anchors` query frames labelled in
// LABELS as seeing the insert point, and DIR/place_images.txt, every
// reference (db1, db2) frame labelled so: the location knowledge
// (--place_image_list_path). Throws if either list would be empty.
inline void WriteLabelledAnchors(const std::filesystem::path& labels, size_t max_anchors,
                                 const std::filesystem::path& dir) {
  std::ofstream anchors(dir / "anchors.txt");
  std::ofstream place(dir / "place_images.txt");
  size_t num_anchors = 0, num_place = 0;
  for (const AnchorLabel& label : ReadAnchorLabels(labels)) {
    if (!label.is_anchor) continue;
    if (StringStartsWith(label.name, "query/") && num_anchors < max_anchors) {
      anchors << label.name << '\n';
      ++num_anchors;
    } else if (StringStartsWith(label.name, "db1/") || StringStartsWith(label.name, "db2/")) {
      place << label.name << '\n';
      ++num_place;
    }
  }
  anchors.close();
  place.close();
  if (num_anchors == 0 || num_place == 0 || !anchors || !place) {
    ThrowError(labels.string(), ": ", num_anchors, " query and ", num_place,
               " reference frames labelled as anchors; need both");
  }
}

// The registration chain on the test preset's query from its first
// `num_anchors` labelled anchors, with the commands in `bin` (default: the
// build's): writes DIR/anchors.txt, place_images.txt and frames.txt, and
// returns the command that writes DIR/augmented and DIR/registered.
inline std::string TestPresetChainCommand(const std::filesystem::path& data,
                                          const std::filesystem::path& dir, size_t num_anchors = 1,
                                          const std::filesystem::path& bin = {}) {
  WriteLabelledAnchors(data / "anchor_labels.txt", num_anchors, dir);
  WriteQueryFrameList(data, dir / "frames.txt");
  RegistrationChainPaths paths;
  paths.bin = bin.empty() ? CommandPath("sequential_register").parent_path() : bin;
  paths.database = data / "database.db";
  paths.reference = data / "reference";
  paths.anchor_list = dir / "anchors.txt";
  paths.place_image_list = dir / "place_images.txt";
  paths.image_list = dir / "frames.txt";
  paths.augmented = dir / "augmented";
  paths.registered = dir / "registered";
  return RegistrationChainCommand(paths);
}

}  // namespace anchorloc::test
