// A sparse model: cameras, registered images and 3D points with tracks.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "scene/camera.h"
#include "scene/image.h"
#include "scene/point3d.h"
#include "util/types.h"

namespace anchorloc {

// Cameras, images and points3D keyed by id. Each kind iterates in insertion
// order (the order records were read from a file), so reading and writing a
// model that COLMAP wrote reproduces its files byte for byte.
class Reconstruction {
 public:
  // Ordered views: the ids of each kind in insertion order.
  const std::vector<camera_t>& CameraIds() const;
  const std::vector<image_t>& ImageIds() const;
  std::vector<point3D_t> Point3DIds() const;

  size_t NumCameras() const;
  size_t NumImages() const;
  size_t NumPoints3D() const;
  // Total track length over all points.
  size_t NumObservations() const;

  bool ExistsCamera(camera_t camera_id) const;
  bool ExistsImage(image_t image_id) const;
  bool ExistsPoint3D(point3D_t point3D_id) const;

  // Accessors; throw anchorloc::Error naming the id if it does not exist.
  const Camera& GetCamera(camera_t camera_id) const;
  Camera& GetCamera(camera_t camera_id);
  const Image& GetImage(image_t image_id) const;
  Image& GetImage(image_t image_id);
  const Point3D& GetPoint3D(point3D_t point3D_id) const;
  Point3D& GetPoint3D(point3D_t point3D_id);

  // Image with that name, or nullptr (linear search).
  const Image* FindImageWithName(const std::string& name) const;

  // Adders; throw if the id is taken (or, for images, the camera is missing).
  void AddCamera(Camera camera);
  void AddImage(Image image);
  // Adds a point with a given id (as read from a file); the id must be new.
  void AddPoint3DWithId(point3D_t point3D_id, Point3D point3D);
  // Adds a point with a fresh id (max id + 1) and links its track's points2D
  // to it; returns the id.
  point3D_t AddPoint3D(
      const Eigen::Vector3d& xyz, std::vector<TrackElement> track,
      const Eigen::Matrix<uint8_t, 3, 1>& color = Eigen::Matrix<uint8_t, 3, 1>::Zero());

  // Adds an observation to a point's track and links the image's point2D.
  void AddObservation(point3D_t point3D_id, const TrackElement& element);
  // Unlinks an image's point2D from its 3D point and removes that element
  // from the point's track; the point stays even if its track becomes short.
  // Throws anchorloc::Error if the image, the point2D or its link is missing.
  void DeleteObservation(image_t image_id, point2D_t point2D_idx);
  // Removes a point and unlinks every image point2D that referred to it.
  void DeletePoint3D(point3D_t point3D_id);
  // Removes an image after deleting its observations from the points' tracks
  // (the points stay, even with short tracks). Throws if it does not exist.
  void DeleteImage(image_t image_id);

  // Names of the sources of each kind of record, used in CheckConsistency's
  // messages (e.g. the paths of cameras.bin, images.bin, points3D.bin).
  struct SourceNames {
    std::string cameras;
    std::string images;
    std::string points3D;
  };

  // Throws anchorloc::Error (prefixed with `source`, e.g. a folder name) if
  // images refer to missing cameras or points, points to missing images or
  // out-of-range points2D, or the two directions of a link disagree.
  void CheckConsistency(const std::string& source) const;
  // As above, naming the source of each kind of record in the messages.
  void CheckConsistency(const SourceNames& sources) const;

 private:
  std::unordered_map<camera_t, Camera> cameras_;
  std::unordered_map<image_t, Image> images_;
  std::unordered_map<point3D_t, Point3D> points3D_;
  std::vector<camera_t> camera_order_;
  std::vector<image_t> image_order_;
  // May hold deleted ids (filtered by Point3DIds); compacted when more than
  // half are stale and before an id is added explicitly, so no id repeats.
  std::vector<point3D_t> point3D_order_;
  size_t num_deleted_points3D_ = 0;
  point3D_t max_point3D_id_ = 0;

  void CompactPoint3DOrder();
};

// Median depth (camera z) of the image's observed 3D points; 0 if none.
double MedianPointDepth(const Reconstruction& reconstruction, image_t image_id);

}  // namespace anchorloc
