#include "estimators/bundle_adjustment.h"

#include <cmath>
#include <cstring>
#include <iostream>
#include <map>
#include <random>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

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
        (point3D_id <= kNumReferencePoints + kNumNewPoints && (!reference || image_id <= 2)) ||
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

// Perturbs the query poses (1 degree, 0.1 units per axis) and, if asked, the
// new points (0.05 units per axis); everything else stays bit-identical.
Reconstruction Perturb(const Reconstruction& truth, std::mt19937* rng, bool perturb_points = true) {
  Reconstruction perturbed = truth;
  std::normal_distribution<double> unit(0.0, 1.0);
  for (const image_t image_id : perturbed.ImageIds()) {
    if (IsReferenceImage(image_id)) continue;
    Rigid3d& pose = perturbed.GetImage(image_id).cam_from_world;
    const Eigen::Vector3d axis = Eigen::Vector3d(unit(*rng), unit(*rng), unit(*rng)).normalized();
    pose.rotation = Eigen::AngleAxisd(kPi / 180.0, axis) * pose.rotation;
    pose.translation += 0.1 * Eigen::Vector3d(unit(*rng), unit(*rng), unit(*rng));
  }
  for (const point3D_t point3D_id : perturbed.Point3DIds()) {
    if (IsReferencePoint(point3D_id) || !perturb_points) continue;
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

// Largest query camera-center error against the truth, in scene units.
double MaxQueryCenterError(const Reconstruction& estimate, const Reconstruction& truth) {
  double max_error = 0.0;
  for (image_t image_id = kNumReferenceImages + 1;
       image_id <= kNumReferenceImages + kNumQueryImages; ++image_id) {
    max_error = std::max(max_error, (ProjectionCenter(estimate.GetImage(image_id).cam_from_world) -
                                     ProjectionCenter(truth.GetImage(image_id).cam_from_world))
                                        .norm());
  }
  return max_error;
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
  std::cout << summary.BriefReport() << "\n";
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
      EXPECT_NE(dynamic_cast<const ceres::EigenQuaternionManifold*>(problem.GetManifold(rotation)),
                nullptr);
      EXPECT_EQ(problem.ParameterBlockTangentSize(rotation), 3);
    }
  }
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    if (!IsReferencePoint(point3D_id)) continue;
    EXPECT_TRUE(BitIdentical(reconstruction.GetPoint3D(point3D_id).xyz.data(),
                             before.GetPoint3D(point3D_id).xyz.data(), 3))
        << point3D_id;
  }
  for (const camera_t camera_id : {1u, 2u}) {
    const std::vector<double>& params = reconstruction.GetCamera(camera_id).params;
    EXPECT_TRUE(
        BitIdentical(params.data(), before.GetCamera(camera_id).params.data(), params.size()))
        << camera_id;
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

  std::cout << "max query center error " << MaxQueryCenterError(reconstruction, truth) << "\n";
  // The reference fixes the gauge, so query poses return to the truth. The
  // scene is shallow (depth 8 +- 2), so a center is least certain along the
  // optical axis: measured 0.007 units; tolerance 0.02 (0.25% of depth).
  // Rotations within 0.1 deg: measured up to 0.067 deg with clang, whose
  // order of argument evaluation draws another scene than gcc's.
  for (image_t image_id = kNumReferenceImages + 1;
       image_id <= kNumReferenceImages + kNumQueryImages; ++image_id) {
    const Rigid3d& estimate = reconstruction.GetImage(image_id).cam_from_world;
    const Rigid3d& expected = truth.GetImage(image_id).cam_from_world;
    EXPECT_LT((ProjectionCenter(estimate) - ProjectionCenter(expected)).norm(), 0.02) << image_id;
    EXPECT_LT(estimate.rotation.angularDistance(expected.rotation), 0.1 * kPi / 180.0) << image_id;
    EXPECT_NEAR(estimate.rotation.norm(), 1.0, 1e-12);
  }
}

TEST(BundleAdjustmentTest, VariableIntrinsicsRefineOnlySelectedGroups) {
  std::mt19937 rng(32);
  const Reconstruction truth = MakeTruth(&rng);
  Reconstruction reconstruction = Perturb(truth, &rng);
  // Query focal lengths 2% off; principal point and distortion exact.
  std::vector<double>& params = reconstruction.GetCamera(2).params;
  params[0] *= 1.02;
  params[1] *= 1.02;
  const Reconstruction before = reconstruction;

  BundleAdjustmentConfig config = FrozenReferenceConfig(reconstruction);
  config.SetVariableIntrinsics(2);
  BundleAdjustmentOptions options;  // focal + extra refined, principal point fixed
  BundleAdjuster adjuster(options, config);
  const BundleAdjustmentSummary summary = adjuster.Solve(&reconstruction);
  std::cout << summary.BriefReport() << "\n";
  ASSERT_TRUE(summary.IsUsable());

  const ceres::Problem& problem = *adjuster.problem();
  double* query_params = reconstruction.GetCamera(2).params.data();
  // Same blocks as the frozen case; camera 2 is now variable with cx, cy
  // (indices 2, 3 of OPENCV) held by a SubsetManifold: tangent 8 - 2 = 6.
  EXPECT_EQ(problem.NumParameterBlocks(), 212);
  EXPECT_EQ(summary.num_constant_parameter_blocks, 101u);
  EXPECT_FALSE(problem.IsParameterBlockConstant(query_params));
  EXPECT_EQ(problem.ParameterBlockTangentSize(query_params), 6);
  EXPECT_EQ(summary.num_variable_cameras, 1u);
  EXPECT_EQ(summary.num_constant_cameras, 1u);

  const std::vector<double>& refined = reconstruction.GetCamera(2).params;
  EXPECT_TRUE(BitIdentical(&refined[2], &before.GetCamera(2).params[2], 2));
  EXPECT_FALSE(BitIdentical(&refined[4], &before.GetCamera(2).params[4], 4));
  // The 16 px focal error returns to within 3 px (0.4%) of the truth; focal
  // length trades off against depth in this shallow scene (measured 1.4 px).
  EXPECT_NEAR(refined[0], truth.GetCamera(2).params[0], 3.0);
  EXPECT_NEAR(refined[1], truth.GetCamera(2).params[1], 3.0);
  const std::vector<double>& reference = reconstruction.GetCamera(1).params;
  EXPECT_TRUE(BitIdentical(reference.data(), before.GetCamera(1).params.data(), 4));
  std::cout << "focal error " << refined[0] - truth.GetCamera(2).params[0] << " "
            << refined[1] - truth.GetCamera(2).params[1] << " center error "
            << MaxQueryCenterError(reconstruction, truth) << "\n";
  EXPECT_LT(summary.final_rms_error_px, 1.2 * std::sqrt(2.0) * kPixelNoise);
  EXPECT_LE(summary.final_rms_error_px, FreePartRms(truth) + 1e-9);
  // Measured 0.015 units with the focal lengths free; tolerance 0.04.
  EXPECT_LT(MaxQueryCenterError(reconstruction, truth), 0.04);
}

TEST(BundleAdjustmentTest, PointsSeenOutsideTheConfigBecomeConstant) {
  // Only the queries are added: every point is also seen by a reference
  // image outside the config, so all points are constant and only the five
  // query poses move (the pose-only case of registration).
  std::mt19937 rng(33);
  const Reconstruction truth = MakeTruth(&rng);
  Reconstruction reconstruction = Perturb(truth, &rng, /*perturb_points=*/false);
  const Reconstruction before = reconstruction;
  BundleAdjustmentConfig config;
  for (image_t image_id = kNumReferenceImages + 1;
       image_id <= kNumReferenceImages + kNumQueryImages; ++image_id) {
    config.AddImage(image_id);
  }
  BundleAdjuster adjuster(BundleAdjustmentOptions(), config);
  const BundleAdjustmentSummary summary = adjuster.Solve(&reconstruction);
  ASSERT_TRUE(summary.IsUsable());
  // 5 x 2 pose blocks + 200 constant points + camera 2 (constant).
  EXPECT_EQ(adjuster.problem()->NumParameterBlocks(), 10 + 200 + 1);
  EXPECT_EQ(summary.num_constant_parameter_blocks, 201u);
  EXPECT_EQ(adjuster.problem()->NumResidualBlocks(), 5 * 200);
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    EXPECT_TRUE(BitIdentical(reconstruction.GetPoint3D(point3D_id).xyz.data(),
                             before.GetPoint3D(point3D_id).xyz.data(), 3))
        << point3D_id;
  }
  for (image_t image_id = 1; image_id <= kNumReferenceImages; ++image_id) {
    EXPECT_TRUE(PoseBitIdentical(reconstruction.GetImage(image_id).cam_from_world,
                                 before.GetImage(image_id).cam_from_world));
  }
  EXPECT_LT(summary.final_rms_error_px, 1.2 * std::sqrt(2.0) * kPixelNoise);
  // Exact points: only pose noise remains (tolerance as in the frozen case).
  EXPECT_LT(MaxQueryCenterError(reconstruction, truth), 0.02);
}

// The query images only, with the new points explicit and variable: their
// observations in reference images 1 and 2 lie outside the config.
BundleAdjustmentConfig QueriesWithExplicitNewPoints() {
  BundleAdjustmentConfig config;
  for (image_t image_id = kNumReferenceImages + 1;
       image_id <= kNumReferenceImages + kNumQueryImages; ++image_id) {
    config.AddImage(image_id);
  }
  for (point3D_t id = kNumReferencePoints + 1; id <= kNumReferencePoints + kNumNewPoints; ++id) {
    config.AddVariablePoint(id);
  }
  return config;
}

TEST(BundleAdjustmentTest, ExplicitVariablePointsUseOutsideObservations) {
  // Queries only, plus the new points as explicit variable points: their
  // observations in reference images 1-2 (outside the config) enter with
  // fixed poses. This is the same problem as the frozen-reference config, so
  // both must reach the same optimum (tolerance 1e-7 units).
  std::mt19937 rng(34);
  const Reconstruction truth = MakeTruth(&rng);
  const Reconstruction start = Perturb(truth, &rng);

  Reconstruction frozen = start;
  const BundleAdjustmentSummary frozen_summary =
      BundleAdjust(BundleAdjustmentOptions(), FrozenReferenceConfig(frozen), &frozen);
  ASSERT_TRUE(frozen_summary.IsUsable());

  Reconstruction explicit_points = start;
  BundleAdjuster adjuster(BundleAdjustmentOptions(), QueriesWithExplicitNewPoints());
  const BundleAdjustmentSummary summary = adjuster.Solve(&explicit_points);
  ASSERT_TRUE(summary.IsUsable());
  EXPECT_EQ(adjuster.problem()->NumParameterBlocks(), 212);
  EXPECT_EQ(summary.num_constant_parameter_blocks, 102u);
  EXPECT_EQ(summary.num_observations, 1200u);
  EXPECT_NEAR(summary.final_rms_error_px, frozen_summary.final_rms_error_px, 1e-9);
  for (const image_t image_id : start.ImageIds()) {
    const Rigid3d& a = explicit_points.GetImage(image_id).cam_from_world;
    const Rigid3d& b = frozen.GetImage(image_id).cam_from_world;
    if (IsReferenceImage(image_id)) {
      EXPECT_TRUE(PoseBitIdentical(a, start.GetImage(image_id).cam_from_world));
    }
    EXPECT_LT((ProjectionCenter(a) - ProjectionCenter(b)).norm(), 1e-7) << image_id;
  }
  for (const point3D_t point3D_id : start.Point3DIds()) {
    EXPECT_LT(
        (explicit_points.GetPoint3D(point3D_id).xyz - frozen.GetPoint3D(point3D_id).xyz).norm(),
        1e-7)
        << point3D_id;
  }
}

TEST(BundleAdjustmentTest, OutsideObservationsPerPointAreCapped) {
  // The queries with the new points explicit, as above: each new point has two
  // observations outside the config (reference images 1 and 2). A cap of k
  // keeps the first min(k, 2) of them in track order; the query poses stay
  // fixed by the 100 constant reference points they all see.
  std::mt19937 rng(36);
  const Reconstruction truth = MakeTruth(&rng);
  const Reconstruction start = Perturb(truth, &rng);
  for (const int cap : {-1, 0, 1, 2, 3}) {
    Reconstruction reconstruction = start;
    BundleAdjustmentOptions options;
    options.max_outside_observations_per_point = cap;
    const BundleAdjustmentSummary summary =
        BundleAdjust(options, QueriesWithExplicitNewPoints(), &reconstruction);
    ASSERT_TRUE(summary.IsUsable()) << cap;
    const size_t num_outside = cap < 0 ? 2 : std::min(cap, 2);
    EXPECT_EQ(summary.num_observations, 500u + kNumNewPoints * (5 + num_outside)) << cap;
    // Fewer constraints on the points, the same gauge: the tolerance of the
    // frozen-reference case (0.02 units) still holds.
    EXPECT_LT(MaxQueryCenterError(reconstruction, truth), 0.02) << cap;
    for (const image_t image_id : start.ImageIds()) {
      if (!IsReferenceImage(image_id)) continue;
      EXPECT_TRUE(PoseBitIdentical(reconstruction.GetImage(image_id).cam_from_world,
                                   start.GetImage(image_id).cam_from_world));
    }
  }
}

TEST(BundleAdjustmentTest, NothingVariableIsNotSolved) {
  std::mt19937 rng(35);
  Reconstruction reconstruction = MakeTruth(&rng);
  const Reconstruction before = reconstruction;
  BundleAdjustmentConfig config;
  for (const image_t image_id : reconstruction.ImageIds()) {
    config.AddImage(image_id);
    config.SetConstantCamPose(image_id);
  }
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    config.SetConstantPoint(point3D_id);
  }
  const BundleAdjustmentSummary summary =
      BundleAdjust(BundleAdjustmentOptions(), config, &reconstruction);
  EXPECT_EQ(summary.termination, BundleAdjustmentSummary::Termination::kNotSolved);
  EXPECT_FALSE(summary.IsUsable());
  EXPECT_EQ(summary.num_residuals, 0u);
  for (const point3D_t point3D_id : reconstruction.Point3DIds()) {
    EXPECT_TRUE(BitIdentical(reconstruction.GetPoint3D(point3D_id).xyz.data(),
                             before.GetPoint3D(point3D_id).xyz.data(), 3));
  }
}

TEST(BundleAdjustmentTest, RobustLossResistsOutliers) {
  // 3% of the query observations moved by 40 px. Squared loss is dragged
  // off (measured 0.093 units); Cauchy with a 1 px scale stays near the
  // outlier-free accuracy (measured 0.011; tolerance 0.02 and 4x better).
  std::mt19937 rng(36);
  Reconstruction truth = MakeTruth(&rng);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int num_outliers = 0;
  for (image_t image_id = kNumReferenceImages + 1;
       image_id <= kNumReferenceImages + kNumQueryImages; ++image_id) {
    for (Point2D& point2D : truth.GetImage(image_id).points2D) {
      if (uniform(rng) < 0.03) {
        point2D.xy += Eigen::Vector2d(40.0, -40.0);
        ++num_outliers;
      }
    }
  }
  ASSERT_GT(num_outliers, 10);
  const Reconstruction start = Perturb(truth, &rng);

  Reconstruction squared = start;
  ASSERT_TRUE(
      BundleAdjust(BundleAdjustmentOptions(), FrozenReferenceConfig(squared), &squared).IsUsable());
  Reconstruction robust = start;
  BundleAdjustmentOptions options;
  options.loss_function_type = BundleAdjustmentOptions::LossFunctionType::kCauchy;
  options.loss_function_scale = 1.0;
  ASSERT_TRUE(BundleAdjust(options, FrozenReferenceConfig(robust), &robust).IsUsable());
  const double squared_error = MaxQueryCenterError(squared, truth);
  const double robust_error = MaxQueryCenterError(robust, truth);
  std::cout << "center error squared " << squared_error << " cauchy " << robust_error << "\n";
  EXPECT_LT(robust_error, 0.02);
  EXPECT_GT(squared_error, 4.0 * robust_error);
}

TEST(BundleAdjustmentTest, VariablePointWeightTradesTheTwoKindsOfObservations) {
  // The reference points (constant) shifted 0.03 units along x, off the
  // poses of the reference images that see the new points too. With the new
  // points' observations weighted 1/100 the query poses follow the shifted
  // points; the more the new points weigh, the further they move from that
  // (largest query centre distance from that at weights 1, 10 and 100:
  // measured 0.0070, 0.0191 and 0.0266 units with gcc, 0.0154, 0.0267 and
  // 0.0340 in the clang sanitizer build, whose random scene differs).
  // Weight 1 is the default to the bit; weights must be positive.
  std::mt19937 rng(38);
  Reconstruction truth = MakeTruth(&rng);
  Reconstruction start = Perturb(truth, &rng);
  for (point3D_t point3D_id = 1; point3D_id <= kNumReferencePoints; ++point3D_id) {
    start.GetPoint3D(point3D_id).xyz += Eigen::Vector3d(0.03, 0.0, 0.0);
  }
  auto adjust = [&](double weight) {
    Reconstruction adjusted = start;
    BundleAdjustmentOptions options;
    options.variable_point_weight = weight;
    EXPECT_TRUE(BundleAdjust(options, FrozenReferenceConfig(adjusted), &adjusted).IsUsable());
    return adjusted;
  };
  const Reconstruction reference_led = adjust(0.01);
  std::vector<double> distances;
  for (const double weight : {1.0, 10.0, 100.0}) {
    distances.push_back(MaxQueryCenterError(adjust(weight), reference_led));
    std::cout << "weight " << weight << ": " << distances.back() << " from weight 0.01\n";
  }
  EXPECT_GT(distances[0], 0.005);
  EXPECT_GT(distances[1], 1.2 * distances[0]);
  EXPECT_GT(distances[2], 1.1 * distances[1]);

  Reconstruction by_default = start;
  ASSERT_TRUE(
      BundleAdjust(BundleAdjustmentOptions(), FrozenReferenceConfig(by_default), &by_default)
          .IsUsable());
  const Reconstruction equal = adjust(1.0);
  for (const image_t image_id : equal.ImageIds()) {
    EXPECT_TRUE(PoseBitIdentical(equal.GetImage(image_id).cam_from_world,
                                 by_default.GetImage(image_id).cam_from_world));
  }
  BundleAdjustmentOptions bad;
  bad.variable_point_weight = 0.0;
  EXPECT_FALSE(bad.Check());
}

TEST(BundleAdjustmentTest, ObservationSigmasWeighTheObservationsByTheirNoise) {
  // A third of the query observations get six times the pixel noise (extra
  // Gaussian noise; the others keep kPixelNoise). Told each observation's
  // sigma, the adjustment discounts the noisy ones and places the queries
  // closer to the truth than unweighted (largest query centre error measured
  // 0.0148 against 0.0404 units; asserted 1.5 times closer). The final cost is
  // half the sum of the whitened squared residuals (1e-9 relative).
  std::mt19937 rng(39);
  Reconstruction truth = MakeTruth(&rng);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> extra(0.0, kPixelNoise * std::sqrt(35.0));
  std::map<std::pair<image_t, point2D_t>, double> sigmas;
  for (image_t image_id = kNumReferenceImages + 1;
       image_id <= kNumReferenceImages + kNumQueryImages; ++image_id) {
    std::vector<Point2D>& points2D = truth.GetImage(image_id).points2D;
    for (point2D_t idx = 0; idx < points2D.size(); ++idx) {
      if (uniform(rng) < 1.0 / 3.0) {
        points2D[idx].xy += Eigen::Vector2d(extra(rng), extra(rng));
        sigmas[{image_id, idx}] = 6.0;
      }
    }
  }
  const BundleAdjustmentConfig::ObservationSigma sigma = [&](image_t image_id, point2D_t idx) {
    const auto it = sigmas.find({image_id, idx});
    return it == sigmas.end() ? 1.0 : it->second;
  };
  const Reconstruction start = Perturb(truth, &rng);
  Reconstruction unweighted = start;
  ASSERT_TRUE(
      BundleAdjust(BundleAdjustmentOptions(), FrozenReferenceConfig(unweighted), &unweighted)
          .IsUsable());
  Reconstruction weighted = start;
  BundleAdjustmentConfig config = FrozenReferenceConfig(weighted);
  config.SetObservationSigma(sigma);
  const BundleAdjustmentSummary summary =
      BundleAdjust(BundleAdjustmentOptions(), config, &weighted);
  ASSERT_TRUE(summary.IsUsable());
  const double unweighted_error = MaxQueryCenterError(unweighted, truth);
  const double weighted_error = MaxQueryCenterError(weighted, truth);
  std::cout << "largest query centre error: unweighted " << unweighted_error << ", weighted "
            << weighted_error << "\n";
  EXPECT_LT(1.5 * weighted_error, unweighted_error);

  double cost = 0.0;
  for (const image_t image_id : weighted.ImageIds()) {
    const Image& image = weighted.GetImage(image_id);
    const Camera& camera = weighted.GetCamera(image.camera_id);
    for (point2D_t idx = 0; idx < image.points2D.size(); ++idx) {
      const Point2D& point2D = image.points2D[idx];
      if (IsReferenceImage(image_id) && IsReferencePoint(point2D.point3D_id)) continue;
      const Eigen::Vector2d residual =
          camera.ImgFromCam(image.cam_from_world * weighted.GetPoint3D(point2D.point3D_id).xyz) -
          point2D.xy;
      cost += 0.5 * residual.squaredNorm() / (sigma(image_id, idx) * sigma(image_id, idx));
    }
  }
  EXPECT_NEAR(summary.final_cost, cost, 1e-9 * cost);
}

TEST(BundleAdjustmentTest, LinearSolversAgree) {
  std::mt19937 rng(37);
  const Reconstruction truth = MakeTruth(&rng);
  const Reconstruction start = Perturb(truth, &rng);
  using Solver = BundleAdjustmentOptions::LinearSolverType;
  std::vector<Reconstruction> results;
  for (const Solver solver : {Solver::kDenseSchur, Solver::kSparseSchur, Solver::kIterativeSchur}) {
    Reconstruction reconstruction = start;
    BundleAdjustmentOptions options;
    options.linear_solver_type = solver;
    ASSERT_TRUE(
        BundleAdjust(options, FrozenReferenceConfig(reconstruction), &reconstruction).IsUsable());
    results.push_back(reconstruction);
  }
  // Same optimum to 1e-6 units (the iterative solver's inexact steps).
  for (size_t i = 1; i < results.size(); ++i) {
    for (const image_t image_id : start.ImageIds()) {
      EXPECT_LT((ProjectionCenter(results[i].GetImage(image_id).cam_from_world) -
                 ProjectionCenter(results[0].GetImage(image_id).cam_from_world))
                    .norm(),
                1e-6)
          << i << " " << image_id;
    }
  }
}

// The solve stops once no pose moves: fewer iterations than running the cost
// change down to 1e-10, and the poses where the full solve puts them.
TEST(BundleAdjustmentTest, PoseChangeToleranceStopsOnceThePosesSettle) {
  std::mt19937 rng(41);
  const Reconstruction truth = MakeTruth(&rng);
  const Reconstruction start = Perturb(truth, &rng);
  // The robust loss makes the last iterations slow, as in registration.
  BundleAdjustmentOptions full_options;
  full_options.loss_function_type = BundleAdjustmentOptions::LossFunctionType::kCauchy;
  Reconstruction full = start;
  const BundleAdjustmentSummary full_summary =
      BundleAdjust(full_options, FrozenReferenceConfig(full), &full);
  BundleAdjustmentOptions options = full_options;
  options.pose_change_tolerance = 1e-5;
  Reconstruction watched = start;
  const BundleAdjustmentSummary watched_summary =
      BundleAdjust(options, FrozenReferenceConfig(watched), &watched);
  ASSERT_TRUE(watched_summary.IsUsable()) << watched_summary.BriefReport();
  EXPECT_EQ(watched_summary.termination, BundleAdjustmentSummary::Termination::kConvergence);
  std::cout << "iterations: " << full_summary.num_iterations << " to a cost change of 1e-10, "
            << watched_summary.num_iterations << " with the poses watched; largest centre "
            << "difference " << MaxQueryCenterError(watched, full) << "\n";
  EXPECT_LT(watched_summary.num_iterations, full_summary.num_iterations);
  // The cameras are 8 units from the points: 2.1e-5 at this seed (26 and 8
  // iterations).
  EXPECT_LT(MaxQueryCenterError(watched, full), 1e-4);
}

TEST(BundleAdjustmentTest, HeldTranslationComponentsStayAndTheRestIsRefined) {
  // Query 6 keeps its perturbed x and z translation; y and its rotation are
  // refined with the rest. Without the hold, x and z move too.
  std::mt19937 rng(43);
  const Reconstruction truth = MakeTruth(&rng);
  const Reconstruction start = Perturb(truth, &rng);
  Reconstruction held = start;
  BundleAdjustmentConfig config = FrozenReferenceConfig(held);
  config.SetConstantCamTranslationComponents(6, {2, 0, 2});
  EXPECT_EQ(config.ConstantCamTranslationComponents(6), (std::vector<int>{0, 2}));
  ASSERT_TRUE(BundleAdjust(BundleAdjustmentOptions(), config, &held).IsUsable());
  const Rigid3d& before = start.GetImage(6).cam_from_world;
  const Rigid3d& after = held.GetImage(6).cam_from_world;
  EXPECT_EQ(after.translation.x(), before.translation.x());
  EXPECT_EQ(after.translation.z(), before.translation.z());
  EXPECT_GT(std::abs(after.translation.y() - before.translation.y()), 1e-3);
  EXPECT_GT(after.rotation.angularDistance(before.rotation), 1e-4);  // radians
  Reconstruction free = start;
  ASSERT_TRUE(
      BundleAdjust(BundleAdjustmentOptions(), FrozenReferenceConfig(free), &free).IsUsable());
  EXPECT_GT(std::abs(free.GetImage(6).cam_from_world.translation.x() - before.translation.x()),
            1e-3);
  // All three held: the translation stays, the rotation is still refined.
  Reconstruction all = start;
  BundleAdjustmentConfig all_config = FrozenReferenceConfig(all);
  all_config.SetConstantCamTranslationComponents(6, {0, 1, 2});
  ASSERT_TRUE(BundleAdjust(BundleAdjustmentOptions(), all_config, &all).IsUsable());
  EXPECT_EQ(all.GetImage(6).cam_from_world.translation, before.translation);
  EXPECT_GT(all.GetImage(6).cam_from_world.rotation.angularDistance(before.rotation), 1e-4);

  EXPECT_THROW(config.SetConstantCamTranslationComponents(6, {3}), Error);
  EXPECT_THROW(config.SetConstantCamTranslationComponents(99, {0}), Error);
  config.RemoveImage(6);
  EXPECT_TRUE(config.ConstantCamTranslationComponents(6).empty());
}

TEST(BundleAdjustmentTest, Preconditions) {
  BundleAdjustmentOptions options;
  EXPECT_TRUE(options.Check());
  options.loss_function_scale = 0.0;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(BundleAdjuster(options, BundleAdjustmentConfig()), Error);
  options = BundleAdjustmentOptions();
  options.max_num_images_sparse_schur = 10;  // below the dense limit of 50
  EXPECT_FALSE(options.Check());

  BundleAdjustmentConfig config;
  EXPECT_THROW(config.SetConstantCamPose(3), Error);
  config.AddImage(3);
  config.SetConstantCamPose(3);
  EXPECT_TRUE(config.HasConstantCamPose(3));
  config.RemoveImage(3);
  EXPECT_FALSE(config.HasConstantCamPose(3));
  EXPECT_TRUE(config.HasConstantIntrinsics(7));
  config.SetVariableIntrinsics(7);
  EXPECT_FALSE(config.HasConstantIntrinsics(7));
  config.AddVariablePoint(5);
  config.SetConstantPoint(5);
  EXPECT_TRUE(config.HasConstantPoint(5));
  EXPECT_FALSE(config.HasVariablePoint(5));

  // A camera whose parameter count does not fit its model.
  std::mt19937 rng(38);
  Reconstruction reconstruction = MakeTruth(&rng);
  reconstruction.GetCamera(2).params.pop_back();
  EXPECT_THROW(BundleAdjust(BundleAdjustmentOptions(), FrozenReferenceConfig(reconstruction),
                            &reconstruction),
               Error);
  // An unknown image id.
  BundleAdjustmentConfig missing;
  missing.AddImage(99);
  EXPECT_THROW(BundleAdjust(BundleAdjustmentOptions(), missing, &reconstruction), Error);
}

}  // namespace
}  // namespace anchorloc
