#include "scene/reconstruction.h"

#include <algorithm>
#include <unordered_set>
#include <utility>

#include <glog/logging.h>

#include "util/error.h"

namespace anchorloc {
namespace {

// Hash of a track element, to find the odd one out when counts disagree.
struct TrackElementHash {
  size_t operator()(const TrackElement& element) const {
    return std::hash<uint64_t>()((static_cast<uint64_t>(element.image_id) << 32) |
                                 element.point2D_idx);
  }
};

}  // namespace

const std::vector<camera_t>& Reconstruction::CameraIds() const { return camera_order_; }

const std::vector<image_t>& Reconstruction::ImageIds() const { return image_order_; }

std::vector<point3D_t> Reconstruction::Point3DIds() const {
  if (num_deleted_points3D_ == 0) return point3D_order_;
  std::vector<point3D_t> ids;
  ids.reserve(points3D_.size());
  for (const point3D_t id : point3D_order_) {
    if (points3D_.count(id) > 0) ids.push_back(id);
  }
  return ids;
}

size_t Reconstruction::NumCameras() const { return cameras_.size(); }
size_t Reconstruction::NumImages() const { return images_.size(); }
size_t Reconstruction::NumPoints3D() const { return points3D_.size(); }

size_t Reconstruction::NumObservations() const {
  size_t num_observations = 0;
  for (const auto& [id, point3D] : points3D_) num_observations += point3D.track.size();
  return num_observations;
}

bool Reconstruction::ExistsCamera(const camera_t camera_id) const {
  return cameras_.count(camera_id) > 0;
}
bool Reconstruction::ExistsImage(const image_t image_id) const {
  return images_.count(image_id) > 0;
}
bool Reconstruction::ExistsPoint3D(const point3D_t point3D_id) const {
  return points3D_.count(point3D_id) > 0;
}

const Camera& Reconstruction::GetCamera(const camera_t camera_id) const {
  const auto it = cameras_.find(camera_id);
  if (it == cameras_.end()) ThrowError("camera ", camera_id, " does not exist");
  return it->second;
}
Camera& Reconstruction::GetCamera(const camera_t camera_id) {
  return const_cast<Camera&>(std::as_const(*this).GetCamera(camera_id));
}

const Image& Reconstruction::GetImage(const image_t image_id) const {
  const auto it = images_.find(image_id);
  if (it == images_.end()) ThrowError("image ", image_id, " does not exist");
  return it->second;
}
Image& Reconstruction::GetImage(const image_t image_id) {
  return const_cast<Image&>(std::as_const(*this).GetImage(image_id));
}

const Point3D& Reconstruction::GetPoint3D(const point3D_t point3D_id) const {
  const auto it = points3D_.find(point3D_id);
  if (it == points3D_.end()) ThrowError("point3D ", point3D_id, " does not exist");
  return it->second;
}
Point3D& Reconstruction::GetPoint3D(const point3D_t point3D_id) {
  return const_cast<Point3D&>(std::as_const(*this).GetPoint3D(point3D_id));
}

const Image* Reconstruction::FindImageWithName(const std::string& name) const {
  for (const image_t image_id : image_order_) {
    const Image& image = images_.at(image_id);
    if (image.name == name) return &image;
  }
  return nullptr;
}

void Reconstruction::AddCamera(Camera camera) {
  const camera_t camera_id = camera.camera_id;
  if (camera_id == kInvalidCameraId) ThrowError("cannot add a camera with the invalid id");
  if (ExistsCamera(camera_id)) ThrowError("camera ", camera_id, " already exists");
  cameras_.emplace(camera_id, std::move(camera));
  camera_order_.push_back(camera_id);
}

void Reconstruction::AddImage(Image image) {
  const image_t image_id = image.image_id;
  if (image_id == kInvalidImageId) ThrowError("cannot add an image with the invalid id");
  if (ExistsImage(image_id)) ThrowError("image ", image_id, " already exists");
  if (!ExistsCamera(image.camera_id)) {
    ThrowError("image ", image_id, " refers to camera ", image.camera_id, ", which does not exist");
  }
  images_.emplace(image_id, std::move(image));
  image_order_.push_back(image_id);
}

void Reconstruction::AddPoint3DWithId(const point3D_t point3D_id, Point3D point3D) {
  if (point3D_id == kInvalidPoint3DId) {
    ThrowError("cannot add a point3D with the invalid id");
  }
  if (ExistsPoint3D(point3D_id)) ThrowError("point3D ", point3D_id, " already exists");
  // A deleted id may still sit in the order; drop stale ids so it cannot repeat.
  if (num_deleted_points3D_ > 0) CompactPoint3DOrder();
  points3D_.emplace(point3D_id, std::move(point3D));
  point3D_order_.push_back(point3D_id);
  max_point3D_id_ = std::max(max_point3D_id_, point3D_id);
}

point3D_t Reconstruction::AddPoint3D(const Eigen::Vector3d& xyz, std::vector<TrackElement> track,
                                     const Eigen::Matrix<uint8_t, 3, 1>& color) {
  if (max_point3D_id_ + 1 == kInvalidPoint3DId) ThrowError("point3D ids exhausted");
  const point3D_t point3D_id = max_point3D_id_ + 1;
  // Validate every element before linking any, so a failure leaves no trace.
  std::unordered_set<TrackElement, TrackElementHash> seen;
  for (const TrackElement& element : track) {
    const Image& image = GetImage(element.image_id);
    if (element.point2D_idx >= image.points2D.size()) {
      ThrowError("new point3D: image ", element.image_id, " has no point2D ", element.point2D_idx,
                 " (it has ", image.points2D.size(), ")");
    }
    const Point2D& point2D = image.points2D[element.point2D_idx];
    if (point2D.HasPoint3D()) {
      ThrowError("new point3D: image ", element.image_id, " point2D ", element.point2D_idx,
                 " already belongs to point3D ", point2D.point3D_id);
    }
    if (!seen.insert(element).second) {
      ThrowError("new point3D: track lists image ", element.image_id, " point2D ",
                 element.point2D_idx, " twice");
    }
  }
  for (const TrackElement& element : track) {
    images_.at(element.image_id).points2D[element.point2D_idx].point3D_id = point3D_id;
  }
  Point3D point3D;
  point3D.xyz = xyz;
  point3D.color = color;
  point3D.track = std::move(track);
  points3D_.emplace(point3D_id, std::move(point3D));
  point3D_order_.push_back(point3D_id);
  max_point3D_id_ = point3D_id;
  return point3D_id;
}

void Reconstruction::AddObservation(const point3D_t point3D_id, const TrackElement& element) {
  Point3D& point3D = GetPoint3D(point3D_id);
  Image& image = GetImage(element.image_id);
  if (element.point2D_idx >= image.points2D.size()) {
    ThrowError("point3D ", point3D_id, ": image ", element.image_id, " has no point2D ",
               element.point2D_idx, " (it has ", image.points2D.size(), ")");
  }
  Point2D& point2D = image.points2D[element.point2D_idx];
  if (point2D.HasPoint3D()) {
    ThrowError("point3D ", point3D_id, ": image ", element.image_id, " point2D ",
               element.point2D_idx, " already belongs to point3D ", point2D.point3D_id);
  }
  point2D.point3D_id = point3D_id;
  point3D.track.push_back(element);
}

void Reconstruction::DeleteObservation(const image_t image_id, const point2D_t point2D_idx) {
  Image& image = GetImage(image_id);
  if (point2D_idx >= image.points2D.size()) {
    ThrowError("image ", image_id, " has no point2D ", point2D_idx, " (it has ",
               image.points2D.size(), ")");
  }
  Point2D& point2D = image.points2D[point2D_idx];
  if (!point2D.HasPoint3D()) {
    ThrowError("image ", image_id, " point2D ", point2D_idx, " observes no point3D");
  }
  std::vector<TrackElement>& track = GetPoint3D(point2D.point3D_id).track;
  const auto it = std::find(track.begin(), track.end(), TrackElement{image_id, point2D_idx});
  if (it != track.end()) track.erase(it);
  point2D.point3D_id = kInvalidPoint3DId;
}

void Reconstruction::DeletePoint3D(const point3D_t point3D_id) {
  const auto it = points3D_.find(point3D_id);
  if (it == points3D_.end()) ThrowError("point3D ", point3D_id, " does not exist");
  for (const TrackElement& element : it->second.track) {
    const auto image_it = images_.find(element.image_id);
    if (image_it == images_.end()) continue;
    std::vector<Point2D>& points2D = image_it->second.points2D;
    if (element.point2D_idx < points2D.size() &&
        points2D[element.point2D_idx].point3D_id == point3D_id) {
      points2D[element.point2D_idx].point3D_id = kInvalidPoint3DId;
    }
  }
  points3D_.erase(it);
  ++num_deleted_points3D_;
  if (num_deleted_points3D_ > point3D_order_.size() / 2) CompactPoint3DOrder();
}

void Reconstruction::DeleteImage(const image_t image_id) {
  Image& image = GetImage(image_id);
  for (point2D_t idx = 0; idx < image.points2D.size(); ++idx) {
    if (image.points2D[idx].HasPoint3D()) DeleteObservation(image_id, idx);
  }
  images_.erase(image_id);
  image_order_.erase(std::find(image_order_.begin(), image_order_.end(), image_id));
}

void Reconstruction::CompactPoint3DOrder() {
  point3D_order_.erase(
      std::remove_if(point3D_order_.begin(), point3D_order_.end(),
                     [this](const point3D_t id) { return points3D_.count(id) == 0; }),
      point3D_order_.end());
  num_deleted_points3D_ = 0;
}

void Reconstruction::CheckConsistency(const std::string& source) const {
  CheckConsistency(SourceNames{source, source, source});
}

void Reconstruction::CheckConsistency(const SourceNames& sources) const {
  size_t num_links = 0;
  for (const image_t image_id : image_order_) {
    const Image& image = images_.at(image_id);
    if (!ExistsCamera(image.camera_id)) {
      ThrowError(sources.images, ": image ", image_id, " refers to camera ", image.camera_id,
                 ", which does not exist in ", sources.cameras);
    }
    for (size_t idx = 0; idx < image.points2D.size(); ++idx) {
      const point3D_t point3D_id = image.points2D[idx].point3D_id;
      if (point3D_id == kInvalidPoint3DId) continue;
      if (!ExistsPoint3D(point3D_id)) {
        ThrowError(sources.images, ": image ", image_id, " point2D ", idx, " refers to point3D ",
                   point3D_id, ", which does not exist in ", sources.points3D);
      }
      ++num_links;
    }
  }
  size_t num_track_elements = 0;
  for (const point3D_t point3D_id : Point3DIds()) {
    const Point3D& point3D = points3D_.at(point3D_id);
    for (const TrackElement& element : point3D.track) {
      const auto image_it = images_.find(element.image_id);
      if (image_it == images_.end()) {
        ThrowError(sources.points3D, ": point3D ", point3D_id, " track refers to image ",
                   element.image_id, ", which does not exist in ", sources.images);
      }
      const std::vector<Point2D>& points2D = image_it->second.points2D;
      if (element.point2D_idx >= points2D.size()) {
        ThrowError(sources.points3D, ": point3D ", point3D_id, " track refers to image ",
                   element.image_id, " point2D ", element.point2D_idx, ", but that image has only ",
                   points2D.size(), " points2D in ", sources.images);
      }
      const point3D_t linked_id = points2D[element.point2D_idx].point3D_id;
      if (linked_id != point3D_id) {
        ThrowError(sources.points3D, ": point3D ", point3D_id, " track refers to image ",
                   element.image_id, " point2D ", element.point2D_idx, ", which ", sources.images,
                   " links to ",
                   linked_id == kInvalidPoint3DId ? std::string("no point3D")
                                                  : StrCat("point3D ", linked_id));
      }
    }
    num_track_elements += point3D.track.size();
  }
  if (num_track_elements == num_links) return;
  // Every track element links back, so the counts differ only through a
  // duplicated track element; name it.
  for (const point3D_t point3D_id : Point3DIds()) {
    std::unordered_set<TrackElement, TrackElementHash> seen;
    for (const TrackElement& element : points3D_.at(point3D_id).track) {
      if (!seen.insert(element).second) {
        ThrowError(sources.points3D, ": point3D ", point3D_id, " track lists image ",
                   element.image_id, " point2D ", element.point2D_idx, " twice");
      }
    }
  }
  // No duplicates, so some point2D claims a point whose track omits it.
  std::unordered_set<TrackElement, TrackElementHash> tracked;
  for (const auto& [point3D_id, point3D] : points3D_) {
    tracked.insert(point3D.track.begin(), point3D.track.end());
  }
  for (const image_t image_id : image_order_) {
    const std::vector<Point2D>& points2D = images_.at(image_id).points2D;
    for (point2D_t idx = 0; idx < points2D.size(); ++idx) {
      if (points2D[idx].HasPoint3D() && tracked.count({image_id, idx}) == 0) {
        ThrowError(sources.images, ": image ", image_id, " point2D ", idx, " refers to point3D ",
                   points2D[idx].point3D_id, ", whose track in ", sources.points3D,
                   " does not list it");
      }
    }
  }
  LOG(FATAL) << "unreachable: link counts differ without a culprit";
}

double MedianPointDepth(const Reconstruction& reconstruction, image_t image_id) {
  const Image& image = reconstruction.GetImage(image_id);
  std::vector<double> depths;
  for (const Point2D& point2D : image.points2D) {
    if (!point2D.HasPoint3D()) continue;
    const Eigen::Vector3d in_cam =
        image.cam_from_world * reconstruction.GetPoint3D(point2D.point3D_id).xyz;
    if (in_cam.z() > 0) depths.push_back(in_cam.z());
  }
  if (depths.empty()) return 0.0;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return depths[depths.size() / 2];
}

}  // namespace anchorloc
