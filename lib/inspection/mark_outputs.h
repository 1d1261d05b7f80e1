// A mark list placed on the part and written out: what locate_points and
// inspection_report share.
#pragma once

#include <filesystem>
#include <string>
#include <unordered_set>
#include <vector>

#include "inspection/mark_location.h"
#include "scene/reconstruction.h"

namespace anchorloc {

// Every mark of a list located, its labels combined, and the marks
// inconsistent with their label's others turned into skipped ones.
struct PlacedMarks {
  MarkList list;
  std::vector<LocatedMark> marks;
  std::vector<LocatedLabel> labels;
  size_t NumLocated() const;
};

PlacedMarks PlaceMarks(const Reconstruction& model, MarkList list,
                       const std::unordered_set<image_t>& reference_images,
                       const MarkLocationOptions& options);

// Writes FOLDER/points.csv, views.csv, skipped.csv (each skipped line also
// logged, prefixed with `list_path` and its line) and marks/ (a COLMAP text
// model: the marked frames and listed views without points2D, one red point
// a label). Throws anchorloc::Error naming a file that cannot be written.
void WriteMarkOutputs(const Reconstruction& model, const PlacedMarks& placed,
                      const std::string& list_path, const std::filesystem::path& folder);

}  // namespace anchorloc
