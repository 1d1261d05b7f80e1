#include "features/guided_matching.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "features/matching.h"
#include "geometry/epipolar.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

// Best and second-best similarity of one item among its candidates.
struct Candidates {
  float best = 0.0f;
  float second = 0.0f;
  int index = -1;
  void Add(float similarity, int candidate) {
    if (similarity > best) {
      second = best;
      best = similarity;
      index = candidate;
    } else if (similarity > second) {
      second = similarity;
    }
  }
};

void CheckOptions(const GuidedMatchingOptions& options) {
  ThrowIfInvalid(options, "GuidedMatchingOptions");
}

void CheckDescriptors(const FeatureDescriptors& descriptors, size_t num_expected,
                      const char* what) {
  if (descriptors.cols() != kSiftDescriptorDim ||
      static_cast<size_t>(descriptors.rows()) != num_expected) {
    ThrowError("guided matching: ", what, " are ", descriptors.rows(), " x ", descriptors.cols(),
               ", expected ", num_expected, " x ", kSiftDescriptorDim);
  }
}

Eigen::Matrix3d PinholeCalibration(const Camera& camera) {
  Eigen::Matrix3d calibration = Eigen::Matrix3d::Identity();
  calibration(0, 0) = camera.FocalLengthX();
  calibration(1, 1) = camera.FocalLengthY();
  calibration(0, 2) = camera.PrincipalPointX();
  calibration(1, 2) = camera.PrincipalPointY();
  return calibration;
}

}  // namespace

bool GuidedMatchingOptions::Check() const {
  CHECK_OPTION_GT(search_radius, 0.0);
  CHECK_OPTION_GT(max_epipolar_error, 0.0);
  CHECK_OPTION_GT(max_ratio, 0.0);
  CHECK_OPTION_LE(max_ratio, 1.0);
  CHECK_OPTION_GT(max_distance, 0.0);
  return true;
}

std::vector<Point3DMatch> MatchProjectedPoints(const Camera& camera, const Rigid3d& cam_from_world,
                                               const std::vector<Eigen::Vector3d>& points3D,
                                               const FeatureDescriptors& point_descriptors,
                                               const KeypointGrid& keypoints,
                                               const FeatureDescriptors& descriptors,
                                               const GuidedMatchingOptions& options) {
  CheckOptions(options);
  CheckDescriptors(point_descriptors, points3D.size(), "point descriptors");
  CheckDescriptors(descriptors, keypoints.NumPoints(), "keypoint descriptors");
  const float max_ratio = static_cast<float>(options.max_ratio);
  const float max_distance = static_cast<float>(options.max_distance);
  const double radius = options.search_radius;
  const Eigen::Matrix3d rotation = cam_from_world.rotation.toRotationMatrix();

  // Each point's best keypoint; each keypoint's candidates among the points
  // whose projection lies within the radius of it (visited in increasing
  // point index, as a sequential scan would).
  std::vector<int> point_matches(points3D.size(), -1);
  std::vector<Candidates> keypoint_candidates(options.cross_check ? keypoints.NumPoints() : 0);
  const double width = static_cast<double>(camera.width);
  const double height = static_cast<double>(camera.height);
  std::vector<point2D_t> nearby;
  for (size_t k = 0; k < points3D.size(); ++k) {
    const Eigen::Vector3d point_in_cam = rotation * points3D[k] + cam_from_world.translation;
    if (!(point_in_cam.z() > 0.0)) {
      continue;
    }
    const Eigen::Vector2d projection = camera.ImgFromCam(point_in_cam);
    if (!projection.allFinite() || projection.x() < -radius || projection.y() < -radius ||
        projection.x() > width + radius || projection.y() > height + radius) {
      continue;
    }
    nearby.clear();
    keypoints.FindWithinRadius(projection, radius, &nearby);
    Candidates candidates;
    const uint8_t* point_descriptor = point_descriptors.row(k).data();
    for (const point2D_t j : nearby) {
      const float similarity =
          static_cast<float>(DescriptorDot(point_descriptor, descriptors.row(j).data()));
      candidates.Add(similarity, static_cast<int>(j));
      if (options.cross_check) {
        keypoint_candidates[j].Add(similarity, static_cast<int>(k));
      }
    }
    if (candidates.index >= 0 &&
        PassesMatchTests(candidates.best, candidates.second, max_ratio, max_distance)) {
      point_matches[k] = candidates.index;
    }
  }

  std::vector<Point3DMatch> matches;
  for (size_t k = 0; k < points3D.size(); ++k) {
    const int j = point_matches[k];
    if (j < 0) {
      continue;
    }
    if (options.cross_check) {
      const Candidates& reverse = keypoint_candidates[j];
      if (reverse.index != static_cast<int>(k) ||
          !PassesMatchTests(reverse.best, reverse.second, max_ratio, max_distance)) {
        continue;
      }
    }
    matches.push_back(Point3DMatch{static_cast<uint32_t>(k), static_cast<point2D_t>(j)});
  }
  return matches;
}

std::vector<Point3DMatch> MatchProjectedPoints(const Camera& camera, const Rigid3d& cam_from_world,
                                               const std::vector<Eigen::Vector3d>& points3D,
                                               const FeatureDescriptors& point_descriptors,
                                               const std::vector<Eigen::Vector2d>& keypoints,
                                               const FeatureDescriptors& descriptors,
                                               const GuidedMatchingOptions& options) {
  CheckOptions(options);
  const KeypointGrid grid(keypoints, options.search_radius);
  return MatchProjectedPoints(camera, cam_from_world, points3D, point_descriptors, grid,
                              descriptors, options);
}

EpipolarConstraint::EpipolarConstraint(const Camera& camera1, const Rigid3d& cam1_from_world,
                                       const Camera& camera2, const Rigid3d& cam2_from_world)
    : camera1_(camera1),
      camera2_(camera2),
      calibration1_(PinholeCalibration(camera1)),
      calibration2_(PinholeCalibration(camera2)) {
  const Rigid3d cam2_from_cam1 = cam2_from_world * cam1_from_world.Inverse();
  const double scale =
      std::max({1.0, cam1_from_world.translation.norm(), cam2_from_world.translation.norm()});
  // Sampson errors do not depend on the scale of F, so only an exactly (to
  // rounding) zero baseline lacks an epipolar geometry.
  has_baseline_ = cam2_from_cam1.translation.norm() > 1e-12 * scale;
  homography_ =
      calibration2_ * cam2_from_cam1.rotation.toRotationMatrix() * calibration1_.inverse();
  fundamental_ = has_baseline_
                     ? FundamentalFromEssential(EssentialMatrixFromRelativePose(cam2_from_cam1),
                                                calibration1_, calibration2_)
                     : Eigen::Matrix3d::Zero();
}

Eigen::Vector2d EpipolarConstraint::Undistort1(const Eigen::Vector2d& pixel) const {
  return (calibration1_ * camera1_.CamFromImg(pixel).homogeneous()).head<2>();
}

Eigen::Vector2d EpipolarConstraint::Undistort2(const Eigen::Vector2d& pixel) const {
  return (calibration2_ * camera2_.CamFromImg(pixel).homogeneous()).head<2>();
}

double EpipolarConstraint::SquaredError(const Eigen::Vector2d& undistorted1,
                                        const Eigen::Vector2d& undistorted2) const {
  if (has_baseline_) {
    return SampsonSquaredError(fundamental_, undistorted1, undistorted2);
  }
  const Eigen::Vector3d transferred = homography_ * undistorted1.homogeneous();
  if (!(transferred.z() > 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  return (transferred.hnormalized() - undistorted2).squaredNorm();
}

std::vector<FeatureMatch> MatchEpipolarGuided(const Camera& camera1, const Rigid3d& cam1_from_world,
                                              const std::vector<Eigen::Vector2d>& keypoints1,
                                              const FeatureDescriptors& descriptors1,
                                              const Camera& camera2, const Rigid3d& cam2_from_world,
                                              const std::vector<Eigen::Vector2d>& keypoints2,
                                              const FeatureDescriptors& descriptors2,
                                              const GuidedMatchingOptions& options) {
  CheckOptions(options);
  CheckDescriptors(descriptors1, keypoints1.size(), "descriptors of frame 1");
  CheckDescriptors(descriptors2, keypoints2.size(), "descriptors of frame 2");
  const EpipolarConstraint constraint(camera1, cam1_from_world, camera2, cam2_from_world);

  // Per keypoint of frame 2, in structure-of-arrays form for the tile loop:
  // the undistorted pixel and, for Sampson, the first two entries of F^T x2.
  const size_t num2 = keypoints2.size();
  std::vector<double> x2(num2), y2(num2), gx2(num2), gy2(num2);
  const Eigen::Matrix3d& fundamental = constraint.Fundamental();
  for (size_t j = 0; j < num2; ++j) {
    const Eigen::Vector2d undistorted = constraint.Undistort2(keypoints2[j]);
    x2[j] = undistorted.x();
    y2[j] = undistorted.y();
    const Eigen::Vector3d gradient = fundamental.transpose() * undistorted.homogeneous();
    gx2[j] = gradient.x();
    gy2[j] = gradient.y();
  }
  std::vector<Eigen::Vector2d> undistorted1(keypoints1.size());
  for (size_t i = 0; i < keypoints1.size(); ++i) {
    undistorted1[i] = constraint.Undistort1(keypoints1[i]);
  }
  const double max_squared_error = options.max_epipolar_error * options.max_epipolar_error;

  const TileFilter filter = [&](Eigen::Index row_begin, Eigen::Index col_begin,
                                SimilarityTile tile) {
    for (Eigen::Index r = 0; r < tile.rows(); ++r) {
      const Eigen::Vector2d& x1 = undistorted1[row_begin + r];
      float* similarities = tile.data() + r * tile.cols();
      if (constraint.HasBaseline()) {
        const Eigen::Vector3d line = fundamental * x1.homogeneous();
        const double line_gradient = line.head<2>().squaredNorm();
        for (Eigen::Index c = 0; c < tile.cols(); ++c) {
          const size_t j = col_begin + c;
          const double residual = line.x() * x2[j] + line.y() * y2[j] + line.z();
          const double denominator = line_gradient + gx2[j] * gx2[j] + gy2[j] * gy2[j];
          // Keeps residual^2 / denominator <= max^2, written without the
          // division; a non-finite keypoint fails the test.
          if (!(residual * residual <= max_squared_error * denominator)) {
            similarities[c] = 0.0f;
          }
        }
      } else {
        const Eigen::Vector3d transferred = constraint.RotationHomography() * x1.homogeneous();
        const bool in_front = transferred.z() > 0.0;
        const Eigen::Vector2d x1_in_2 = transferred.hnormalized();
        for (Eigen::Index c = 0; c < tile.cols(); ++c) {
          const size_t j = col_begin + c;
          const double dx = x1_in_2.x() - x2[j];
          const double dy = x1_in_2.y() - y2[j];
          if (!in_front || !(dx * dx + dy * dy <= max_squared_error)) {
            similarities[c] = 0.0f;
          }
        }
      }
    }
  };

  FeatureMatchingOptions matching_options;
  matching_options.max_ratio = options.max_ratio;
  matching_options.max_distance = options.max_distance;
  matching_options.cross_check = options.cross_check;
  matching_options.num_threads = options.num_threads;
  return MatchDescriptorsFiltered(descriptors1, descriptors2, matching_options, filter);
}

std::vector<FeatureMatch> FilterMatchesByEpipolarError(
    const Camera& camera1, const Rigid3d& cam1_from_world,
    const std::vector<Eigen::Vector2d>& keypoints1, const Camera& camera2,
    const Rigid3d& cam2_from_world, const std::vector<Eigen::Vector2d>& keypoints2,
    const std::vector<FeatureMatch>& matches, double max_error) {
  const EpipolarConstraint constraint(camera1, cam1_from_world, camera2, cam2_from_world);
  const double max_squared_error = max_error * max_error;
  std::vector<FeatureMatch> inliers;
  for (const FeatureMatch& match : matches) {
    if (match.point2D_idx1 >= keypoints1.size() || match.point2D_idx2 >= keypoints2.size()) {
      ThrowError("FilterMatchesByEpipolarError: match (", match.point2D_idx1, ", ",
                 match.point2D_idx2, ") is out of range of ", keypoints1.size(), " and ",
                 keypoints2.size(), " keypoints");
    }
    const double squared_error =
        constraint.SquaredError(constraint.Undistort1(keypoints1[match.point2D_idx1]),
                                constraint.Undistort2(keypoints2[match.point2D_idx2]));
    if (squared_error <= max_squared_error) {
      inliers.push_back(match);
    }
  }
  return inliers;
}

}  // namespace anchorloc
