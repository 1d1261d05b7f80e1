// Which image pairs of a database have verified (two-view geometry inlier)
// matches and how many: read once with one query, then used to know where
// database matches exist and to rank retrieval candidates.
#pragma once

#include <unordered_map>
#include <utility>
#include <vector>

#include "scene/database.h"
#include "util/types.h"

namespace anchorloc {

// An image and its number of verified inlier matches with another image.
struct PairPartner {
  image_t image_id = kInvalidImageId;
  size_t num_inliers = 0;
};

// Verified image pairs indexed by image.
class VerifiedPairIndex {
 public:
  VerifiedPairIndex() = default;
  // Indexes the pairs (e.g. Database::ReadVerifiedImagePairs()); pairs with
  // zero inliers are ignored.
  explicit VerifiedPairIndex(const std::vector<ImagePairCount>& pairs);

  // Inlier matches of the pair (either order); 0 if it has none.
  size_t NumInliers(image_t image_id1, image_t image_id2) const;
  bool HasPair(image_t image_id1, image_t image_id2) const {
    return NumInliers(image_id1, image_id2) > 0;
  }

  // Partners of an image by decreasing inlier count (ties: smaller id first);
  // empty if the image has none.
  const std::vector<PairPartner>& Partners(image_t image_id) const;

  size_t NumPairs() const { return num_inliers_.size(); }

 private:
  std::unordered_map<image_pair_t, size_t> num_inliers_;
  std::unordered_map<image_t, std::vector<PairPartner>> partners_;
};

}  // namespace anchorloc
