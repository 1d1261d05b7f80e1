#include "sfm/feature_cache.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "features/types.h"
#include "util/error.h"

namespace anchorloc {

FeatureCache::FeatureCache(const Database* database, size_t capacity)
    : database_(database), capacity_(capacity) {
  CHECK(database_ != nullptr);
  if (capacity_ == 0) ThrowError("FeatureCache: capacity must be at least 1 image");
}

template <typename T, typename Loader>
std::shared_ptr<const T> FeatureCache::Get(Lru<T>* lru, image_t image_id, const Loader& load) {
  const auto it = lru->entries.find(image_id);
  if (it != lru->entries.end()) {
    lru->order.splice(lru->order.begin(), lru->order, it->second.position);
    return it->second.value;
  }
  std::shared_ptr<const T> value = load();
  ++num_reads_;
  lru->order.push_front(image_id);
  lru->entries.emplace(image_id, typename Lru<T>::Entry{value, lru->order.begin()});
  while (lru->entries.size() > capacity_) {
    lru->entries.erase(lru->order.back());
    lru->order.pop_back();
  }
  return value;
}

namespace {

// Each keypoint's scale over the image's median, clamped to [0.25, 4]; all 1
// without affine shapes or with a median of 0.
std::vector<double> RelativeScales(const FeatureKeypoints& keypoints) {
  std::vector<double> relative(keypoints.size(), 1.0);
  if (!keypoints.HasAffineShape()) return relative;
  std::vector<double> scales(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const auto& a = keypoints.affine.row(static_cast<Eigen::Index>(i));
    scales[i] =
        std::sqrt(std::abs(static_cast<double>(a[0]) * a[3] - static_cast<double>(a[1]) * a[2]));
  }
  std::vector<double> sorted = scales;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  if (!(median > 0.0)) return relative;
  for (size_t i = 0; i < scales.size(); ++i) {
    relative[i] = std::clamp(scales[i] / median, 0.25, 4.0);
  }
  return relative;
}

}  // namespace

std::shared_ptr<const FeatureCache::ImageKeypoints> FeatureCache::GetKeypoints(image_t image_id) {
  return Get(&keypoints_, image_id, [&] {
    const FeatureKeypoints keypoints = database_->ReadKeypoints(image_id);
    if (keypoints.size() == 0) {
      ThrowError(database_->path().string(), ": image ", image_id, " (",
                 database_->ReadImage(image_id).name,
                 ") has no keypoints (run colmap feature_extractor on it)");
    }
    return std::make_shared<const ImageKeypoints>(
        ImageKeypoints{KeypointPositions(keypoints), RelativeScales(keypoints)});
  });
}

std::shared_ptr<const KeypointPositionList> FeatureCache::Keypoints(image_t image_id) {
  std::shared_ptr<const ImageKeypoints> keypoints = GetKeypoints(image_id);
  return {keypoints, &keypoints->positions};
}

std::shared_ptr<const std::vector<double>> FeatureCache::RelativeKeypointScales(image_t image_id) {
  std::shared_ptr<const ImageKeypoints> keypoints = GetKeypoints(image_id);
  return {keypoints, &keypoints->relative_scales};
}

std::shared_ptr<const FeatureDescriptors> FeatureCache::Descriptors(image_t image_id) {
  return Get(&descriptors_, image_id, [&] {
    auto descriptors =
        std::make_shared<const FeatureDescriptors>(database_->ReadDescriptors(image_id));
    const size_t num_keypoints = NumKeypoints(image_id);
    if (static_cast<size_t>(descriptors->rows()) != num_keypoints ||
        descriptors->cols() != kSiftDescriptorDim) {
      ThrowError(database_->path().string(), ": image ", image_id, " (",
                 database_->ReadImage(image_id).name, ") has ", descriptors->rows(),
                 " descriptors of ", descriptors->cols(), " bytes for ", num_keypoints,
                 " keypoints (expected ", kSiftDescriptorDim, " bytes each, one per keypoint)");
    }
    return descriptors;
  });
}

size_t FeatureCache::NumKeypoints(image_t image_id) {
  const auto it = keypoints_.entries.find(image_id);
  if (it != keypoints_.entries.end()) return it->second.value->positions.size();
  return database_->NumKeypoints(image_id);
}

}  // namespace anchorloc
