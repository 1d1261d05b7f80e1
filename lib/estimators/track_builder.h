// Feature tracks from pairwise matches: the connected components of the
// match graph (nodes are (image, keypoint) pairs), found with union-find.
//
// Algorithm: disjoint-set forest with union by size and path halving
// (Tarjan, "Efficiency of a Good But Not Linear Set Union Algorithm",
// J. ACM 1975); the track consistency rule (one keypoint per image) follows
// Moulon & Monasse, "Unordered Feature Tracking Made Fast and Easy", CVMP 2012.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "scene/point3d.h"
#include "util/types.h"

namespace anchorloc {

// Disjoint sets over the integers 0..size-1.
class UnionFind {
 public:
  explicit UnionFind(size_t size = 0);

  // Adds one singleton set and returns its element.
  size_t Add();
  size_t Size() const { return parent_.size(); }

  // Representative of the set holding `element` (< Size()).
  size_t Find(size_t element);
  // Merges the sets of a and b; returns false if they were already one set.
  bool Union(size_t a, size_t b);

 private:
  std::vector<size_t> parent_;
  std::vector<size_t> set_size_;
};

// Keypoint index pairs (point2D_idx1, point2D_idx2) of one image pair; the
// same type as scene/database.h's FeatureMatches.
using PairwiseMatches = Eigen::Matrix<point2D_t, Eigen::Dynamic, 2, Eigen::RowMajor>;

// How TrackBuilder::Build turns components into tracks.
struct TrackBuilderOptions {
  // Minimum number of observations of a kept track.
  size_t min_track_length = 2;

  // A component with two or more keypoints in one image is inconsistent (a
  // 3D point projects to one keypoint per image). false: discard the whole
  // component. true: drop only the observations in the images that repeat and
  // keep the rest if it is still long enough.
  bool trim_inconsistent_tracks = false;

  // True if min_track_length >= 2.
  bool Check() const;
};

// What TrackBuilder::Build kept and dropped.
struct TrackBuilderSummary {
  size_t num_components = 0;    // connected components, singletons included
  size_t num_tracks = 0;        // tracks returned
  size_t num_observations = 0;  // observations over the returned tracks
  size_t num_inconsistent = 0;  // components with a repeated image
  size_t num_trimmed = 0;       // inconsistent components kept after trimming
  size_t num_too_short = 0;     // components (after trimming) below the minimum
};

// Accumulates correspondences and existing tracks, then merges them into
// tracks. Adding is O(alpha(n)) per correspondence.
class TrackBuilder {
 public:
  // Links keypoint idx1 of image_id1 with keypoint idx2 of image_id2. A
  // self-match (same image and keypoint) only registers the node.
  void AddCorrespondence(image_t image_id1, point2D_t point2D_idx1, image_t image_id2,
                         point2D_t point2D_idx2);

  // Adds every row of `matches` between the two images; throws
  // anchorloc::Error if image_id1 == image_id2 (matches within one image
  // cannot belong to one track).
  void AddMatches(image_t image_id1, image_t image_id2, const PairwiseMatches& matches);

  // Links all elements of an existing track (e.g. a 3D point's), so matches
  // touching any of them merge into it.
  void AddTrack(const std::vector<TrackElement>& track);

  // True if both observations are known and in the same component.
  bool Connected(const TrackElement& a, const TrackElement& b);

  // Number of distinct observations (nodes) seen so far.
  size_t NumObservations() const { return elements_.size(); }

  // The tracks: each sorted by (image_id, point2D_idx) and the list sorted by
  // first element, so the result does not depend on insertion order.
  // @param options validity rules; throws anchorloc::Error if !Check().
  // @param summary optional counts of what was kept and dropped.
  // @return the tracks that pass the rules.
  std::vector<std::vector<TrackElement>> Build(const TrackBuilderOptions& options,
                                               TrackBuilderSummary* summary = nullptr);

 private:
  size_t NodeIndex(image_t image_id, point2D_t point2D_idx);

  UnionFind union_find_;
  std::unordered_map<uint64_t, size_t> node_indices_;
  std::vector<TrackElement> elements_;  // node index -> observation
};

}  // namespace anchorloc
