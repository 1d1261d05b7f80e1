#include "estimators/bundle_adjustment.h"

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "estimators/cost_functions.h"
#include "util/error.h"

namespace anchorloc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kPixelNoise = 0.5;  // sigma per pixel coordinate

// Images 1-5 are the frozen reference (camera 1, SIMPLE_RADIAL), 6-10 the
// queries (camera 2, OPENCV). Points 1-100 are reference points seen by all
// ten images, 101-200 new points seen by the queries and reference images 1
// and 2, 201-220 reference points seen by the reference images only. Every
// observation carries Gaussian pixel noise (kPixelNoise per coordinate).
constexpr image_t kNumReferenceImages = 5;
constexpr image_t kNumQueryImages = 5;
constexpr point3D_t kNumReferencePoints = 100;
constexpr point3D_t kNumNewPoints = 100;
constexpr point3D_t kNumReferenceOnlyPoints = 20;

bool IsReferenceImage(image_t image_id) { return image_id <= kNumReferenceImages; }
bool IsReferencePoint(point3D_t id) {
  return id <= kNumReferencePoints || id > kNumReferencePoints + kNumNewPoints;
}

// Images that observe a point, by the rules above.
std::vector<image_t> ObservingImages(point3D_t point3D_id) {
  std::vector<image_t> images;
  const image_t num_images = kNumReferenceImages + kNumQueryImages;
  for (image_t image_id = 1; image_id <= num_images; ++image_id) {
    const bool reference = IsReferenceImage(image_id);
    if (point3D_id <= kNumReferencePoints ||
        (point3D_id <= kNumReferencePoints + kNumNewPoints &&
         (!reference || image_id <= 2)) ||
        (point3D_id > kNumReferencePoints + kNumNewPoints && reference)) {
      images.push_back(image_id);
    }
  }
  return images;
}

// A camera on a circle of radius 8 around the origin at `azimuth`, looking at
// the origin.
Rigid3d LookAtOrigin(double azimuth, double height) {
  const Eigen::Vector3d center(8.0 * std::sin(azimuth), height, -8.0 * std::cos(azimuth));
  const Eigen::Vector3d z = (-center).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  const Eigen::Quaterniond rotation(world_from_cam.transpose());
  return Rigid3d(rotation, rotation * -center);
}

Reconstruction MakeTruth(std::mt19937* rng) {
  Reconstruction reconstruction;
  Camera reference_camera;
  reference_camera.camera_id = 1;
  reference_camera.model_id = CameraModelId::kSimpleRadial;
  reference_camera.width = 1024;
  reference_camera.height = 768;
  reference_camera.params = {800.0, 512.0, 384.0, -0.02};
  reconstruction.AddCamera(reference_camera);
  Camera query_camera;
  query_camera.camera_id = 2;
  query_camera.model_id = CameraModelId::kOpenCV;
  query_camera.width = 1024;
  query_camera.height = 768;
  query_camera.params = {820.0, 815.0, 515.0, 380.0, 0.01, -0.005, 0.0005, -0.0003};
  reconstruction.AddCamera(query_camera);

  std::uniform_real_distribution<double> box(-2.0, 2.0);
  std::vector<Eigen::Vector3d> points;
  const point3D_t num_points = kNumReferencePoints + kNumNewPoints + kNumReferenceOnlyPoints;
  for (point3D_t i = 0; i < num_points; ++i) {
    points.emplace_back(box(*rng), box(*rng), 0.5 * box(*rng));
  }

  std::normal_distribution<double> noise(0.0, kPixelNoise);
  const image_t num_images = kNumReferenceImages + kNumQueryImages;
  std::vector<Image> images(num_images);
  for (image_t image_id = 1; image_id <= num_images; ++image_id) {
    Image& image = images[image_id - 1];
    image.image_id = image_id;
    image.name = "image" + std::to_string(image_id);
    image.camera_id = IsReferenceImage(image_id) ? 1 : 2;
    const double azimuth = (static_cast<double>(image_id) - 5.5) * 8.0 * kPi / 180.0;
    image.cam_from_world = LookAtOrigin(azimuth, 0.3 * std::cos(image_id * 1.0));
  }
  std::vector<Point3D> points3D(num_points);
  for (point3D_t point3D_id = 1; point3D_id <= num_points; ++point3D_id) {
    Point3D& point3D = points3D[point3D_id - 1];
    point3D.xyz = points[point3D_id - 1];
    for (const image_t image_id : ObservingImages(point3D_id)) {
      Image& image = images[image_id - 1];
      const Camera& camera = reconstruction.GetCamera(image.camera_id);
      Point2D point2D;
      point2D.xy = camera.ImgFromCam(image.cam_from_world * point3D.xyz) +
                   Eigen::Vector2d(noise(*rng), noise(*rng));
      point2D.point3D_id = point3D_id;
      TrackElement element;
      element.image_id = image_id;
      element.point2D_idx = static_cast<point2D_t>(image.points2D.size());
      image.points2D.push_back(point2D);
      point3D.track.push_back(element);
    }
  }
  for (Image& image : images) reconstruction.AddImage(std::move(image));
  for (point3D_t point3D_id = 1; point3D_id <= num_points; ++point3D_id) {
    reconstruction.AddPoint3DWithId(point3D_id, std::move(points3D[point3D_id - 1]));
  }
  reconstruction.CheckConsistency("synthetic");
  return reconstruction;
}

// Perturbs the query poses (1 degree, 0.1 units per axis) and the new points
// (0.05 units per axis); everything else stays bit-identical to `truth`.
Reconstruction Perturb(const Reconstruction& truth, std::mt19937* rng) {
  Reconstruction perturbed = truth;
  std::normal_distribution<double> unit(0.0, 1.0);
  for (const image_t image_id : perturbed.ImageIds()) {
    if (IsReferenceImage(image_id)) continue;
    Rigid3d& pose = perturbed.GetImage(image_id).cam_from_world;
    const Eigen::Vector3d axis =
        Eigen::Vector3d(unit(*rng), unit(*rng), unit(*rng)).normalized();
    pose.rotation = Eigen::AngleAxisd(kPi / 180.0, axis) * pose.rotation;
    pose.translation += 0.1 * Eigen::Vector3d(unit(*rng), unit(*rng), unit(*rng));
  }
  for (const point3D_t point3D_id : perturbed.Point3DIds()) {
    if (IsReferencePoint(point3D_id)) continue;
    perturbed.GetPoint3D(point3D_id).xyz +=
        0.05 * Eigen::Vector3d(unit(*rng), unit(*rng), unit(*rng));
  }
  return perturbed;
}

template <typename T>
bool BitIdentical(const T* a, const T* b, size_t count) {
  return std::memcmp(a, b, count * sizeof(T)) == 0;
}

bool PoseBitIdentical(const Rigid3d& a, const Rigid3d& b) {
  return BitIdentical(a.rotation.coeffs().data(), b.rotation.coeffs().data(), 4) &&
         BitIdentical(a.translation.data(), b.translation.data(), 3);
}

// RMS (sqrt of mean squared residual norm, pixels) of the observations that
// involve a query image or a new point, evaluated on `reconstruction`.
double FreePartRms(const Reconstruction& reconstruction) {
  double sum = 0.0;
  size_t count = 0;
  for (const image_t image_id : reconstruction.ImageIds()) {
    const Image& image = reconstruction.GetImage(image_id);
    const Camera& camera = reconstruction.GetCamera(image.camera_id);
    for (const Point2D& point2D : image.points2D) {
      if (IsReferenceImage(image_id) && IsReferencePoint(point2D.point3D_id)) continue;
      const Eigen::Vector3d& xyz = reconstruction.GetPoint3D(point2D.point3D_id).xyz;
      sum += (camera.ImgFromCam(image.cam_from_world * xyz) - point2D.xy).squaredNorm();
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

// The key use: reference poses, intrinsics and points constant; query poses
// and new points free.
BundleAdjustmentConfig FrozenReferenceConfig(const Reconstruction& reconstruction) {
  BundleAdjustmentConfig config;
  for (const image_t image_id : reconstruction.ImageIds()) {
    config.AddImage(image_id);
    if (IsReferenceImage(image_id)) config.SetConstantCamPose(image_id);
  }
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    if (IsReferencePoint(point3D_id)) config.SetConstantPoint(point3D_id);
  }
  return config;
}

TEST(BundleAdjustmentTest, FrozenReferenceStaysBitIdentical) {
  std::mt19937 rng(31);
  const Reconstruction truth = MakeTruth(&rng);
  Reconstruction reconstruction = Perturb(truth, &rng);
  const Reconstruction before = reconstruction;

  BundleAdjuster adjuster(BundleAdjustmentOptions(), FrozenReferenceConfig(reconstruction));
  const BundleAdjustmentSummary summary = adjuster.Solve(&reconstruction);
  ASSERT_TRUE(summary.IsUsable()) << summary.BriefReport();
  EXPECT_EQ(summary.termination, BundleAdjustmentSummary::Termination::kConvergence);

  // Parameter blocks by hand: 5 query poses x (rotation, translation) + 100
  // reference points seen by the queries + 100 new points + 2 cameras
  // (camera 1 through reference images 1-2 seeing new points). Constant:
  // the 100 reference points and both cameras. Reference points 201-220 are
  // seen only by constant images with constant intrinsics: not in the problem.
  const ceres::Problem& problem = *adjuster.problem();
  EXPECT_EQ(problem.NumParameterBlocks(), 2 * 5 + 100 + 100 + 2);
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  int num_constant = 0;
  for (double* block : blocks) num_constant += problem.IsParameterBlockConstant(block);
  EXPECT_EQ(num_constant, 100 + 2);
  EXPECT_EQ(summary.num_parameter_blocks, 212u);
  EXPECT_EQ(summary.num_constant_parameter_blocks, 102u);
  // Residual blocks: queries see 200 points each, reference images 1-2 see
  // the 100 new points; reference-on-reference observations are left out.
  EXPECT_EQ(problem.NumResidualBlocks(), 5 * 200 + 2 * 100);
  EXPECT_EQ(summary.num_residuals, 2u * (5 * 200 + 2 * 100));
  EXPECT_EQ(summary.num_variable_poses, 5u);
  EXPECT_EQ(summary.num_variable_points, 100u);
  EXPECT_EQ(summary.num_constant_points, 100u);
  EXPECT_EQ(summary.num_constant_cameras, 2u);
  EXPECT_EQ(summary.num_variable_cameras, 0u);

  for (const image_t image_id : reconstruction.ImageIds()) {
    const Rigid3d& pose = reconstruction.GetImage(image_id).cam_from_world;
    double* rotation = const_cast<double*>(pose.rotation.coeffs().data());
    if (IsReferenceImage(image_id)) {
      EXPECT_TRUE(PoseBitIdentical(pose, before.GetImage(image_id).cam_from_world)) << image_id;
      EXPECT_FALSE(problem.HasParameterBlock(rotation)) << image_id;
    } else {
      ASSERT_TRUE(problem.HasParameterBlock(rotation));
      EXPECT_NE(dynamic_cast<const ceres::EigenQuaternionManifold*>(
                    problem.GetManifold(rotation)), nullptr);
      EXPECT_EQ(problem.ParameterBlockTangentSize(rotation), 3);
    }
  }
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    if (!IsReferencePoint(point3D_id)) continue;
    EXPECT_TRUE(BitIdentical(reconstruction.GetPoint3D(point3D_id).xyz.data(),
                             before.GetPoint3D(point3D_id).xyz.data(), 3)) << point3D_id;
  }
  for (const camera_t camera_id : {1u, 2u}) {
    const std::vector<double>& params = reconstruction.GetCamera(camera_id).params;
    EXPECT_TRUE(BitIdentical(params.data(), before.GetCamera(camera_id).params.data(),
                             params.size())) << camera_id;
  }

  // The free part fits to the noise level. sqrt(E||r||^2) of a 2D residual
  // with sigma per coordinate is sqrt(2) sigma; the fit removes
  // 5*6 + 100*3 = 330 of 2400 degrees of freedom, so expect ~0.93 of that.
  // Tolerance: within [0.8, 1.2] x sqrt(2) sigma, and no worse than the truth.
  const double noise_rms = std::sqrt(2.0) * kPixelNoise;
  EXPECT_GT(summary.initial_rms_error_px, 10.0 * noise_rms);
  EXPECT_LT(summary.final_rms_error_px, 1.2 * noise_rms);
  EXPECT_GT(summary.final_rms_error_px, 0.8 * noise_rms);
  EXPECT_NEAR(FreePartRms(reconstruction), summary.final_rms_error_px, 1e-9);
  EXPECT_LE(summary.final_rms_error_px, FreePartRms(truth) + 1e-9);
  EXPECT_LT(summary.final_cost, summary.initial_cost);

  // The reference fixes the gauge, so query poses return to the truth:
  // 0.5 px noise at f = 800 and depth 8 moves centers by millimetres.
  for (image_t image_id = kNumReferenceImages + 1;
       image_id <= kNumReferenceImages + kNumQueryImages; ++image_id) {
    const Rigid3d& estimate = reconstruction.GetImage(image_id).cam_from_world;
    const Rigid3d& expected = truth.GetImage(image_id).cam_from_world;
    EXPECT_LT((ProjectionCenter(estimate) - ProjectionCenter(expected)).norm(), 0.01)
        << image_id;
    EXPECT_LT(estimate.rotation.angularDistance(expected.rotation), 0.05 * kPi / 180.0)
        << image_id;
    EXPECT_NEAR(estimate.rotation.norm(), 1.0, 1e-12);
  }
}

}  // namespace
}  // namespace anchorloc
