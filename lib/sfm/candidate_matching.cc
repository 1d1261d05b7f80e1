#include "sfm/candidate_matching.h"

#include "sfm/frame_matching.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {

bool CandidateMatchingOptions::Check() const {
  CHECK_OPTION_NESTED(guided);
  CHECK_OPTION_NESTED(brute_force);
  return true;
}

CandidateMatcher::CandidateMatcher(const Database* database, FeatureCache* features,
                                   const VerifiedPairIndex* pairs,
                                   const CandidateMatchingOptions& options)
    : database_(database), features_(features), pairs_(pairs), options_(options) {
  ThrowIfInvalid(options_, "CandidateMatchingOptions");
}

std::optional<std::vector<FeatureMatch>> CandidateMatcher::DatabaseMatches(image_t image_id1,
                                                                           image_t image_id2) {
  if (!options_.use_database_matches || !pairs_->HasPair(image_id1, image_id2)) {
    return std::nullopt;
  }
  return FromMatchMatrix(database_->ReadTwoViewGeometry(image_id1, image_id2).inlier_matches);
}

std::vector<CandidateMatches> CandidateMatcher::Match(const Reconstruction& reconstruction,
                                                      image_t frame_id, const Camera& frame_camera,
                                                      const std::vector<FrameCandidate>& candidates,
                                                      const Rigid3d* prior) {
  std::vector<CandidateMatches> all;
  // The frame's descriptors and grid, built on the first computed pair.
  std::shared_ptr<const KeypointPositionList> keypoints;
  std::shared_ptr<const FeatureDescriptors> descriptors;
  std::unique_ptr<KeypointGrid> grid;
  auto load_frame = [&] {
    if (descriptors) return;
    keypoints = features_->Keypoints(frame_id);
    descriptors = features_->Descriptors(frame_id);
    grid = std::make_unique<KeypointGrid>(*keypoints, options_.guided.search_radius);
  };
  for (const FrameCandidate& candidate : candidates) {
    CandidateMatches result;
    result.image_id = candidate.image_id;
    result.kind = candidate.kind;
    if (std::optional<std::vector<FeatureMatch>> matches =
            DatabaseMatches(frame_id, candidate.image_id)) {
      result.source = MatchSource::kDatabase;
      result.matches = std::move(*matches);
    } else if (options_.compute_missing_matches) {
      const bool guided = (candidate.kind == CandidateKind::kSpatial ||
                           candidate.kind == CandidateKind::kTemporal) &&
                          prior != nullptr;
      load_frame();
      const std::shared_ptr<const FeatureDescriptors> candidate_descriptors =
          features_->Descriptors(candidate.image_id);
      if (guided) {
        FrameFeatures frame{&frame_camera, keypoints.get(), grid.get(), descriptors.get()};
        result.source = MatchSource::kGuided;
        result.matches =
            MatchObservedPointsGuided(reconstruction, candidate.image_id, *candidate_descriptors,
                                      frame, *prior, options_.guided, candidate.max_point3D_id);
      } else {
        result.source = MatchSource::kBruteForce;
        result.matches =
            MatchBruteForce(*descriptors, *candidate_descriptors, options_.brute_force);
      }
      if (result.matches.size() < options_.min_num_matches) result.matches.clear();
    }
    if (!result.matches.empty()) all.push_back(std::move(result));
  }
  return all;
}

const char* CandidateKindName(CandidateKind kind) {
  switch (kind) {
    case CandidateKind::kSpatial: return "spatial";
    case CandidateKind::kRetrieval: return "retrieval";
    case CandidateKind::kTemporal: return "temporal";
    case CandidateKind::kListed: return "listed";
  }
  return "unknown";
}

const char* MatchSourceName(MatchSource source) {
  switch (source) {
    case MatchSource::kNone: return "none";
    case MatchSource::kDatabase: return "database";
    case MatchSource::kGuided: return "guided";
    case MatchSource::kBruteForce: return "brute_force";
  }
  return "unknown";
}

}  // namespace anchorloc
