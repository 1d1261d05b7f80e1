// COLMAP 3.8 binary model files. Layouts (all little-endian):
//   cameras.bin:  uint64 count, then per camera: uint32 camera_id, int32 model_id,
//                 uint64 width, uint64 height, double params[model's count].
//   images.bin:   uint64 count, then per image: uint32 image_id, double qw qx qy qz,
//                 double tx ty tz, uint32 camera_id, NUL-terminated name,
//                 uint64 num_points2D, then per point2D: double x y, uint64 point3D_id.
//   points3D.bin: uint64 count, then per point: uint64 point3D_id, double x y z,
//                 uint8 r g b, double error, uint64 track_length, then per
//                 element: uint32 image_id, uint32 point2D_idx.
#include <cmath>

#include "scene/reconstruction_io.h"
#include "util/binary_io.h"
#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

// Smallest record sizes in bytes, to bound counts read from a file.
constexpr uint64_t kMinCameraBytes = 4 + 4 + 8 + 8;
constexpr uint64_t kMinImageBytes = 4 + 4 * 8 + 3 * 8 + 4 + 1 + 8;
constexpr uint64_t kPoint2DBytes = 2 * 8 + 8;
constexpr uint64_t kMinPoint3DBytes = 8 + 3 * 8 + 3 + 8 + 8;
constexpr uint64_t kTrackElementBytes = 4 + 4;

std::string RecordName(const char* kind, uint64_t index, uint64_t count) {
  return StrCat(kind, " record ", index + 1, " of ", count);
}

std::string RecordName(const char* kind, uint64_t id, uint64_t index, uint64_t count) {
  return StrCat(kind, " ", id, " (record ", index + 1, " of ", count, ")");
}

void ReadCameras(BinaryReader* reader, Reconstruction* reconstruction) {
  const uint64_t num_cameras = reader->Read<uint64_t>("number of cameras");
  reader->CheckCount(num_cameras, kMinCameraBytes, "number of cameras");
  for (uint64_t i = 0; i < num_cameras; ++i) {
    reader->SetRecord(RecordName("camera", i, num_cameras));
    Camera camera;
    camera.camera_id = reader->Read<camera_t>("camera_id");
    reader->SetRecord(RecordName("camera", camera.camera_id, i, num_cameras));
    if (reconstruction->ExistsCamera(camera.camera_id)) reader->Fail("duplicate camera id");
    const int32_t model_id = reader->Read<int32_t>("model_id");
    try {
      camera.model_id = CameraModelFromId(model_id);
    } catch (const Error& error) {
      reader->Fail(error.what());
    }
    camera.width = reader->Read<uint64_t>("width");
    camera.height = reader->Read<uint64_t>("height");
    camera.params.resize(CameraModelNumParams(camera.model_id));
    for (double& param : camera.params) param = reader->Read<double>("params");
    const std::string problem = internal::CameraProblem(camera);
    if (!problem.empty()) reader->Fail(problem);
    reconstruction->AddCamera(std::move(camera));
  }
  reader->SetRecord("");
  reader->ExpectEnd();
}

void ReadImages(BinaryReader* reader, const std::string& cameras_name,
                Reconstruction* reconstruction) {
  const uint64_t num_images = reader->Read<uint64_t>("number of images");
  reader->CheckCount(num_images, kMinImageBytes, "number of images");
  for (uint64_t i = 0; i < num_images; ++i) {
    reader->SetRecord(RecordName("image", i, num_images));
    Image image;
    image.image_id = reader->Read<image_t>("image_id");
    reader->SetRecord(RecordName("image", image.image_id, i, num_images));
    if (reconstruction->ExistsImage(image.image_id)) reader->Fail("duplicate image id");
    const double qw = reader->Read<double>("qw");
    const double qx = reader->Read<double>("qx");
    const double qy = reader->Read<double>("qy");
    const double qz = reader->Read<double>("qz");
    image.cam_from_world.rotation = Eigen::Quaterniond(qw, qx, qy, qz);
    const std::string problem = internal::QuaternionProblem(image.cam_from_world.rotation);
    if (!problem.empty()) reader->Fail(problem);
    for (int k = 0; k < 3; ++k) {
      image.cam_from_world.translation[k] = reader->Read<double>("translation");
    }
    if (!image.cam_from_world.translation.allFinite()) {
      reader->Fail("translation is not finite");
    }
    image.camera_id = reader->Read<camera_t>("camera_id");
    if (!reconstruction->ExistsCamera(image.camera_id)) {
      reader->Fail(
          StrCat("refers to camera ", image.camera_id, ", which ", cameras_name, " lacks"));
    }
    image.name = reader->ReadNulTerminatedString("name");
    const uint64_t num_points2D = reader->Read<uint64_t>("number of points2D");
    reader->CheckCount(num_points2D, kPoint2DBytes, "number of points2D");
    image.points2D.resize(num_points2D);
    for (Point2D& point2D : image.points2D) {
      point2D.xy.x() = reader->Read<double>("point2D x");
      point2D.xy.y() = reader->Read<double>("point2D y");
      point2D.point3D_id = reader->Read<point3D_t>("point2D point3D_id");
    }
    reconstruction->AddImage(std::move(image));
  }
  reader->SetRecord("");
  reader->ExpectEnd();
}

void ReadPoints3D(BinaryReader* reader, Reconstruction* reconstruction) {
  const uint64_t num_points3D = reader->Read<uint64_t>("number of points3D");
  reader->CheckCount(num_points3D, kMinPoint3DBytes, "number of points3D");
  for (uint64_t i = 0; i < num_points3D; ++i) {
    reader->SetRecord(RecordName("point3D", i, num_points3D));
    const point3D_t point3D_id = reader->Read<point3D_t>("point3D_id");
    reader->SetRecord(RecordName("point3D", point3D_id, i, num_points3D));
    if (point3D_id == kInvalidPoint3DId) reader->Fail("the id is the invalid id");
    if (reconstruction->ExistsPoint3D(point3D_id)) reader->Fail("duplicate point3D id");
    Point3D point3D;
    for (int k = 0; k < 3; ++k) point3D.xyz[k] = reader->Read<double>("xyz");
    if (!point3D.xyz.allFinite()) reader->Fail("xyz is not finite");
    for (int k = 0; k < 3; ++k) point3D.color[k] = reader->Read<uint8_t>("color");
    point3D.error = reader->Read<double>("error");
    const uint64_t track_length = reader->Read<uint64_t>("track length");
    reader->CheckCount(track_length, kTrackElementBytes, "track length");
    point3D.track.resize(track_length);
    for (TrackElement& element : point3D.track) {
      element.image_id = reader->Read<image_t>("track image_id");
      element.point2D_idx = reader->Read<point2D_t>("track point2D_idx");
    }
    reconstruction->AddPoint3DWithId(point3D_id, std::move(point3D));
  }
  reader->SetRecord("");
  reader->ExpectEnd();
}

}  // namespace

namespace internal {

Reconstruction ReadReconstructionBinary(BinaryReader* cameras, BinaryReader* images,
                                        BinaryReader* points3D) {
  Reconstruction reconstruction;
  ReadCameras(cameras, &reconstruction);
  ReadImages(images, cameras->name(), &reconstruction);
  ReadPoints3D(points3D, &reconstruction);
  reconstruction.CheckConsistency(
      Reconstruction::SourceNames{cameras->name(), images->name(), points3D->name()});
  return reconstruction;
}

}  // namespace internal

Reconstruction ReadReconstructionBinary(const fs::path& folder) {
  RequireDirectory(folder, "model folder");
  BinaryReader cameras(folder / "cameras.bin");
  BinaryReader images(folder / "images.bin");
  BinaryReader points3D(folder / "points3D.bin");
  return internal::ReadReconstructionBinary(&cameras, &images, &points3D);
}

void WriteReconstructionBinary(const Reconstruction& reconstruction, const fs::path& folder) {
  RequireDirectory(folder, "output folder");

  BinaryWriter cameras;
  cameras.Write<uint64_t>(reconstruction.NumCameras());
  for (const camera_t camera_id : reconstruction.CameraIds()) {
    const Camera& camera = reconstruction.GetCamera(camera_id);
    cameras.Write<camera_t>(camera_id);
    cameras.Write<int32_t>(static_cast<int32_t>(camera.model_id));
    cameras.Write<uint64_t>(camera.width);
    cameras.Write<uint64_t>(camera.height);
    for (const double param : camera.params) cameras.Write<double>(param);
  }
  cameras.WriteToFile(folder / "cameras.bin");

  BinaryWriter images;
  images.Write<uint64_t>(reconstruction.NumImages());
  for (const image_t image_id : reconstruction.ImageIds()) {
    const Image& image = reconstruction.GetImage(image_id);
    images.Write<image_t>(image_id);
    const Eigen::Vector4d qvec = internal::QvecForWriting(image.cam_from_world.rotation);
    for (int k = 0; k < 4; ++k) images.Write<double>(qvec[k]);
    for (int k = 0; k < 3; ++k) images.Write<double>(image.cam_from_world.translation[k]);
    images.Write<camera_t>(image.camera_id);
    images.WriteNulTerminatedString(image.name);
    images.Write<uint64_t>(image.points2D.size());
    for (const Point2D& point2D : image.points2D) {
      images.Write<double>(point2D.xy.x());
      images.Write<double>(point2D.xy.y());
      images.Write<point3D_t>(point2D.point3D_id);
    }
  }
  images.WriteToFile(folder / "images.bin");

  BinaryWriter points;
  points.Write<uint64_t>(reconstruction.NumPoints3D());
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    const Point3D& point3D = reconstruction.GetPoint3D(point3D_id);
    points.Write<point3D_t>(point3D_id);
    for (int k = 0; k < 3; ++k) points.Write<double>(point3D.xyz[k]);
    for (int k = 0; k < 3; ++k) points.Write<uint8_t>(point3D.color[k]);
    points.Write<double>(point3D.error);
    points.Write<uint64_t>(point3D.track.size());
    for (const TrackElement& element : point3D.track) {
      points.Write<image_t>(element.image_id);
      points.Write<point2D_t>(element.point2D_idx);
    }
  }
  points.WriteToFile(folder / "points3D.bin");
}

}  // namespace anchorloc
