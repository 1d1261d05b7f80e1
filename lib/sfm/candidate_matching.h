// Matches between a frame and its candidate images: the database's verified
// inlier matches where the pair exists, otherwise computed in memory (never
// written to the database): guided by the frame's pose prior for spatial and
// temporal candidates, brute force with Lowe's ratio test for retrieval and
// listed candidates.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "features/guided_matching.h"
#include "features/keypoint_grid.h"
#include "features/matching.h"
#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/feature_cache.h"
#include "sfm/pair_index.h"

namespace anchorloc {

// Why an image is a candidate of a frame.
enum class CandidateKind { kSpatial, kRetrieval, kTemporal, kListed };

// Where the matches of a candidate came from.
enum class MatchSource { kNone, kDatabase, kGuided, kBruteForce };

struct FrameCandidate {
  image_t image_id = kInvalidImageId;
  CandidateKind kind = CandidateKind::kSpatial;
  // Guided matching projects only the candidate's points up to this id.
  point3D_t max_point3D_id = kInvalidPoint3DId;
};

// The matches of one candidate: point2D_idx1 indexes the frame's keypoints,
// point2D_idx2 the candidate's.
struct CandidateMatches {
  image_t image_id = kInvalidImageId;
  CandidateKind kind = CandidateKind::kSpatial;
  MatchSource source = MatchSource::kNone;
  std::vector<FeatureMatch> matches;
};

struct CandidateMatchingOptions {
  // Take verified inlier matches from the database where the pair has them.
  bool use_database_matches = true;
  // Compute matches for candidates the database has no pair for.
  bool compute_missing_matches = true;
  // Guided 2D-3D matching with the pose prior (radius in pixels, ratio test,
  // cross check); used for spatial and temporal candidates.
  GuidedMatchingOptions guided;
  // Brute-force matching for retrieval and listed candidates.
  FeatureMatchingOptions brute_force;
  // Computed pairs with fewer matches are dropped.
  size_t min_num_matches = 15;

  CandidateMatchingOptions() {
    guided.search_radius = 20.0;
    guided.num_threads = 1;
    brute_force.num_threads = 1;
  }
  bool Check() const;
};

// Matches a frame with candidates. The frame's descriptors and keypoint grid
// are loaded only when a pair must be computed. Not thread-safe.
class CandidateMatcher {
 public:
  // Nothing is owned; all must outlive the matcher.
  CandidateMatcher(const Database* database, FeatureCache* features, const VerifiedPairIndex* pairs,
                   const CandidateMatchingOptions& options);

  // The matches of `frame_id` (whose camera is `frame_camera`) with each
  // candidate (all images of `reconstruction`), in candidate order; pairs
  // without matches are left out. `prior` (may be null) is the frame's
  // predicted cam_from_world, needed for guided matching.
  std::vector<CandidateMatches> Match(const Reconstruction& reconstruction, image_t frame_id,
                                      const Camera& frame_camera,
                                      const std::vector<FrameCandidate>& candidates,
                                      const Rigid3d* prior);

  // Database inlier matches of a pair oriented from image_id1; nullopt if the
  // database has no such pair (or use_database_matches is off).
  std::optional<std::vector<FeatureMatch>> DatabaseMatches(image_t image_id1, image_t image_id2);

  const CandidateMatchingOptions& options() const { return options_; }

 private:
  const Database* database_;
  FeatureCache* features_;
  const VerifiedPairIndex* pairs_;
  CandidateMatchingOptions options_;
};

// Name of a candidate kind / match source for logs.
const char* CandidateKindName(CandidateKind kind);
const char* MatchSourceName(MatchSource source);

}  // namespace anchorloc
