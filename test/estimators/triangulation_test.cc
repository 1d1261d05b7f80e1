#include "estimators/triangulation.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "estimators/track_builder.h"
#include "util/error.h"

namespace anchorloc {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Noise-free recovery tolerance in scene units (points are ~5-15 units away).
constexpr double kNoiseFreeTolerance = 1e-9;

Camera MakePinholeCamera(double focal_length = 800.0) {
  Camera camera;
  camera.camera_id = 1;
  camera.model_id = CameraModelId::kPinhole;
  camera.width = 1280;
  camera.height = 720;
  camera.params = {focal_length, focal_length, 640.0, 360.0};
  return camera;
}

Camera MakeSimpleRadialCamera() {
  Camera camera;
  camera.camera_id = 2;
  camera.model_id = CameraModelId::kSimpleRadial;
  camera.width = 1280;
  camera.height = 720;
  camera.params = {900.0, 640.0, 360.0, 0.05};
  return camera;
}

// A camera at `center` looking at the origin-ish scene along +z with a small
// random rotation.
Rigid3d MakePose(const Eigen::Vector3d& center, std::mt19937* rng) {
  std::uniform_real_distribution<double> angle(-0.1, 0.1);
  const Eigen::Quaterniond rotation = Eigen::AngleAxisd(angle(*rng), Eigen::Vector3d::UnitX()) *
                                      Eigen::AngleAxisd(angle(*rng), Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(angle(*rng), Eigen::Vector3d::UnitZ());
  return Rigid3d(rotation, rotation * -center);
}

std::vector<Rigid3d> MakePoses(int num_views, std::mt19937* rng) {
  std::vector<Rigid3d> poses;
  for (int i = 0; i < num_views; ++i) {
    poses.push_back(MakePose(Eigen::Vector3d(1.5 * i - 2.0, 0.3 * i, -0.2 * i), rng));
  }
  return poses;
}

Eigen::Vector3d RandomPoint(std::mt19937* rng) {
  std::uniform_real_distribution<double> lateral(-2.0, 2.0);
  std::uniform_real_distribution<double> depth(5.0, 15.0);
  return Eigen::Vector3d(lateral(*rng), lateral(*rng), depth(*rng));
}

Eigen::Vector2d Normalized(const Rigid3d& cam_from_world, const Eigen::Vector3d& point3D) {
  return (cam_from_world * point3D).hnormalized();
}

std::vector<TriangulationObservation> Observe(const std::vector<Rigid3d>& poses,
                                              const Camera& camera,
                                              const Eigen::Vector3d& point3D) {
  std::vector<TriangulationObservation> observations;
  for (const Rigid3d& pose : poses) {
    TriangulationObservation observation;
    observation.cam_from_world = pose;
    observation.camera = &camera;
    observation.point2D = camera.ImgFromCam(pose * point3D);
    observations.push_back(observation);
  }
  return observations;
}

TEST(TriangulationTest, TwoViewDLTRecoversNoiseFreePoints) {
  std::mt19937 rng(11);
  const std::vector<Rigid3d> poses = MakePoses(2, &rng);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d point3D = RandomPoint(&rng);
    const std::optional<Eigen::Vector3d> estimate =
        TriangulateTwoViewDLT(poses[0].ToMatrix(), poses[1].ToMatrix(),
                              Normalized(poses[0], point3D), Normalized(poses[1], point3D));
    ASSERT_TRUE(estimate.has_value());
    EXPECT_LT((*estimate - point3D).norm(), kNoiseFreeTolerance) << trial;
  }
}

TEST(TriangulationTest, MultiViewDLTRecoversNoiseFreePoints) {
  std::mt19937 rng(12);
  const std::vector<Rigid3d> poses = MakePoses(5, &rng);
  std::vector<Matrix3x4d> matrices;
  for (const Rigid3d& pose : poses) matrices.push_back(pose.ToMatrix());
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d point3D = RandomPoint(&rng);
    std::vector<Eigen::Vector2d> points;
    for (const Rigid3d& pose : poses) points.push_back(Normalized(pose, point3D));
    const std::optional<Eigen::Vector3d> estimate = TriangulateMultiViewDLT(matrices, points);
    ASSERT_TRUE(estimate.has_value());
    EXPECT_LT((*estimate - point3D).norm(), kNoiseFreeTolerance) << trial;
  }
}

TEST(TriangulationTest, MultiViewDLTRejectsBadInput) {
  const Matrix3x4d identity = Rigid3d().ToMatrix();
  EXPECT_FALSE(TriangulateMultiViewDLT({identity}, {Eigen::Vector2d::Zero()}));
  EXPECT_FALSE(TriangulateMultiViewDLT({identity, identity}, {Eigen::Vector2d::Zero()}));
}

TEST(TriangulationTest, ParallelRaysHaveNoTriangulation) {
  // Two cameras 1 unit apart along x, both seeing the ray straight ahead:
  // the rays meet only at infinity.
  const Rigid3d cam1;
  const Rigid3d cam2(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1, 0, 0));
  const Eigen::Vector2d ahead(0.1, -0.2);
  EXPECT_FALSE(TriangulateTwoViewDLT(cam1.ToMatrix(), cam2.ToMatrix(), ahead, ahead));
  EXPECT_FALSE(TriangulateMultiViewDLT({cam1.ToMatrix(), cam2.ToMatrix()}, {ahead, ahead}));
}

TEST(TriangulationTest, RefinementConvergesFromPerturbedStart) {
  std::mt19937 rng(13);
  const std::vector<Rigid3d> poses = MakePoses(4, &rng);
  std::vector<Matrix3x4d> matrices;
  for (const Rigid3d& pose : poses) matrices.push_back(pose.ToMatrix());
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d point3D = RandomPoint(&rng);
    std::vector<Eigen::Vector2d> points;
    for (const Rigid3d& pose : poses) points.push_back(Normalized(pose, point3D));
    const Eigen::Vector3d start = point3D + Eigen::Vector3d(0.2, -0.1, 0.3);
    const Eigen::Vector3d refined =
        RefineTriangulatedPoint(matrices, points, std::vector<double>(4, 800.0), start, 20);
    EXPECT_LT((refined - point3D).norm(), kNoiseFreeTolerance) << trial;
  }
}

TEST(TriangulationTest, RefinementLowersNoisyCostBelowDLT) {
  // With 1 px noise, the refined point minimizes the pixel error, so its
  // cost is never above the algebraic DLT solution's.
  std::mt19937 rng(14);
  std::normal_distribution<double> noise(0.0, 1.0 / 800.0);
  const std::vector<Rigid3d> poses = MakePoses(4, &rng);
  std::vector<Matrix3x4d> matrices;
  for (const Rigid3d& pose : poses) matrices.push_back(pose.ToMatrix());
  auto cost = [&](const std::vector<Eigen::Vector2d>& points, const Eigen::Vector3d& x) {
    double sum = 0.0;
    for (size_t i = 0; i < poses.size(); ++i) {
      sum += (Normalized(poses[i], x) - points[i]).squaredNorm();
    }
    return sum;
  };
  int num_strictly_better = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d point3D = RandomPoint(&rng);
    std::vector<Eigen::Vector2d> points;
    for (const Rigid3d& pose : poses) {
      points.push_back(Normalized(pose, point3D) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    const Eigen::Vector3d dlt = *TriangulateMultiViewDLT(matrices, points);
    const Eigen::Vector3d refined = RefineTriangulatedPoint(matrices, points, {}, dlt, 20);
    EXPECT_LE(cost(points, refined), cost(points, dlt)) << trial;
    if (cost(points, refined) < cost(points, dlt) * (1.0 - 1e-9)) {
      ++num_strictly_better;
    }
  }
  EXPECT_GT(num_strictly_better, 0);
}

TEST(TriangulationTest, RefinementThrowsOnSizeMismatch) {
  EXPECT_THROW(RefineTriangulatedPoint({Rigid3d().ToMatrix()}, {}, {}, Eigen::Vector3d(0, 0, 1), 5),
               Error);
}

TEST(TriangulationTest, AngleOfKnownGeometry) {
  const Eigen::Vector3d center1(0, 0, 0);
  const Eigen::Vector3d center2(1, 0, 0);
  // Right angle at the point (0.5, 0, 0.5).
  EXPECT_NEAR(CalculateTriangulationAngle(center1, center2, Eigen::Vector3d(0.5, 0, 0.5)), kPi / 2,
              1e-12);
  // 45 degrees at (0, 0, 1).
  EXPECT_NEAR(CalculateTriangulationAngle(center1, center2, Eigen::Vector3d(0, 0, 1)), kPi / 4,
              1e-12);
  // An obtuse angle of 135 degrees folds to 45 degrees.
  EXPECT_NEAR(CalculateTriangulationAngle(center1, center2,
                                          Eigen::Vector3d(0.5, 0, 0.5 * std::tan(kPi / 8))),
              kPi / 4, 1e-12);
  EXPECT_EQ(CalculateTriangulationAngle(center1, center2, center1), 0.0);
}

TEST(TriangulationTest, PositiveDepth) {
  const Matrix3x4d identity = Rigid3d().ToMatrix();
  EXPECT_TRUE(HasPositiveDepth(identity, Eigen::Vector3d(0, 0, 1)));
  EXPECT_FALSE(HasPositiveDepth(identity, Eigen::Vector3d(0, 0, -1)));
  EXPECT_FALSE(HasPositiveDepth(identity, Eigen::Vector3d(1, 0, 0)));
}

TEST(TriangulationTest, TriangulatePointAcceptsGoodViews) {
  std::mt19937 rng(15);
  const Camera camera = MakePinholeCamera();
  const std::vector<Rigid3d> poses = MakePoses(3, &rng);
  const TriangulationOptions options;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d point3D = RandomPoint(&rng);
    const std::optional<Eigen::Vector3d> estimate =
        TriangulatePoint(Observe(poses, camera, point3D), options);
    ASSERT_TRUE(estimate.has_value()) << trial;
    EXPECT_LT((*estimate - point3D).norm(), kNoiseFreeTolerance) << trial;
  }
}

TEST(TriangulationTest, TriangulatePointUsesTheCameraModel) {
  // Distorted pixels: the normalized points come from the model's iterative
  // undistortion, so recovery is limited by its convergence (tolerance 1e-8).
  std::mt19937 rng(16);
  const Camera camera = MakeSimpleRadialCamera();
  const std::vector<Rigid3d> poses = MakePoses(3, &rng);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d point3D = RandomPoint(&rng);
    const std::vector<TriangulationObservation> observations = Observe(poses, camera, point3D);
    const std::optional<Eigen::Vector3d> estimate =
        TriangulatePoint(observations, TriangulationOptions());
    ASSERT_TRUE(estimate.has_value()) << trial;
    EXPECT_LT((*estimate - point3D).norm(), 1e-8) << trial;
    for (const TriangulationObservation& observation : observations) {
      EXPECT_LT(CalculateReprojectionError(observation.cam_from_world, camera, observation.point2D,
                                           *estimate),
                1e-6);
    }
  }
}

TEST(TriangulationTest, TriangulatePointRejectsSmallAngle) {
  // Centers 1 cm apart, point 10 units away: about 0.057 degrees.
  const Camera camera = MakePinholeCamera();
  const std::vector<Rigid3d> poses = {
      Rigid3d(), Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.01, 0, 0))};
  const Eigen::Vector3d point3D(0.3, -0.2, 10.0);
  const double angle_deg = MaxTriangulationAngle(poses, point3D) * 180.0 / kPi;
  ASSERT_NEAR(angle_deg, 0.0573, 1e-3);

  TriangulationOptions options;
  options.min_tri_angle_deg = 0.1;
  EXPECT_FALSE(TriangulatePoint(Observe(poses, camera, point3D), options));
  options.min_tri_angle_deg = 0.05;
  const std::optional<Eigen::Vector3d> estimate =
      TriangulatePoint(Observe(poses, camera, point3D), options);
  ASSERT_TRUE(estimate.has_value());
  // Tiny baseline: depth is ill-conditioned, so allow 1e-6.
  EXPECT_LT((*estimate - point3D).norm(), 1e-6);
}

TEST(TriangulationTest, TriangulatePointRejectsPointBehindCameras) {
  // The point is behind both cameras; its projections are still consistent
  // with it, so only the depth check can reject it.
  const Camera camera = MakePinholeCamera();
  const std::vector<Rigid3d> poses = {
      Rigid3d(), Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1, 0, 0))};
  const Eigen::Vector3d point3D(0.5, 0.2, -6.0);
  std::vector<TriangulationObservation> observations;
  for (const Rigid3d& pose : poses) {
    TriangulationObservation observation;
    observation.cam_from_world = pose;
    observation.camera = &camera;
    const Eigen::Vector2d normalized = Normalized(pose, point3D);
    observation.point2D = camera.ImgFromCam(normalized.homogeneous());
    observations.push_back(observation);
  }
  ASSERT_LT((*TriangulateTwoViewDLT(poses[0].ToMatrix(), poses[1].ToMatrix(),
                                    Normalized(poses[0], point3D), Normalized(poses[1], point3D)) -
             point3D)
                .norm(),
            kNoiseFreeTolerance);
  EXPECT_FALSE(TriangulatePoint(observations, TriangulationOptions()));
}

TEST(TriangulationTest, TriangulatePointRejectsLargeReprojectionError) {
  std::mt19937 rng(17);
  const Camera camera = MakePinholeCamera();
  const std::vector<Rigid3d> poses = MakePoses(3, &rng);
  const Eigen::Vector3d point3D = RandomPoint(&rng);
  std::vector<TriangulationObservation> observations = Observe(poses, camera, point3D);
  ASSERT_TRUE(TriangulatePoint(observations, TriangulationOptions()));
  // A 30 px outlier in one view leaves > 4 px of error somewhere.
  observations[2].point2D += Eigen::Vector2d(30.0, 0.0);
  EXPECT_FALSE(TriangulatePoint(observations, TriangulationOptions()));
  TriangulationOptions loose;
  loose.max_reproj_error_px = 100.0;
  EXPECT_TRUE(TriangulatePoint(observations, loose));
}

TEST(TriangulationTest, TriangulatePointPreconditions) {
  const Camera camera = MakePinholeCamera();
  std::mt19937 rng(18);
  const std::vector<Rigid3d> poses = MakePoses(2, &rng);
  std::vector<TriangulationObservation> observations = Observe(poses, camera, RandomPoint(&rng));
  EXPECT_FALSE(TriangulatePoint({observations[0]}, TriangulationOptions()));
  TriangulationOptions bad;
  bad.max_reproj_error_px = 0.0;
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(TriangulatePoint(observations, bad), Error);
  observations[1].camera = nullptr;
  EXPECT_THROW(TriangulatePoint(observations, TriangulationOptions()), Error);
}

TEST(TriangulationTest, TracksFromMatchesTriangulateInAReconstruction) {
  // Three images see 20 points; keypoint k of every image is point k. Matches
  // (1,2) and (2,3) chain into tracks that TriangulateTrack recovers.
  std::mt19937 rng(19);
  Reconstruction reconstruction;
  reconstruction.AddCamera(MakeSimpleRadialCamera());
  const std::vector<Rigid3d> poses = MakePoses(3, &rng);
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < 20; ++k) points.push_back(RandomPoint(&rng));
  for (image_t image_id = 1; image_id <= 3; ++image_id) {
    Image image;
    image.image_id = image_id;
    image.name = "image" + std::to_string(image_id);
    image.camera_id = 2;
    image.cam_from_world = poses[image_id - 1];
    for (const Eigen::Vector3d& point : points) {
      Point2D point2D;
      point2D.xy = reconstruction.GetCamera(2).ImgFromCam(image.cam_from_world * point);
      image.points2D.push_back(point2D);
    }
    reconstruction.AddImage(image);
  }
  PairwiseMatches matches(20, 2);
  for (int k = 0; k < 20; ++k) matches.row(k) << k, k;
  TrackBuilder builder;
  builder.AddMatches(1, 2, matches);
  builder.AddMatches(2, 3, matches);
  const auto tracks = builder.Build(TrackBuilderOptions());
  ASSERT_EQ(tracks.size(), 20u);
  for (const auto& track : tracks) {
    ASSERT_EQ(track.size(), 3u);
    const std::optional<Eigen::Vector3d> point =
        TriangulateTrack(reconstruction, track, TriangulationOptions());
    ASSERT_TRUE(point.has_value());
    EXPECT_LT((*point - points[track[0].point2D_idx]).norm(), 1e-8);
  }
  TrackElement bad;
  bad.image_id = 1;
  bad.point2D_idx = 20;
  EXPECT_THROW(TriangulateTrack(reconstruction, {tracks[0][0], bad}, TriangulationOptions()),
               Error);
}

}  // namespace
}  // namespace anchorloc
