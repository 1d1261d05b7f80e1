#include "sfm/pair_index.h"

#include <algorithm>

namespace anchorloc {

VerifiedPairIndex::VerifiedPairIndex(const std::vector<ImagePairCount>& pairs) {
  num_inliers_.reserve(pairs.size());
  for (const ImagePairCount& pair : pairs) {
    if (pair.count == 0) continue;
    const auto [image_id1, image_id2] = PairIdToImagePair(pair.pair_id);
    num_inliers_[ImagePairToPairId(image_id1, image_id2)] = pair.count;
    partners_[image_id1].push_back({image_id2, pair.count});
    partners_[image_id2].push_back({image_id1, pair.count});
  }
  for (auto& [image_id, partners] : partners_) {
    std::sort(partners.begin(), partners.end(), [](const PairPartner& a, const PairPartner& b) {
      return a.num_inliers != b.num_inliers ? a.num_inliers > b.num_inliers
                                            : a.image_id < b.image_id;
    });
  }
}

size_t VerifiedPairIndex::NumInliers(image_t image_id1, image_t image_id2) const {
  const auto it = num_inliers_.find(ImagePairToPairId(image_id1, image_id2));
  return it == num_inliers_.end() ? 0 : it->second;
}

const std::vector<PairPartner>& VerifiedPairIndex::Partners(image_t image_id) const {
  static const std::vector<PairPartner> kNone;
  const auto it = partners_.find(image_id);
  return it == partners_.end() ? kNone : it->second;
}

}  // namespace anchorloc
