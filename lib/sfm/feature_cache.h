// Keypoints and descriptors of database images, read on demand from a
// read-only Database and kept in a bounded least-recently-used cache.
#pragma once

#include <list>
#include <memory>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "scene/database.h"
#include "util/types.h"

namespace anchorloc {

// Keypoint positions (pixels) of one image, the form the matchers take.
using KeypointPositionList = std::vector<Eigen::Vector2d>;

// Reads keypoints and descriptors on first use and keeps at most `capacity`
// images of each kind; the least recently used is evicted first. Returned
// pointers stay valid after eviction (shared ownership). Not thread-safe.
class FeatureCache {
 public:
  // `database` is not owned and must outlive the cache; capacity >= 1.
  FeatureCache(const Database* database, size_t capacity);

  // Keypoint positions of an image; throws anchorloc::Error naming the image
  // if the database stores none for it.
  std::shared_ptr<const KeypointPositionList> Keypoints(image_t image_id);

  // Each keypoint's scale (the square root of its affine shape's
  // determinant) over the median scale of the image's keypoints, clamped to
  // [0.25, 4]; all 1 if the database holds no shapes. Throws like Keypoints.
  std::shared_ptr<const std::vector<double>> RelativeKeypointScales(image_t image_id);

  // Descriptors of an image (one row per keypoint); throws like Keypoints,
  // and if their count differs from the keypoints'.
  std::shared_ptr<const FeatureDescriptors> Descriptors(image_t image_id);

  // Number of keypoints stored for an image (read from the cache if present).
  size_t NumKeypoints(image_t image_id);

  size_t NumCachedKeypoints() const { return keypoints_.entries.size(); }
  size_t NumCachedDescriptors() const { return descriptors_.entries.size(); }
  // Database reads so far (for tests of the cache behaviour).
  size_t NumReads() const { return num_reads_; }

 private:
  template <typename T>
  struct Lru {
    std::list<image_t> order;  // most recent first
    struct Entry {
      std::shared_ptr<const T> value;
      std::list<image_t>::iterator position;
    };
    std::unordered_map<image_t, Entry> entries;
  };

  // What one read of an image's keypoints gives.
  struct ImageKeypoints {
    KeypointPositionList positions;
    std::vector<double> relative_scales;
  };

  template <typename T, typename Loader>
  std::shared_ptr<const T> Get(Lru<T>* lru, image_t image_id, const Loader& load);
  // The database's keypoints of an image, read once for both of their
  // forms; throws if it has none.
  std::shared_ptr<const ImageKeypoints> GetKeypoints(image_t image_id);

  const Database* database_;
  size_t capacity_;
  size_t num_reads_ = 0;
  Lru<ImageKeypoints> keypoints_;
  Lru<FeatureDescriptors> descriptors_;
};

}  // namespace anchorloc
