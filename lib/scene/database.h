// Reading and writing COLMAP 3.8 database.db files (cameras, images, features,
// matches, two-view geometries). SQLite stays inside database.cc.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "geometry/rigid3.h"
#include "scene/camera.h"
#include "scene/feature_types.h"
#include "util/types.h"

namespace anchorloc {

// Largest number of images a database can hold; also the factor of the pair id.
constexpr image_pair_t kMaxNumImages = 2147483647;

// Unique id of an unordered image pair, as COLMAP computes it:
// kMaxNumImages * min(id1, id2) + max(id1, id2).
inline image_pair_t ImagePairToPairId(image_t image_id1, image_t image_id2) {
  if (image_id1 > image_id2) std::swap(image_id1, image_id2);
  return kMaxNumImages * image_id1 + image_id2;
}

// The two image ids of a pair id, smaller id first.
inline std::pair<image_t, image_t> PairIdToImagePair(image_pair_t pair_id) {
  const image_t image_id2 = static_cast<image_t>(pair_id % kMaxNumImages);
  const image_t image_id1 = static_cast<image_t>(pair_id / kMaxNumImages);
  return {image_id1, image_id2};
}

// True if the database stores the pair (image_id1, image_id2) the other way
// round, i.e. as (image_id2, image_id1), so match columns must be swapped.
inline bool SwapImagePair(image_t image_id1, image_t image_id2) { return image_id1 > image_id2; }

// One row of the `images` table. The prior pose is cam_from_world as stored in
// prior_qw..prior_tz; a part is nullopt if any of its columns is NULL (or the
// database is of a newer COLMAP without these columns).
struct DatabaseImage {
  image_t image_id = kInvalidImageId;
  std::string name;
  camera_t camera_id = kInvalidCameraId;
  std::optional<Eigen::Vector4d> prior_qvec;  // (w, x, y, z)
  std::optional<Eigen::Vector3d> prior_tvec;

  // The prior cam_from_world if both parts are present.
  std::optional<Rigid3d> PriorCamFromWorld() const;
};

// COLMAP 3.8's TwoViewGeometry::ConfigurationType, with the stored values.
enum class TwoViewGeometryConfig : int {
  kUndefined = 0,
  kDegenerate = 1,
  kCalibrated = 2,
  kUncalibrated = 3,
  kPlanar = 4,
  kPanoramic = 5,
  kPlanarOrPanoramic = 6,
  kWatermark = 7,
  kMultiple = 8,
};

// One row of `two_view_geometries`, oriented from image 1 to image 2:
// x2^T F x1 = 0, x2 ~ H x1, and (qvec, tvec) is cam2_from_cam1. Matrices are
// nullopt where the blob is NULL or empty (COLMAP writes none without inliers).
struct TwoViewGeometry {
  TwoViewGeometryConfig config = TwoViewGeometryConfig::kUndefined;
  FeatureMatches inlier_matches;
  std::optional<Eigen::Matrix3d> F;
  std::optional<Eigen::Matrix3d> E;
  std::optional<Eigen::Matrix3d> H;
  std::optional<Eigen::Vector4d> qvec;  // (w, x, y, z)
  std::optional<Eigen::Vector3d> tvec;
};

// The same geometry seen from image 2 to image 1 (F, E transposed, H inverted,
// relative pose inverted, match columns swapped), as COLMAP's Invert().
TwoViewGeometry InvertTwoViewGeometry(const TwoViewGeometry& geometry);

// An image pair with its number of (inlier) matches.
struct ImagePairCount {
  image_pair_t pair_id = kInvalidImagePairId;
  image_t image_id1 = kInvalidImageId;  // the smaller id
  image_t image_id2 = kInvalidImageId;
  size_t count = 0;
};

// A COLMAP database.db. Read-only by default: the file is opened with
// SQLITE_OPEN_READONLY and never modified. If no writer is live at open time
// (no -wal/-journal file) it is opened immutable and no side files appear, so
// no other process may start writing it meanwhile. Read-write creates the file
// with the COLMAP 3.8 schema if needed. Opening throws anchorloc::Error naming
// the file if it is not SQLite or lacks a required table or column; tables and
// columns of newer COLMAP versions are accepted. Reads of malformed rows throw
// naming the table, the row and the sizes. Not thread-safe; move-only.
class Database {
 public:
  enum class Mode { kReadOnly, kReadWrite };

  // Opens (kReadWrite: creates if missing) the database at `path`.
  static Database Open(const std::filesystem::path& path, Mode mode = Mode::kReadOnly);
  explicit Database(const std::filesystem::path& path, Mode mode = Mode::kReadOnly);
  ~Database();
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::filesystem::path& path() const;
  bool IsReadOnly() const;

  // Existence of rows; the order of the two image ids does not matter.
  bool ExistsCamera(camera_t camera_id) const;
  bool ExistsImage(image_t image_id) const;
  bool ExistsKeypoints(image_t image_id) const;
  bool ExistsDescriptors(image_t image_id) const;
  bool ExistsMatches(image_t image_id1, image_t image_id2) const;
  bool ExistsTwoViewGeometry(image_t image_id1, image_t image_id2) const;

  // Row counts of tables.
  size_t NumCameras() const;
  size_t NumImages() const;
  size_t NumMatchedImagePairs() const;   // rows of `matches`
  size_t NumVerifiedImagePairs() const;  // rows of `two_view_geometries`

  // Stored `rows` of one entry; 0 if there is none.
  size_t NumKeypoints(image_t image_id) const;
  size_t NumDescriptors(image_t image_id) const;
  size_t NumMatches(image_t image_id1, image_t image_id2) const;
  size_t NumInlierMatches(image_t image_id1, image_t image_id2) const;

  // The camera with this id; throws if it does not exist or is malformed.
  Camera ReadCamera(camera_t camera_id) const;
  std::vector<Camera> ReadAllCameras() const;

  // The image with this id (throws if absent), or with this name (nullopt).
  DatabaseImage ReadImage(image_t image_id) const;
  std::optional<DatabaseImage> ReadImageWithName(const std::string& name) const;
  std::vector<DatabaseImage> ReadAllImages() const;
  // All image ids in increasing order.
  std::vector<image_t> ReadAllImageIds() const;

  // Features of an image; empty if the image has none stored.
  FeatureKeypoints ReadKeypoints(image_t image_id) const;
  FeatureDescriptors ReadDescriptors(image_t image_id) const;

  // Matches / geometry oriented as asked: column 0 indexes image_id1's
  // keypoints. Empty (config kUndefined) if the pair has none stored.
  FeatureMatches ReadMatches(image_t image_id1, image_t image_id2) const;
  TwoViewGeometry ReadTwoViewGeometry(image_t image_id1, image_t image_id2) const;

  // Every pair with at least one inlier match and its number of inliers, in
  // increasing pair id order (one query; used for retrieval candidates).
  std::vector<ImagePairCount> ReadVerifiedImagePairs() const;
  // Every pair with at least one raw match and its number of matches.
  std::vector<ImagePairCount> ReadMatchedImagePairs() const;

  // Writers; all throw in read-only mode and if the row already exists.
  // Returns the camera id (a new one unless `use_camera_id`).
  camera_t WriteCamera(const Camera& camera, bool use_camera_id = false);
  // Returns the image id (a new one unless `use_image_id`); writes the prior.
  image_t WriteImage(const DatabaseImage& image, bool use_image_id = false);
  void WriteKeypoints(image_t image_id, const FeatureKeypoints& keypoints);
  void WriteDescriptors(image_t image_id, const FeatureDescriptors& descriptors);
  // Stores the matches for (min id, max id), swapping columns if needed.
  void WriteMatches(image_t image_id1, image_t image_id2, const FeatureMatches& matches);
  // Stores the geometry for (min id, max id), inverting it if needed.
  void WriteTwoViewGeometry(image_t image_id1, image_t image_id2, const TwoViewGeometry& geometry);

  // Removes the entries of one pair if present (read-write only).
  void DeleteMatches(image_t image_id1, image_t image_id2);
  void DeleteTwoViewGeometry(image_t image_id1, image_t image_id2);

  // Groups writes into one transaction (much faster); not nestable. Prefer
  // DatabaseTransaction.
  void BeginTransaction();
  void EndTransaction();       // commits
  void RollbackTransaction();  // discards

  // The SQLite connection; opaque, defined in database.cc.
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Scoped transaction: begins on construction; Commit() or the destructor
// commits, but a destructor run by an exception's unwinding rolls back.
class DatabaseTransaction {
 public:
  explicit DatabaseTransaction(Database* database);
  // Throws if the final commit fails (unless already unwinding).
  ~DatabaseTransaction() noexcept(false);
  DatabaseTransaction(const DatabaseTransaction&) = delete;
  DatabaseTransaction& operator=(const DatabaseTransaction&) = delete;

  // Commits now; the destructor then does nothing.
  void Commit();

 private:
  Database* database_;
  int num_uncaught_exceptions_;
  bool done_ = false;
};

}  // namespace anchorloc
