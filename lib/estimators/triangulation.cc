#include "estimators/triangulation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Dehomogenizes a DLT solution; a vanishing last coordinate means the rays
// are parallel (point at infinity), which has no Euclidean triangulation.
std::optional<Eigen::Vector3d> Dehomogenize(const Eigen::Vector4d& point) {
  if (!point.allFinite()) {
    return std::nullopt;
  }
  const double scale = point.head<3>().norm();
  if (std::abs(point(3)) <= std::numeric_limits<double>::epsilon() * scale) {
    return std::nullopt;
  }
  return Eigen::Vector3d(point.head<3>() / point(3));
}

// Weighted squared normalized-plane error; infinite if the point is not in
// front of every camera so that the refinement never crosses a camera plane.
double RefinementCost(const std::vector<Matrix3x4d>& cams_from_world,
                      const std::vector<Eigen::Vector2d>& points_normalized,
                      const std::vector<double>& weights, const Eigen::Vector3d& point3D) {
  double cost = 0.0;
  for (size_t i = 0; i < cams_from_world.size(); ++i) {
    const Eigen::Vector3d point_in_cam =
        cams_from_world[i].leftCols<3>() * point3D + cams_from_world[i].col(3);
    if (!(point_in_cam.z() > 0.0)) {
      return std::numeric_limits<double>::infinity();
    }
    const double weight = weights.empty() ? 1.0 : weights[i];
    cost += weight * weight * (points_normalized[i] - point_in_cam.hnormalized()).squaredNorm();
  }
  return cost;
}

}  // namespace

std::optional<Eigen::Vector3d> TriangulateTwoViewDLT(const Matrix3x4d& cam1_from_world,
                                                     const Matrix3x4d& cam2_from_world,
                                                     const Eigen::Vector2d& point1_normalized,
                                                     const Eigen::Vector2d& point2_normalized) {
  // Each view gives two linear constraints x * P.row(2) - P.row(0) = 0 and
  // y * P.row(2) - P.row(1) = 0 on the homogeneous point (H&Z eq. 12.2).
  Eigen::Matrix4d design;
  design.row(0) = point1_normalized.x() * cam1_from_world.row(2) - cam1_from_world.row(0);
  design.row(1) = point1_normalized.y() * cam1_from_world.row(2) - cam1_from_world.row(1);
  design.row(2) = point2_normalized.x() * cam2_from_world.row(2) - cam2_from_world.row(0);
  design.row(3) = point2_normalized.y() * cam2_from_world.row(2) - cam2_from_world.row(1);
  if (!design.allFinite()) {
    return std::nullopt;
  }
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(design, Eigen::ComputeFullV);
  return Dehomogenize(svd.matrixV().col(3));
}

std::optional<Eigen::Vector3d> TriangulateMultiViewDLT(
    const std::vector<Matrix3x4d>& cams_from_world,
    const std::vector<Eigen::Vector2d>& points_normalized) {
  if (cams_from_world.size() != points_normalized.size() || cams_from_world.size() < 2) {
    return std::nullopt;
  }
  // (I - x x^T) P X is the component of the projected point orthogonal to the
  // unit ray x; summing its squared norm over views is a symmetric 4x4 form
  // whose smallest eigenvector is the point.
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  for (size_t i = 0; i < cams_from_world.size(); ++i) {
    const Eigen::Vector3d ray = points_normalized[i].homogeneous().normalized();
    const Matrix3x4d residual_map =
        cams_from_world[i] - ray * (ray.transpose() * cams_from_world[i]);
    normal += residual_map.transpose() * residual_map;
  }
  if (!normal.allFinite()) {
    return std::nullopt;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen_solver(normal);
  if (eigen_solver.info() != Eigen::Success) {
    return std::nullopt;
  }
  return Dehomogenize(eigen_solver.eigenvectors().col(0));
}

Eigen::Vector3d RefineTriangulatedPoint(const std::vector<Matrix3x4d>& cams_from_world,
                                        const std::vector<Eigen::Vector2d>& points_normalized,
                                        const std::vector<double>& weights,
                                        const Eigen::Vector3d& point3D, int max_iterations) {
  if (cams_from_world.size() != points_normalized.size() ||
      (!weights.empty() && weights.size() != cams_from_world.size())) {
    ThrowError("RefineTriangulatedPoint: ", cams_from_world.size(), " poses, ",
               points_normalized.size(), " points and ", weights.size(), " weights do not match");
  }

  Eigen::Vector3d point = point3D;
  double cost = RefinementCost(cams_from_world, points_normalized, weights, point);
  if (!std::isfinite(cost)) {
    return point3D;
  }
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < cams_from_world.size(); ++i) {
      const Eigen::Matrix3d rotation = cams_from_world[i].leftCols<3>();
      const Eigen::Vector3d p = rotation * point + cams_from_world[i].col(3);
      const double inv_z = 1.0 / p.z();
      Eigen::Matrix<double, 2, 3> projection_jacobian;
      projection_jacobian << inv_z, 0.0, -p.x() * inv_z * inv_z,  //
          0.0, inv_z, -p.y() * inv_z * inv_z;
      const double weight = weights.empty() ? 1.0 : weights[i];
      // Residual r = w (pi(p) - x); its Jacobian is w * dpi/dp * R.
      const Eigen::Matrix<double, 2, 3> jacobian = weight * projection_jacobian * rotation;
      const Eigen::Vector2d residual = weight * (p.hnormalized() - points_normalized[i]);
      hessian += jacobian.transpose() * jacobian;
      gradient += jacobian.transpose() * residual;
    }
    const Eigen::Vector3d step = hessian.ldlt().solve(-gradient);
    if (!step.allFinite()) {
      break;
    }
    const Eigen::Vector3d candidate = point + step;
    const double candidate_cost =
        RefinementCost(cams_from_world, points_normalized, weights, candidate);
    // Gauss-Newton without damping: an uphill step means the linearization
    // no longer helps, so keep the best point found.
    if (!(candidate_cost <= cost)) {
      break;
    }
    point = candidate;
    cost = candidate_cost;
    if (step.norm() <= 1e-12 * std::max(1.0, point.norm())) {
      break;
    }
  }
  return point;
}

double CalculateTriangulationAngle(const Eigen::Vector3d& proj_center1,
                                   const Eigen::Vector3d& proj_center2,
                                   const Eigen::Vector3d& point3D) {
  const Eigen::Vector3d ray1 = point3D - proj_center1;
  const Eigen::Vector3d ray2 = point3D - proj_center2;
  const double norms = ray1.norm() * ray2.norm();
  if (norms == 0.0) {
    return 0.0;
  }
  // atan2 of |cross| and dot keeps full precision for tiny angles, where the
  // law of cosines loses it.
  const double angle = std::atan2(ray1.cross(ray2).norm(), ray1.dot(ray2));
  return std::min(angle, kPi - angle);
}

bool HasPositiveDepth(const Matrix3x4d& cam_from_world, const Eigen::Vector3d& point3D) {
  return cam_from_world.row(2).head<3>().dot(point3D) + cam_from_world(2, 3) > 0.0;
}

bool TriangulationOptions::Check() const {
  CHECK_OPTION_GE(min_tri_angle_deg, 0.0);
  CHECK_OPTION_LT(min_tri_angle_deg, 90.0);
  CHECK_OPTION_GT(max_reproj_error_px, 0.0);
  CHECK_OPTION_GE(max_refinement_iterations, 0);
  return true;
}

double MaxTriangulationAngle(const std::vector<Rigid3d>& cams_from_world,
                             const Eigen::Vector3d& point3D) {
  std::vector<Eigen::Vector3d> centers;
  centers.reserve(cams_from_world.size());
  for (const Rigid3d& cam_from_world : cams_from_world) {
    centers.push_back(ProjectionCenter(cam_from_world));
  }
  double max_angle = 0.0;
  for (size_t i = 0; i < centers.size(); ++i) {
    for (size_t j = i + 1; j < centers.size(); ++j) {
      max_angle = std::max(max_angle, CalculateTriangulationAngle(centers[i], centers[j], point3D));
    }
  }
  return max_angle;
}

double CalculateReprojectionError(const Rigid3d& cam_from_world, const Camera& camera,
                                  const Eigen::Vector2d& point2D, const Eigen::Vector3d& point3D) {
  const Eigen::Vector3d point_in_cam = cam_from_world * point3D;
  if (!(point_in_cam.z() > 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  return (camera.ImgFromCam(point_in_cam) - point2D).norm();
}

std::optional<Eigen::Vector3d> TriangulatePoint(
    const std::vector<TriangulationObservation>& observations,
    const TriangulationOptions& options) {
  ThrowIfInvalid(options, "TriangulationOptions");
  if (observations.size() < 2) {
    return std::nullopt;
  }

  std::vector<Matrix3x4d> cams_from_world;
  std::vector<Rigid3d> poses;
  std::vector<Eigen::Vector2d> points_normalized;
  std::vector<double> weights;
  cams_from_world.reserve(observations.size());
  poses.reserve(observations.size());
  points_normalized.reserve(observations.size());
  weights.reserve(observations.size());
  for (size_t i = 0; i < observations.size(); ++i) {
    const TriangulationObservation& observation = observations[i];
    if (observation.camera == nullptr) {
      ThrowError("TriangulatePoint: observation ", i, " has no camera");
    }
    cams_from_world.push_back(observation.cam_from_world.ToMatrix());
    poses.push_back(observation.cam_from_world);
    points_normalized.push_back(observation.camera->CamFromImg(observation.point2D));
    weights.push_back(observation.camera->MeanFocalLength());
  }

  std::optional<Eigen::Vector3d> point3D =
      TriangulateMultiViewDLT(cams_from_world, points_normalized);
  if (!point3D) {
    return std::nullopt;
  }
  for (const Matrix3x4d& cam_from_world : cams_from_world) {
    if (!HasPositiveDepth(cam_from_world, *point3D)) {
      return std::nullopt;
    }
  }
  if (options.refine) {
    *point3D = RefineTriangulatedPoint(cams_from_world, points_normalized, weights, *point3D,
                                       options.max_refinement_iterations);
  }

  const double min_tri_angle = options.min_tri_angle_deg * kPi / 180.0;
  if (MaxTriangulationAngle(poses, *point3D) < min_tri_angle) {
    return std::nullopt;
  }
  for (size_t i = 0; i < observations.size(); ++i) {
    if (!HasPositiveDepth(cams_from_world[i], *point3D)) {
      return std::nullopt;
    }
    if (CalculateReprojectionError(poses[i], *observations[i].camera, observations[i].point2D,
                                   *point3D) > options.max_reproj_error_px) {
      return std::nullopt;
    }
  }
  return point3D;
}

std::optional<Eigen::Vector3d> TriangulateTrack(const Reconstruction& reconstruction,
                                                const std::vector<TrackElement>& track,
                                                const TriangulationOptions& options) {
  std::vector<TriangulationObservation> observations;
  observations.reserve(track.size());
  for (const TrackElement& element : track) {
    const Image& image = reconstruction.GetImage(element.image_id);
    if (element.point2D_idx >= image.points2D.size()) {
      ThrowError("TriangulateTrack: image ", element.image_id, " has no point2D ",
                 element.point2D_idx, " (it has ", image.points2D.size(), ")");
    }
    TriangulationObservation observation;
    observation.cam_from_world = image.cam_from_world;
    observation.camera = &reconstruction.GetCamera(image.camera_id);
    observation.point2D = image.points2D[element.point2D_idx].xy;
    observations.push_back(observation);
  }
  return TriangulatePoint(observations, options);
}

}  // namespace anchorloc
