#include "scene/reconstruction_io.h"

#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

constexpr uint32_t kSeed = 20230417;

// A model with three camera models, ids inserted out of order, a name with a
// space, an image without points2D, and a point with an empty track.
Reconstruction MakeSyntheticReconstruction(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  Reconstruction reconstruction;

  const std::vector<std::pair<camera_t, CameraModelId>> cameras = {
      {3, CameraModelId::kSimpleRadial}, {1, CameraModelId::kPinhole}, {8, CameraModelId::kOpenCV}};
  for (const auto& [camera_id, model_id] : cameras) {
    Camera camera;
    camera.camera_id = camera_id;
    camera.model_id = model_id;
    camera.width = 640 + camera_id;
    camera.height = 480;
    camera.params.resize(CameraModelNumParams(model_id));
    for (double& param : camera.params) param = 300.0 * uniform(rng);
    reconstruction.AddCamera(camera);
  }

  const std::vector<image_t> image_ids = {10, 2, 5, 7, 1};
  for (size_t i = 0; i < image_ids.size(); ++i) {
    Image image;
    image.image_id = image_ids[i];
    image.camera_id = cameras[i % cameras.size()].first;
    image.name = i == 2 ? "frames/name with space.png"
                        : "frames/img_" + std::to_string(image_ids[i]) + ".png";
    // Named draws: the order of a call's arguments is unspecified, and gcc
    // and clang would draw different models from the same seed.
    const double qw = normal(rng), qx = normal(rng), qy = normal(rng), qz = normal(rng);
    image.cam_from_world.rotation = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    const double tx = uniform(rng), ty = uniform(rng), tz = uniform(rng);
    image.cam_from_world.translation = 10.0 * Eigen::Vector3d(tx, ty, tz);
    const size_t num_points2D = i == 3 ? 0 : 40 + 7 * i;
    image.points2D.resize(num_points2D);
    for (Point2D& point2D : image.points2D) {
      point2D.xy = Eigen::Vector2d(320.0 + 320.0 * uniform(rng), 240.0 + 240.0 * uniform(rng));
    }
    reconstruction.AddImage(image);
  }

  std::uniform_int_distribution<int> color(0, 255);
  for (int i = 0; i < 60; ++i) {
    std::vector<TrackElement> track;
    for (const image_t image_id : image_ids) {
      const Image& image = reconstruction.GetImage(image_id);
      if (image.points2D.empty() || uniform(rng) < -0.5) continue;  // 3/4 see it
      const point2D_t idx = static_cast<point2D_t>(
          std::uniform_int_distribution<size_t>(0, image.points2D.size() - 1)(rng));
      if (!image.points2D[idx].HasPoint3D()) track.push_back({image_id, idx});
    }
    const point3D_t point3D_id = reconstruction.AddPoint3D(
        5.0 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)), track,
        Eigen::Matrix<uint8_t, 3, 1>(color(rng), color(rng), color(rng)));
    reconstruction.GetPoint3D(point3D_id).error = 0.5 + uniform(rng);
  }
  // Out-of-order ids and an empty track, as a real model may hold.
  reconstruction.DeletePoint3D(7);
  reconstruction.DeletePoint3D(30);
  Point3D lonely;
  lonely.xyz = Eigen::Vector3d(1.0 / 3.0, -2.5e-7, 1e5);
  lonely.error = -1.0;
  reconstruction.AddPoint3DWithId(7, lonely);
  return reconstruction;
}

void ExpectReconstructionsEqual(const Reconstruction& a, const Reconstruction& b) {
  ASSERT_EQ(a.CameraIds(), b.CameraIds());
  ASSERT_EQ(a.ImageIds(), b.ImageIds());
  ASSERT_EQ(a.Point3DIds(), b.Point3DIds());
  for (const camera_t camera_id : a.CameraIds()) {
    const Camera& ca = a.GetCamera(camera_id);
    const Camera& cb = b.GetCamera(camera_id);
    EXPECT_EQ(ca.model_id, cb.model_id);
    EXPECT_EQ(ca.width, cb.width);
    EXPECT_EQ(ca.height, cb.height);
    EXPECT_EQ(ca.params, cb.params);  // exact: 17 digits round-trip a double
  }
  for (const image_t image_id : a.ImageIds()) {
    const Image& ia = a.GetImage(image_id);
    const Image& ib = b.GetImage(image_id);
    EXPECT_EQ(ia.name, ib.name);
    EXPECT_EQ(ia.camera_id, ib.camera_id);
    EXPECT_EQ(ia.cam_from_world.rotation.coeffs(), ib.cam_from_world.rotation.coeffs());
    EXPECT_EQ(ia.cam_from_world.translation, ib.cam_from_world.translation);
    ASSERT_EQ(ia.points2D.size(), ib.points2D.size());
    for (size_t k = 0; k < ia.points2D.size(); ++k) {
      EXPECT_EQ(ia.points2D[k].xy, ib.points2D[k].xy);
      EXPECT_EQ(ia.points2D[k].point3D_id, ib.points2D[k].point3D_id);
    }
  }
  for (const point3D_t point3D_id : a.Point3DIds()) {
    const Point3D& pa = a.GetPoint3D(point3D_id);
    const Point3D& pb = b.GetPoint3D(point3D_id);
    EXPECT_EQ(pa.xyz, pb.xyz);
    EXPECT_EQ(pa.color, pb.color);
    EXPECT_EQ(pa.error, pb.error);
    EXPECT_EQ(pa.track, pb.track);
  }
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// Runs `read` and expects an anchorloc::Error whose message holds every fragment.
template <typename Read>
void ExpectReadError(const Read& read, const std::vector<std::string>& fragments) {
  try {
    read();
    ADD_FAILURE() << "expected an error";
  } catch (const Error& error) {
    for (const std::string& fragment : fragments) {
      EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos)
          << "missing '" << fragment << "' in: " << error.what();
    }
  }
}

TEST(ReconstructionIo, SyntheticModelIsConsistent) {
  const Reconstruction reconstruction = MakeSyntheticReconstruction(kSeed);
  reconstruction.CheckConsistency("synthetic");
  EXPECT_EQ(reconstruction.NumCameras(), 3u);
  EXPECT_EQ(reconstruction.NumImages(), 5u);
  EXPECT_EQ(reconstruction.NumPoints3D(), 59u);
  EXPECT_GT(reconstruction.NumObservations(), 90u);  // 109 with this seed
  EXPECT_EQ(reconstruction.Point3DIds().back(), 7u);
}

TEST(ReconstructionIo, BinaryRoundTripIsExact) {
  test::TempDir dir("io_bin");
  const Reconstruction original = MakeSyntheticReconstruction(kSeed);
  WriteReconstructionBinary(original, dir.path());
  ExpectReconstructionsEqual(original, ReadReconstructionBinary(dir.path()));
}

TEST(ReconstructionIo, TextRoundTripIsExact) {
  test::TempDir dir("io_txt");
  const Reconstruction original = MakeSyntheticReconstruction(kSeed);
  WriteReconstructionText(original, dir.path());
  ExpectReconstructionsEqual(original, ReadReconstructionText(dir.path()));
}

TEST(ReconstructionIo, WriteReadWriteIsByteIdentical) {
  test::TempDir dir("io_bytes");
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  const Reconstruction original = MakeSyntheticReconstruction(kSeed);
  WriteReconstructionBinary(original, dir / "a");
  WriteReconstructionText(original, dir / "a");
  WriteReconstructionBinary(ReadReconstructionBinary(dir / "a"), dir / "b");
  WriteReconstructionText(ReadReconstructionText(dir / "a"), dir / "b");
  for (const char* name :
       {"cameras.bin", "images.bin", "points3D.bin", "cameras.txt", "images.txt", "points3D.txt"}) {
    EXPECT_TRUE(test::FilesIdentical(dir / "a" / name, dir / "b" / name)) << name;
  }
}

TEST(ReconstructionIo, TextLayoutMatchesColmap) {
  // Expected text follows COLMAP 3.8's writers: 17 significant digits, fields
  // separated by one space, a trailing space after ERROR when the track is
  // empty, an empty line for an image without points2D, -1 for no point3D.
  Reconstruction reconstruction;
  Camera camera;
  camera.camera_id = 1;
  camera.model_id = CameraModelId::kSimpleRadial;
  camera.width = 640;
  camera.height = 480;
  camera.params = {500.5, 320.0, 240.0, 1.0 / 3.0};
  reconstruction.AddCamera(camera);
  Image image;
  image.image_id = 4;
  image.camera_id = 1;
  image.name = "a.png";
  image.cam_from_world.translation = Eigen::Vector3d(0.1, -2.0, 3.0);
  image.points2D.resize(2);
  image.points2D[0].xy = Eigen::Vector2d(1.5, 2.0);
  image.points2D[1].xy = Eigen::Vector2d(3.0, 4.25);
  reconstruction.AddImage(image);
  image.image_id = 2;
  image.name = "b.png";
  image.points2D.clear();
  reconstruction.AddImage(image);
  reconstruction.AddPoint3D(Eigen::Vector3d(1.0, 2.0, 0.1), {{4, 1}},
                            Eigen::Matrix<uint8_t, 3, 1>(255, 0, 7));
  reconstruction.AddPoint3D(Eigen::Vector3d(0.0, -1.0, 2.0), {});

  test::TempDir dir("io_layout");
  WriteReconstructionText(reconstruction, dir.path());
  EXPECT_EQ(ReadFileContents(dir / "cameras.txt"),
            "# Camera list with one line of data per camera:\n"
            "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
            "# Number of cameras: 1\n"
            "1 SIMPLE_RADIAL 640 480 500.5 320 240 0.33333333333333331\n");
  EXPECT_EQ(ReadFileContents(dir / "images.txt"),
            "# Image list with two lines of data per image:\n"
            "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
            "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
            "# Number of images: 2, mean observations per image: 0.5\n"
            "4 1 0 0 0 0.10000000000000001 -2 3 1 a.png\n"
            "1.5 2 -1 3 4.25 1\n"
            "2 1 0 0 0 0.10000000000000001 -2 3 1 b.png\n"
            "\n");
  EXPECT_EQ(ReadFileContents(dir / "points3D.txt"),
            "# 3D point list with one line of data per point:\n"
            "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
            "# Number of points: 2, mean track length: 0.5\n"
            "1 1 2 0.10000000000000001 255 0 7 -1 4 1\n"
            "2 0 -1 2 0 0 0 -1 \n");
}

TEST(ReconstructionIo, ReadReconstructionDetectsFormatAndIgnoresExtraFiles) {
  test::TempDir dir("io_detect");
  const Reconstruction original = MakeSyntheticReconstruction(kSeed);
  fs::create_directories(dir / "bin");
  fs::create_directories(dir / "txt");
  WriteReconstructionBinary(original, dir / "bin");
  WriteReconstructionText(original, dir / "txt");
  // Files of newer COLMAP versions and the GUI's project file are ignored.
  for (const char* extra : {"rigs.bin", "frames.bin", "project.ini"}) {
    WriteBytes(dir / "bin" / extra, "\x05garbage");
    WriteBytes(dir / "txt" / extra, "\x05garbage");
  }
  ExpectReconstructionsEqual(original, ReadReconstruction(dir / "bin"));
  ExpectReconstructionsEqual(original, ReadReconstruction(dir / "txt"));
  // Warned about: newer COLMAP's files and the other format's; not the
  // project file nor the logs and lists our commands write beside a model.
  for (const char* ours : {"anchor_log.csv", "anchors.txt", "registration_log.csv",
                           "trajectory.txt", "matches.txt", "state.txt"}) {
    WriteBytes(dir / "bin" / ours, "x");
  }
  WriteBytes(dir / "bin" / "cameras.txt", "x");
  EXPECT_EQ(UnknownModelFolderFiles(dir / "bin", ".bin"),
            (std::vector<std::string>{"cameras.txt", "frames.bin", "rigs.bin"}));
  EXPECT_EQ(UnknownModelFolderFiles(dir / "txt", ".txt"),
            (std::vector<std::string>{"frames.bin", "rigs.bin"}));
  ExpectReconstructionsEqual(original, ReadReconstruction(dir / "bin"));
  fs::create_directories(dir / "empty");
  ExpectReadError([&] { ReadReconstruction(dir / "empty"); }, {"neither cameras.bin"});
  // A partial model names the missing file.
  fs::remove(dir / "bin" / "images.bin");
  ExpectReadError([&] { ReadReconstruction(dir / "bin"); }, {"images.bin is missing"});
  fs::remove(dir / "txt" / "cameras.txt");
  fs::remove(dir / "txt" / "points3D.txt");
  ExpectReadError([&] { ReadReconstruction(dir / "txt"); },
                  {"cameras.txt and points3D.txt are missing"});
}

class CorruptedImagesBin : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteReconstructionBinary(MakeSyntheticReconstruction(kSeed), dir_.path());
    cameras_ = ReadFileContents(dir_ / "cameras.bin");
    original_ = ReadFileContents(dir_ / "images.bin");
    points3D_ = ReadFileContents(dir_ / "points3D.bin");
  }
  // Reads the model with `bytes` as images.bin, in memory (the many cases
  // would otherwise spend seconds writing files).
  void ReadWith(const std::string& bytes) const { ReadAll(cameras_, bytes, points3D_); }
  void ReadAll(const std::string& cameras_bytes, const std::string& images_bytes,
               const std::string& points3D_bytes) const {
    BinaryReader cameras(cameras_bytes, (dir_ / "cameras.bin").string());
    BinaryReader images(images_bytes, (dir_ / "images.bin").string());
    BinaryReader points3D(points3D_bytes, (dir_ / "points3D.bin").string());
    internal::ReadReconstructionBinary(&cameras, &images, &points3D);
  }
  // Replaces images.bin on disk with `bytes` and reads the folder.
  void ReadFromDisk(const std::string& bytes) const {
    WriteBytes(dir_ / "images.bin", bytes);
    ReadReconstructionBinary(dir_.path());
  }
  // Overwrites bytes at `offset` with the little-endian bytes of `value`.
  template <typename T>
  std::string Patched(size_t offset, T value) const {
    std::string bytes = original_;
    std::memcpy(&bytes[offset], &value, sizeof(T));
    return bytes;
  }
  // Byte offsets within the first image record (after the uint64 count).
  static constexpr size_t kFirstImage = 8;
  static constexpr size_t kQw = kFirstImage + 4;
  static constexpr size_t kCameraId = kQw + 7 * 8;

  test::TempDir dir_{"io_corrupt"};
  std::string cameras_;
  std::string original_;
  std::string points3D_;
};

TEST_F(CorruptedImagesBin, EveryTruncationThrowsNamingTheFile) {
  ASSERT_GT(original_.size(), 1000u);
  for (size_t size = 0; size < original_.size(); ++size) {
    SCOPED_TRACE(size);
    ExpectReadError([&] { ReadWith(original_.substr(0, size)); }, {"images.bin"});
  }
  // The last record (image 1, "frames/img_1.png", 68 points2D) cut inside tx.
  const size_t last_record = original_.size() - (4 + 7 * 8 + 4 + 17 + 8 + 68 * 24);
  ASSERT_EQ(original_[last_record], 1);
  const size_t tx = last_record + 4 + 4 * 8;
  ExpectReadError([&] { ReadFromDisk(original_.substr(0, tx + 3)); },
                  {"images.bin", "image 1 (record 5 of 5)", "truncated", "translation", "3 remain",
                   "byte offset " + std::to_string(tx)});
  // A count that fits the bytes left but leaves a record cut short.
  ExpectReadError([&] { ReadWith(Patched<uint64_t>(0, 6)); },
                  {"images.bin", "record 6 of 6", "truncated"});
}

TEST_F(CorruptedImagesBin, EveryTruncationOfTheOtherFilesThrowsNamingTheFile) {
  for (size_t size = 0; size < cameras_.size(); ++size) {
    ExpectReadError([&] { ReadAll(cameras_.substr(0, size), original_, points3D_); },
                    {"cameras.bin"});
  }
  for (size_t size = 0; size < points3D_.size(); ++size) {
    ExpectReadError([&] { ReadAll(cameras_, original_, points3D_.substr(0, size)); },
                    {"points3D.bin"});
  }
}

TEST_F(CorruptedImagesBin, TrailingBytesThrow) {
  ExpectReadError([&] { ReadWith(original_ + "x"); }, {"images.bin", "1 unexpected bytes"});
}

TEST_F(CorruptedImagesBin, HugeCountsThrowBeforeAllocating) {
  ExpectReadError([&] { ReadWith(Patched<uint64_t>(0, uint64_t{1} << 60)); },
                  {"images.bin", "number of images", "exceed"});
  // The first image has 40 points2D; its count follows the 15-byte name.
  const size_t num_points2D_offset = kCameraId + 4 + std::string("frames/img_10.png").size() + 1;
  ASSERT_EQ(original_[num_points2D_offset], 40);
  ExpectReadError([&] { ReadWith(Patched<uint64_t>(num_points2D_offset, ~uint64_t{0})); },
                  {"images.bin", "image 10", "number of points2D", "exceed"});
}

TEST_F(CorruptedImagesBin, MissingCameraThrows) {
  ExpectReadError([&] { ReadFromDisk(Patched<uint32_t>(kCameraId, 99)); },
                  {"images.bin", "image 10", "refers to camera 99", "cameras.bin lacks"});
}

TEST_F(CorruptedImagesBin, BadQuaternionsThrow) {
  ExpectReadError([&] { ReadWith(Patched<double>(kQw, std::nan(""))); },
                  {"images.bin", "image 10", "not finite"});
  double qw = 0.0;
  std::memcpy(&qw, &original_[kQw], sizeof(double));
  // +0.01 moves the norm by more than 5e-5 whatever qw is (1e-6 is allowed).
  ExpectReadError([&] { ReadWith(Patched<double>(kQw, qw + 0.01)); },
                  {"images.bin", "image 10", "not a unit quaternion", "norm"});
  // Within the 1e-6 tolerance the file is accepted.
  ReadWith(Patched<double>(kQw, qw + 1e-8));
}

TEST_F(CorruptedImagesBin, DuplicateIdThrows) {
  // Give the second image (id 2) the first one's id (10).
  const size_t second = original_.find(std::string("\x02\0\0\0", 4), kFirstImage + 100);
  ASSERT_NE(second, std::string::npos);
  ExpectReadError([&] { ReadWith(Patched<uint32_t>(second, 10)); },
                  {"images.bin", "image 10 (record 2 of 5)", "duplicate image id"});
}

TEST_F(CorruptedImagesBin, MissingPoint3DThrows) {
  const size_t first_point3D_id = kCameraId + 4 + 18 + 8 + 16;
  ExpectReadError([&] { ReadWith(Patched<uint64_t>(first_point3D_id, 123456)); },
                  {"images.bin", "image 10 point2D 0 refers to point3D 123456", "points3D.bin"});
}

TEST_F(CorruptedImagesBin, RandomByteCorruptionNeverCrashes) {
  std::mt19937 rng(kSeed);
  std::uniform_int_distribution<size_t> position(0, original_.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  int num_errors = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    std::string bytes = original_;
    for (int k = 0; k < 1 + trial % 4; ++k) bytes[position(rng)] = static_cast<char>(byte(rng));
    try {
      ReadWith(bytes);  // Corrupting a coordinate may leave a valid file.
    } catch (const Error& error) {
      ++num_errors;
      EXPECT_NE(std::string(error.what()).find(".bin"), std::string::npos) << error.what();
    }
  }
  // Most bytes are coordinates, but ids, counts and names also get hit.
  EXPECT_GT(num_errors, 50);
  // The same for points3D.bin, whose ids, counts and tracks are cross-checked.
  std::uniform_int_distribution<size_t> point_position(0, points3D_.size() - 1);
  for (int trial = 0; trial < 1000; ++trial) {
    std::string bytes = points3D_;
    for (int k = 0; k < 1 + trial % 4; ++k) {
      bytes[point_position(rng)] = static_cast<char>(byte(rng));
    }
    try {
      ReadAll(cameras_, original_, bytes);
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(".bin"), std::string::npos) << error.what();
    }
  }
}

TEST(ReconstructionIoErrors, CamerasBinUnknownModelThrows) {
  test::TempDir dir("io_camera");
  WriteReconstructionBinary(MakeSyntheticReconstruction(kSeed), dir.path());
  std::string bytes = ReadFileContents(dir / "cameras.bin");
  const int32_t model_id = 99;
  std::memcpy(&bytes[8 + 4], &model_id, sizeof(model_id));
  WriteBytes(dir / "cameras.bin", bytes);
  ExpectReadError([&] { ReadReconstructionBinary(dir.path()); },
                  {"cameras.bin", "camera 3 (record 1 of 3)", "99"});
}

TEST(ReconstructionIoErrors, Points3DBinBadTrackThrows) {
  test::TempDir dir("io_track");
  Reconstruction reconstruction = MakeSyntheticReconstruction(kSeed);
  Point3D& point3D = reconstruction.GetPoint3D(7);
  point3D.track.push_back({42, 0});  // no image 42
  WriteReconstructionBinary(reconstruction, dir.path());
  ExpectReadError([&] { ReadReconstructionBinary(dir.path()); },
                  {"points3D.bin", "point3D 7 track refers to image 42", "images.bin"});
  point3D.track.back() = {10, 1000};  // image 10 has 40 points2D
  WriteReconstructionBinary(reconstruction, dir.path());
  ExpectReadError([&] { ReadReconstructionBinary(dir.path()); },
                  {"points3D.bin", "point3D 7", "image 10 point2D 1000", "only 40"});
}

// Writes the synthetic model as text, replaces `from` by `to` in `file` and
// expects reading to fail with all `fragments` in the message.
void ExpectTextEditError(const std::string& file, const std::string& from, const std::string& to,
                         const std::vector<std::string>& fragments) {
  SCOPED_TRACE(file + ": " + from + " -> " + to);
  test::TempDir dir("io_text_error");
  WriteReconstructionText(MakeSyntheticReconstruction(kSeed), dir.path());
  std::string text = ReadFileContents(dir / file);
  const size_t position = text.find(from);
  ASSERT_NE(position, std::string::npos);
  text.replace(position, from.size(), to);
  WriteBytes(dir / file, text);
  ExpectReadError([&] { ReadReconstructionText(dir.path()); }, fragments);
}

TEST(ReconstructionIoErrors, MalformedTextThrowsNamingFileLineAndRecord) {
  ExpectTextEditError("cameras.txt", "3 SIMPLE_RADIAL", "3 FANCY_MODEL",
                      {"cameras.txt:4", "camera 3", "FANCY_MODEL"});
  ExpectTextEditError("cameras.txt", "\n1 PINHOLE 641 480 ", "\n1 PINHOLE 641 480 7 ",
                      {"cameras.txt:5", "camera 1", "takes 4 parameters", "got 5"});
  ExpectTextEditError("cameras.txt", "\n8 OPENCV 648", "\n8 OPENCV 64x8",
                      {"cameras.txt:6", "camera 8", "WIDTH '64x8' is not an integer"});
  ExpectTextEditError("images.txt", "\n10 ", "\n10 abc ",
                      {"images.txt:5", "image 10", "QW 'abc' is not a number"});
  ExpectTextEditError("images.txt", "\n2 ", "\n2 2 ",
                      {"images.txt", "image 2", "not a unit quaternion"});
  ExpectTextEditError("images.txt", "frames/img_10.png", "", {"images.txt:5", "expected IMAGE_ID"});
  ExpectTextEditError("images.txt", " 3 frames/img_10.png", " 4 frames/img_10.png",
                      {"images.txt:5", "image 10", "refers to camera 4"});
  ExpectTextEditError("points3D.txt", "\n7 ", "\n7 x",
                      {"points3D.txt:62", "point3D 7", "X 'x0.33333333333333331' is not"});
  ExpectTextEditError("points3D.txt", "\n1 ", "\n7 ",
                      {"points3D.txt", "point3D 7", "duplicate point3D id"});
}

TEST(ReconstructionIoErrors, TextImageWithoutPointsLineThrows) {
  test::TempDir dir("io_text_end");
  WriteReconstructionText(MakeSyntheticReconstruction(kSeed), dir.path());
  std::string text = ReadFileContents(dir / "images.txt");
  text.erase(text.rfind('\n', text.size() - 2));  // drop the last points2D line
  WriteBytes(dir / "images.txt", text);
  ExpectReadError([&] { ReadReconstructionText(dir.path()); },
                  {"images.txt", "image 1", "ends before the image's points2D line"});
}

// Real COLMAP reads our files, and what it writes back we reproduce byte for
// byte after reading (COLMAP reorders records, so compare with its own output).
TEST(ReconstructionIo, ColmapReadsOurFilesAndWeReproduceItsOutput) {
  test::TempDir dir("io_colmap");
  for (const char* sub : {"ours", "colmap_bin", "colmap_txt", "again"}) {
    fs::create_directories(dir / sub);
  }
  Reconstruction original = MakeSyntheticReconstruction(kSeed);
  WriteReconstructionBinary(original, dir / "ours");
  for (const auto& [sub, type] :
       {std::pair<const char*, const char*>{"colmap_bin", "BIN"}, {"colmap_txt", "TXT"}}) {
    const test::CommandResult result = test::RunColmap(
        "model_converter --input_path " + test::ShellQuote((dir / "ours").string()) +
        " --output_path " + test::ShellQuote((dir / sub).string()) + " --output_type " + type);
    ASSERT_EQ(result.exit_code, 0) << result.output;
  }
  const Reconstruction from_colmap = ReadReconstructionBinary(dir / "colmap_bin");
  WriteReconstructionBinary(from_colmap, dir / "again");
  WriteReconstructionText(from_colmap, dir / "again");
  for (const char* name : {"cameras.bin", "images.bin", "points3D.bin"}) {
    EXPECT_TRUE(test::FilesIdentical(dir / "colmap_bin" / name, dir / "again" / name)) << name;
  }
  // COLMAP's text and binary outputs each iterate its hash maps in their own
  // order; its text output read by us must be reproduced exactly too.
  const Reconstruction from_colmap_text = ReadReconstructionText(dir / "colmap_txt");
  fs::create_directories(dir / "again_txt");
  WriteReconstructionText(from_colmap_text, dir / "again_txt");
  for (const char* name : {"cameras.txt", "images.txt", "points3D.txt"}) {
    EXPECT_TRUE(test::FilesIdentical(dir / "colmap_txt" / name, dir / "again_txt" / name)) << name;
  }
  EXPECT_EQ(from_colmap_text.NumPoints3D(), original.NumPoints3D());
  EXPECT_EQ(from_colmap.NumObservations(), original.NumObservations());
}

}  // namespace
}  // namespace anchorloc
