// Text files of the anchor detector: hand labels (`name 0|1`), per-frame
// scores (scores.csv) and the anchor list that anchor_register reads.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace anchorloc {

// One hand-labelled frame: does it see the insert point?
struct AnchorLabel {
  std::string name;  // image name relative to --image_path, e.g. "db1/000012.png"
  bool is_anchor = false;
};

// Reads `name 0|1` lines (blank lines and '#' comments skipped), in file order.
// Throws naming the file and line on a malformed line or a repeated name.
std::vector<AnchorLabel> ReadAnchorLabels(const std::filesystem::path& path);

// Writes `name,score` lines under a `name,score` header; scores printed with 9
// significant digits. Throws if the sizes differ or the file cannot be written.
void WriteAnchorScores(const std::vector<std::string>& names, const std::vector<float>& scores,
                       const std::filesystem::path& path);

// Reads a file written by WriteAnchorScores; throws naming file and line.
void ReadAnchorScores(const std::filesystem::path& path, std::vector<std::string>* names,
                      std::vector<float>* scores);

// Each score replaced by the largest within `radius` positions of it (a
// running maximum over 2 radius + 1 positions, shorter at the ends; radius 0:
// the scores). Throws if radius < 0.
std::vector<float> TemporalSupport(const std::vector<float>& scores, int radius);

// Indices of the `num_anchors` best frames (all if fewer), best first: by
// TemporalSupport(scores, radius), then by their own score; equal frames keep
// their input order. Radius 0 ranks by the scores alone.
std::vector<size_t> TopScoringIndices(const std::vector<float>& scores, int num_anchors,
                                      int radius = 0);

// Writes the anchor list read by anchor_register: one image name a line.
// Throws if a name is empty or contains whitespace, or on a write error.
void WriteAnchorList(const std::vector<std::string>& names, const std::filesystem::path& path);

}  // namespace anchorloc
