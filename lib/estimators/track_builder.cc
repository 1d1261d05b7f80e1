#include "estimators/track_builder.h"

#include <algorithm>
#include <numeric>

#include <glog/logging.h>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

bool ElementLess(const TrackElement& a, const TrackElement& b) {
  return a.image_id != b.image_id ? a.image_id < b.image_id : a.point2D_idx < b.point2D_idx;
}

// Removes every observation whose image occurs more than once in a track
// sorted by image id.
void RemoveRepeatedImages(std::vector<TrackElement>* track) {
  std::vector<TrackElement> kept;
  kept.reserve(track->size());
  size_t begin = 0;
  while (begin < track->size()) {
    size_t end = begin + 1;
    while (end < track->size() && (*track)[end].image_id == (*track)[begin].image_id) {
      ++end;
    }
    if (end - begin == 1) {
      kept.push_back((*track)[begin]);
    }
    begin = end;
  }
  *track = std::move(kept);
}

}  // namespace

UnionFind::UnionFind(size_t size) : parent_(size), set_size_(size, 1) {
  std::iota(parent_.begin(), parent_.end(), size_t{0});
}

size_t UnionFind::Add() {
  parent_.push_back(parent_.size());
  set_size_.push_back(1);
  return parent_.size() - 1;
}

size_t UnionFind::Find(size_t element) {
  CHECK_LT(element, parent_.size());
  // Path halving: every other node on the path skips to its grandparent,
  // which flattens the tree as a side effect of the lookup.
  while (parent_[element] != element) {
    parent_[element] = parent_[parent_[element]];
    element = parent_[element];
  }
  return element;
}

bool UnionFind::Union(size_t a, size_t b) {
  size_t root_a = Find(a);
  size_t root_b = Find(b);
  if (root_a == root_b) {
    return false;
  }
  if (set_size_[root_a] < set_size_[root_b]) {
    std::swap(root_a, root_b);
  }
  parent_[root_b] = root_a;
  set_size_[root_a] += set_size_[root_b];
  return true;
}

bool TrackBuilderOptions::Check() const {
  CHECK_OPTION_GE(min_track_length, 2);
  return true;
}

size_t TrackBuilder::NodeIndex(image_t image_id, point2D_t point2D_idx) {
  const uint64_t key = (static_cast<uint64_t>(image_id) << 32) | point2D_idx;
  const auto [it, inserted] = node_indices_.emplace(key, elements_.size());
  if (inserted) {
    union_find_.Add();
    TrackElement element;
    element.image_id = image_id;
    element.point2D_idx = point2D_idx;
    elements_.push_back(element);
  }
  return it->second;
}

void TrackBuilder::AddCorrespondence(image_t image_id1, point2D_t point2D_idx1, image_t image_id2,
                                     point2D_t point2D_idx2) {
  const size_t node1 = NodeIndex(image_id1, point2D_idx1);
  const size_t node2 = NodeIndex(image_id2, point2D_idx2);
  union_find_.Union(node1, node2);
}

void TrackBuilder::AddMatches(image_t image_id1, image_t image_id2,
                              const PairwiseMatches& matches) {
  if (image_id1 == image_id2) {
    ThrowError("TrackBuilder::AddMatches: image ", image_id1, " matched with itself");
  }
  for (Eigen::Index row = 0; row < matches.rows(); ++row) {
    AddCorrespondence(image_id1, matches(row, 0), image_id2, matches(row, 1));
  }
}

void TrackBuilder::AddTrack(const std::vector<TrackElement>& track) {
  if (track.empty()) {
    return;
  }
  const size_t first = NodeIndex(track[0].image_id, track[0].point2D_idx);
  for (size_t i = 1; i < track.size(); ++i) {
    union_find_.Union(first, NodeIndex(track[i].image_id, track[i].point2D_idx));
  }
}

bool TrackBuilder::Connected(const TrackElement& a, const TrackElement& b) {
  const auto key = [](const TrackElement& element) {
    return (static_cast<uint64_t>(element.image_id) << 32) | element.point2D_idx;
  };
  const auto it_a = node_indices_.find(key(a));
  const auto it_b = node_indices_.find(key(b));
  if (it_a == node_indices_.end() || it_b == node_indices_.end()) {
    return false;
  }
  return union_find_.Find(it_a->second) == union_find_.Find(it_b->second);
}

std::vector<std::vector<TrackElement>> TrackBuilder::Build(const TrackBuilderOptions& options,
                                                           TrackBuilderSummary* summary) {
  ThrowIfInvalid(options, "TrackBuilderOptions");
  // Group nodes by root; the root -> component map is dense over roots.
  std::unordered_map<size_t, size_t> component_of_root;
  std::vector<std::vector<TrackElement>> components;
  for (size_t node = 0; node < elements_.size(); ++node) {
    const size_t root = union_find_.Find(node);
    const auto [it, inserted] = component_of_root.emplace(root, components.size());
    if (inserted) {
      components.emplace_back();
    }
    components[it->second].push_back(elements_[node]);
  }

  TrackBuilderSummary counts;
  counts.num_components = components.size();
  std::vector<std::vector<TrackElement>> tracks;
  for (std::vector<TrackElement>& track : components) {
    std::sort(track.begin(), track.end(), ElementLess);
    bool inconsistent = false;
    for (size_t i = 1; i < track.size(); ++i) {
      if (track[i].image_id == track[i - 1].image_id) {
        inconsistent = true;
        break;
      }
    }
    if (inconsistent) {
      ++counts.num_inconsistent;
      if (!options.trim_inconsistent_tracks) {
        continue;
      }
      RemoveRepeatedImages(&track);
    }
    if (track.size() < options.min_track_length) {
      ++counts.num_too_short;
      continue;
    }
    if (inconsistent) {
      ++counts.num_trimmed;
    }
    counts.num_observations += track.size();
    tracks.push_back(std::move(track));
  }
  std::sort(tracks.begin(), tracks.end(),
            [](const std::vector<TrackElement>& a, const std::vector<TrackElement>& b) {
              return ElementLess(a.front(), b.front());
            });
  counts.num_tracks = tracks.size();
  if (summary != nullptr) {
    *summary = counts;
  }
  return tracks;
}

}  // namespace anchorloc
