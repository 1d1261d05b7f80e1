#include "sfm/correspondences.h"

#include <algorithm>

#include "util/error.h"

namespace anchorloc {

void CorrespondenceCollector::Add(point2D_t point2D_idx, point3D_t point3D_id,
                                  bool from_reference_image) {
  std::vector<Candidate>& candidates = votes_[point2D_idx];
  ++num_votes_;
  for (Candidate& candidate : candidates) {
    if (candidate.point3D_id == point3D_id) {
      ++candidate.num_votes;
      candidate.from_reference_image = candidate.from_reference_image || from_reference_image;
      return;
    }
  }
  candidates.push_back({point3D_id, 1, from_reference_image});
}

size_t CorrespondenceCollector::AddMatches(const Reconstruction& reconstruction,
                                           image_t candidate_image_id,
                                           const std::vector<FeatureMatch>& frame_to_candidate,
                                           bool from_reference_image, point3D_t max_point3D_id) {
  const Image& candidate = reconstruction.GetImage(candidate_image_id);
  size_t num_added = 0;
  for (const FeatureMatch& match : frame_to_candidate) {
    if (match.point2D_idx2 >= candidate.points2D.size()) {
      ThrowError("image ", candidate_image_id, " (", candidate.name, ") has ",
                 candidate.points2D.size(), " points2D but a match refers to keypoint ",
                 match.point2D_idx2, "; does the database belong to this model?");
    }
    const Point2D& point2D = candidate.points2D[match.point2D_idx2];
    if (!point2D.HasPoint3D() || point2D.point3D_id > max_point3D_id) continue;
    Add(match.point2D_idx1, point2D.point3D_id, from_reference_image);
    ++num_added;
  }
  return num_added;
}

void CorrespondencePoints(const Reconstruction& model,
                          const std::vector<Eigen::Vector2d>& keypoints,
                          const std::vector<Correspondence2D3D>& correspondences,
                          std::vector<Eigen::Vector2d>* points2D,
                          std::vector<Eigen::Vector3d>* points3D) {
  points2D->clear();
  points3D->clear();
  points2D->reserve(correspondences.size());
  points3D->reserve(correspondences.size());
  for (const Correspondence2D3D& c : correspondences) {
    points2D->push_back(keypoints.at(c.point2D_idx));
    points3D->push_back(model.GetPoint3D(c.point3D_id).xyz);
  }
}

size_t CountKeypoints(const std::vector<Correspondence2D3D>& correspondences) {
  size_t num_keypoints = 0;
  for (size_t i = 0; i < correspondences.size(); ++i) {
    if (i == 0 || correspondences[i].point2D_idx != correspondences[i - 1].point2D_idx) {
      ++num_keypoints;
    }
  }
  return num_keypoints;
}

std::vector<Correspondence2D3D> CorrespondenceCollector::Resolve(size_t max_per_keypoint) const {
  std::vector<Correspondence2D3D> correspondences;
  correspondences.reserve(votes_.size());
  std::vector<Candidate> sorted;
  for (const auto& [point2D_idx, candidates] : votes_) {
    sorted = candidates;
    std::stable_sort(sorted.begin(), sorted.end(), [](const Candidate& a, const Candidate& b) {
      return a.num_votes > b.num_votes;
    });
    for (size_t i = 0; i < sorted.size() && i < max_per_keypoint; ++i) {
      correspondences.push_back(
          {point2D_idx, sorted[i].point3D_id, sorted[i].num_votes, sorted[i].from_reference_image});
    }
  }
  std::stable_sort(correspondences.begin(), correspondences.end(),
                   [](const Correspondence2D3D& a, const Correspondence2D3D& b) {
                     if (a.point2D_idx != b.point2D_idx) return a.point2D_idx < b.point2D_idx;
                     return a.num_votes > b.num_votes;
                   });
  return correspondences;
}

}  // namespace anchorloc
