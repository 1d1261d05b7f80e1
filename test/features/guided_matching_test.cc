#include "features/guided_matching.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "features/matching.h"
#include "features/test_descriptors.h"
#include "util/error.h"

namespace anchorloc {
namespace {

constexpr double kFocalLength = 1000.0;  // pixels
constexpr uint64_t kWidth = 1280;
constexpr uint64_t kHeight = 720;

Camera TestCamera(CameraModelId model_id = CameraModelId::kPinhole) {
  Camera camera = Camera::Create(1, model_id, kFocalLength, kWidth, kHeight);
  if (model_id == CameraModelId::kSimpleRadial) {
    camera.params[3] = -0.08;  // radial distortion k
  }
  return camera;
}

Rigid3d LookingDownZ(const Eigen::Vector3d& center, double yaw) {
  const Eigen::Quaterniond rotation(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()));
  return Rigid3d(rotation, rotation * -center);
}

// World points in front of `cam_from_world`, projecting inside the image.
std::vector<Eigen::Vector3d> PointsInView(const Camera& camera, const Rigid3d& cam_from_world,
                                          int num, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(30.0, kWidth - 30.0);
  std::uniform_real_distribution<double> v(30.0, kHeight - 30.0);
  std::uniform_real_distribution<double> depth(4.0, 12.0);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < num; ++i) {
    const Eigen::Vector2d ray = camera.CamFromImg(Eigen::Vector2d(u(*rng), v(*rng)));
    points.push_back(world_from_cam * (depth(*rng) * ray.homogeneous()));
  }
  return points;
}

// A frame observing `points`: keypoint i is the projection of point i (plus
// up to 0.5 px noise) with a noisy copy of descriptor i; then `num_clutter`
// unrelated keypoints.
struct Frame {
  std::vector<Eigen::Vector2d> keypoints;
  FeatureDescriptors descriptors;
};

Frame ObserveFrame(const Camera& camera, const Rigid3d& cam_from_world,
                   const std::vector<Eigen::Vector3d>& points,
                   const FeatureDescriptors& point_descriptors, int num_clutter,
                   std::mt19937* rng) {
  std::uniform_real_distribution<double> noise(-0.5, 0.5);
  std::uniform_real_distribution<double> u(0.0, kWidth);
  std::uniform_real_distribution<double> v(0.0, kHeight);
  Frame frame;
  const int num = static_cast<int>(points.size());
  frame.descriptors = test::RandomDescriptors(num + num_clutter, rng);
  for (int i = 0; i < num; ++i) {
    frame.keypoints.push_back(camera.ImgFromCam(cam_from_world * points[i]) +
                              Eigen::Vector2d(noise(*rng), noise(*rng)));
    frame.descriptors.row(i) = test::PerturbDescriptor(point_descriptors.row(i), 10, rng);
  }
  for (int i = 0; i < num_clutter; ++i) {
    frame.keypoints.emplace_back(u(*rng), v(*rng));
  }
  return frame;
}

TEST(KeypointGrid, FindsExactlyThePointsWithinTheRadius) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> coordinate(-50.0, 700.0);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 3000; ++i) {
    points.emplace_back(coordinate(rng), coordinate(rng));
  }
  points.emplace_back(1e7, -1e7);  // far outlier: the grid must not explode
  points.emplace_back(std::numeric_limits<double>::quiet_NaN(), 3.0);
  for (const double cell_size : {5.0, 16.0, 100.0}) {
    const KeypointGrid grid(points, cell_size);
    for (int query = 0; query < 200; ++query) {
      const Eigen::Vector2d center(coordinate(rng), coordinate(rng));
      const double radius = 1.0 + query % 40;
      std::vector<point2D_t> found;
      grid.FindWithinRadius(center, radius, &found);
      std::sort(found.begin(), found.end());
      std::vector<point2D_t> expected;
      for (size_t i = 0; i < points.size(); ++i) {
        if ((points[i] - center).squaredNorm() <= radius * radius) {
          expected.push_back(static_cast<point2D_t>(i));
        }
      }
      ASSERT_EQ(found, expected) << "cell " << cell_size << " query " << query;
    }
  }
  std::vector<point2D_t> found;
  KeypointGrid(points, 16.0).FindWithinRadius(Eigen::Vector2d(1e7, -1e7), 0.5, &found);
  EXPECT_EQ(found, std::vector<point2D_t>{3000});
  EXPECT_THROW(KeypointGrid(points, 0.0), Error);
}

TEST(MatchProjectedPoints, RecoversTrueMatchesFromAPerturbedPrior) {
  std::mt19937 rng(2);
  const Camera camera = TestCamera(CameraModelId::kSimpleRadial);
  const Rigid3d cam_from_world = LookingDownZ(Eigen::Vector3d(0.3, -0.2, 0.0), 0.1);
  const std::vector<Eigen::Vector3d> points = PointsInView(camera, cam_from_world, 1500, &rng);
  const FeatureDescriptors point_descriptors = test::RandomDescriptors(1500, &rng);
  const Frame frame = ObserveFrame(camera, cam_from_world, points, point_descriptors, 2500, &rng);
  // Prior off by ~2 cm and 0.2 degrees: a few pixels of projection error.
  const Rigid3d prior = LookingDownZ(Eigen::Vector3d(0.32, -0.21, 0.01), 0.1035);
  GuidedMatchingOptions options;
  options.search_radius = 15.0;
  const std::vector<Point3DMatch> matches = MatchProjectedPoints(
      camera, prior, points, point_descriptors, frame.keypoints, frame.descriptors, options);
  int num_correct = 0;
  for (const Point3DMatch& match : matches) {
    num_correct += match.point_idx == match.point2D_idx;
  }
  EXPECT_EQ(num_correct, static_cast<int>(matches.size()));  // no wrong match
  EXPECT_GE(num_correct, 1450);                              // >= 96.7% found
  EXPECT_TRUE(std::is_sorted(
      matches.begin(), matches.end(),
      [](const Point3DMatch& a, const Point3DMatch& b) { return a.point_idx < b.point_idx; }));
}

// Repeated structure: every point has an identical-descriptor twin keypoint
// far outside the radius. Brute force must reject these ambiguous matches;
// guided matching keeps them. A twin inside the radius is rejected again.
TEST(MatchProjectedPoints, IgnoresIdenticalDecoyOutsideTheRadius) {
  std::mt19937 rng(3);
  const Camera camera = TestCamera();
  const Rigid3d cam_from_world = LookingDownZ(Eigen::Vector3d::Zero(), 0.0);
  const int num = 300;
  const std::vector<Eigen::Vector3d> points = PointsInView(camera, cam_from_world, num, &rng);
  const FeatureDescriptors point_descriptors = test::RandomDescriptors(num, &rng);
  Frame frame = ObserveFrame(camera, cam_from_world, points, point_descriptors, 0, &rng);
  frame.descriptors.conservativeResize(2 * num, Eigen::NoChange);
  for (int i = 0; i < num; ++i) {
    frame.descriptors.row(num + i) = frame.descriptors.row(i);
    const Eigen::Vector2d& keypoint = frame.keypoints[i];
    // 200 px away from the true keypoint, wrapped into the image.
    frame.keypoints.emplace_back(std::fmod(keypoint.x() + 200.0, kWidth), keypoint.y());
  }
  GuidedMatchingOptions options;
  options.search_radius = 10.0;
  const std::vector<Point3DMatch> guided =
      MatchProjectedPoints(camera, cam_from_world, points, point_descriptors, frame.keypoints,
                           frame.descriptors, options);
  int num_true = 0;
  for (const Point3DMatch& match : guided) {
    EXPECT_EQ(match.point2D_idx, match.point_idx);
    ++num_true;
  }
  // Up to a few points whose projection happens to be near another's decoy.
  EXPECT_GE(num_true, num - 10);
  EXPECT_TRUE(MatchDescriptors(point_descriptors, frame.descriptors, {}).empty());

  options.search_radius = 250.0;  // now the decoy is a candidate too
  EXPECT_LT(MatchProjectedPoints(camera, cam_from_world, points, point_descriptors, frame.keypoints,
                                 frame.descriptors, options)
                .size(),
            static_cast<size_t>(num_true) / 4);
}

TEST(MatchProjectedPoints, CrossCheckKeepsOnePointPerKeypoint) {
  std::mt19937 rng(4);
  const Camera camera = TestCamera();
  const Rigid3d cam_from_world;
  // Two points 2 px apart in the image, one keypoint; point 0's descriptor is
  // the keypoint's, point 1's a noisy copy. A third point is behind the camera.
  const std::vector<Eigen::Vector3d> points = {Eigen::Vector3d(0.0, 0.0, 5.0),
                                               Eigen::Vector3d(0.01, 0.0, 5.0),
                                               Eigen::Vector3d(0.0, 0.0, -5.0)};
  FeatureDescriptors point_descriptors = test::RandomDescriptors(3, &rng);
  point_descriptors.row(1) = test::PerturbDescriptor(point_descriptors.row(0), 30, &rng);
  point_descriptors.row(2) = point_descriptors.row(0);
  const std::vector<Eigen::Vector2d> keypoints = {camera.ImgFromCam(points[0])};
  const FeatureDescriptors descriptors = point_descriptors.topRows(1);
  GuidedMatchingOptions options;
  options.cross_check = false;
  const std::vector<Point3DMatch> one_way = MatchProjectedPoints(
      camera, cam_from_world, points, point_descriptors, keypoints, descriptors, options);
  EXPECT_EQ(one_way, (std::vector<Point3DMatch>{{0, 0}, {1, 0}}));
  options.cross_check = true;
  options.max_ratio = 1.0;  // the reverse ratio test would reject both here
  EXPECT_EQ(MatchProjectedPoints(camera, cam_from_world, points, point_descriptors, keypoints,
                                 descriptors, options),
            (std::vector<Point3DMatch>{{0, 0}}));
  EXPECT_THROW(MatchProjectedPoints(camera, cam_from_world, points, descriptors, keypoints,
                                    descriptors, options),
               Error);
}

struct TwoFrames {
  Camera camera = TestCamera(CameraModelId::kSimpleRadial);
  Rigid3d cam1_from_world = LookingDownZ(Eigen::Vector3d(0.0, 0.0, 0.0), 0.0);
  Rigid3d cam2_from_world = LookingDownZ(Eigen::Vector3d(0.6, 0.05, 0.2), -0.08);
  std::vector<Eigen::Vector3d> points;
  Frame frame1;
  Frame frame2;
};

// Points seen by both frames (keypoint i of each frame observes point i).
TwoFrames MakeTwoFrames(int num, int num_clutter, std::mt19937* rng) {
  TwoFrames frames;
  for (const Eigen::Vector3d& point :
       PointsInView(frames.camera, frames.cam1_from_world, 3 * num, rng)) {
    const Eigen::Vector3d in_cam2 = frames.cam2_from_world * point;
    const Eigen::Vector2d pixel = frames.camera.ImgFromCam(in_cam2);
    if (in_cam2.z() > 0 && pixel.x() > 5 && pixel.y() > 5 && pixel.x() < kWidth - 5 &&
        pixel.y() < kHeight - 5 && static_cast<int>(frames.points.size()) < num) {
      frames.points.push_back(point);
    }
  }
  const FeatureDescriptors descriptors = test::RandomDescriptors(num, rng);
  frames.frame1 = ObserveFrame(frames.camera, frames.cam1_from_world, frames.points, descriptors,
                               num_clutter, rng);
  frames.frame2 = ObserveFrame(frames.camera, frames.cam2_from_world, frames.points, descriptors,
                               num_clutter, rng);
  return frames;
}

TEST(EpipolarConstraint, TrueCorrespondencesHaveZeroSampsonError) {
  std::mt19937 rng(5);
  const TwoFrames frames = MakeTwoFrames(200, 0, &rng);
  ASSERT_EQ(frames.points.size(), 200u);
  const EpipolarConstraint constraint(frames.camera, frames.cam1_from_world, frames.camera,
                                      frames.cam2_from_world);
  for (const Eigen::Vector3d& point : frames.points) {
    const Eigen::Vector2d x1 = frames.camera.ImgFromCam(frames.cam1_from_world * point);
    const Eigen::Vector2d x2 = frames.camera.ImgFromCam(frames.cam2_from_world * point);
    // Exact projections through a distorted camera: below 1e-6 px.
    EXPECT_LT(constraint.SquaredError(constraint.Undistort1(x1), constraint.Undistort2(x2)), 1e-12);
  }
  // Coincident centres: the rotation homography takes over, exact too.
  const Rigid3d rotated(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())),
                        Eigen::Vector3d::Zero());
  const EpipolarConstraint rotation_only(frames.camera, frames.cam1_from_world, frames.camera,
                                         rotated);
  EXPECT_FALSE(rotation_only.HasBaseline());
  const Eigen::Vector3d point = frames.points[0];
  EXPECT_LT(rotation_only.SquaredError(
                rotation_only.Undistort1(frames.camera.ImgFromCam(frames.cam1_from_world * point)),
                rotation_only.Undistort2(frames.camera.ImgFromCam(rotated * point))),
            1e-12);
}

TEST(MatchEpipolarGuided, IgnoresIdenticalDecoyOffTheEpipolarLine) {
  std::mt19937 rng(6);
  TwoFrames frames = MakeTwoFrames(400, 600, &rng);
  const int num = static_cast<int>(frames.points.size());
  // Frame 2 gets an identical twin of each true keypoint, 60 px away along y
  // (the baseline is mostly along x, so the twin is far off the line).
  Frame& frame2 = frames.frame2;
  const int num2 = static_cast<int>(frame2.keypoints.size());
  frame2.descriptors.conservativeResize(num2 + num, Eigen::NoChange);
  for (int i = 0; i < num; ++i) {
    frame2.descriptors.row(num2 + i) = frame2.descriptors.row(i);
    const Eigen::Vector2d& keypoint = frame2.keypoints[i];
    frame2.keypoints.emplace_back(
        keypoint.x(), keypoint.y() < kHeight / 2 ? keypoint.y() + 60 : keypoint.y() - 60);
  }
  GuidedMatchingOptions options;
  options.max_epipolar_error = 2.0;
  const std::vector<FeatureMatch> guided = MatchEpipolarGuided(
      frames.camera, frames.cam1_from_world, frames.frame1.keypoints, frames.frame1.descriptors,
      frames.camera, frames.cam2_from_world, frame2.keypoints, frame2.descriptors, options);
  int num_true = 0;
  for (const FeatureMatch& match : guided) {
    EXPECT_EQ(match.point2D_idx1, match.point2D_idx2);
    num_true += match.point2D_idx1 == match.point2D_idx2;
  }
  EXPECT_GE(num_true, num * 95 / 100);
  // Every guided match satisfies the constraint it was guided by.
  EXPECT_EQ(FilterMatchesByEpipolarError(frames.camera, frames.cam1_from_world,
                                         frames.frame1.keypoints, frames.camera,
                                         frames.cam2_from_world, frame2.keypoints, guided, 2.0),
            guided);
  // Unguided, the twins make the true matches ambiguous.
  const std::vector<FeatureMatch> brute_force =
      MatchDescriptors(frames.frame1.descriptors, frame2.descriptors, {});
  EXPECT_LT(brute_force.size(), static_cast<size_t>(num) / 10);
}

TEST(FilterMatchesByEpipolarError, KeepsExactlyThePairsWithinTheThreshold) {
  std::mt19937 rng(7);
  const TwoFrames frames = MakeTwoFrames(300, 300, &rng);
  const int num = static_cast<int>(frames.points.size());
  std::vector<FeatureMatch> matches;
  std::uniform_int_distribution<int> any(0, 2 * num - 1);
  for (int i = 0; i < num; ++i) {
    matches.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(i)});
    matches.push_back({static_cast<point2D_t>(i), static_cast<point2D_t>(any(rng))});
  }
  const double max_error = 3.0;
  const std::vector<FeatureMatch> inliers = FilterMatchesByEpipolarError(
      frames.camera, frames.cam1_from_world, frames.frame1.keypoints, frames.camera,
      frames.cam2_from_world, frames.frame2.keypoints, matches, max_error);
  // True pairs (0.5 px keypoint noise) all pass; most random pairs fail.
  int num_true = 0;
  for (const FeatureMatch& match : inliers) {
    num_true += match.point2D_idx1 == match.point2D_idx2;
  }
  EXPECT_EQ(num_true, num);
  EXPECT_LT(inliers.size(), static_cast<size_t>(num) * 11 / 10);
  const std::vector<FeatureMatch> bad = {{0, 100000}};
  EXPECT_THROW(FilterMatchesByEpipolarError(
                   frames.camera, frames.cam1_from_world, frames.frame1.keypoints, frames.camera,
                   frames.cam2_from_world, frames.frame2.keypoints, bad, max_error),
               Error);
}

}  // namespace
}  // namespace anchorloc
