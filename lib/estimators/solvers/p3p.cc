#include "estimators/solvers/p3p.h"

#include <cmath>

#include <Eigen/Geometry>

namespace anchorloc {
namespace {

// Cofactor matrix of a 3x3 matrix (the transpose of its adjugate).
Eigen::Matrix3d Cofactor(const Eigen::Matrix3d& m) {
  Eigen::Matrix3d cofactor;
  cofactor.col(0) = m.col(1).cross(m.col(2));
  cofactor.col(1) = m.col(2).cross(m.col(0));
  cofactor.col(2) = m.col(0).cross(m.col(1));
  return cofactor;
}

// The column of largest norm among the cross products of the columns of m: a
// null vector of a rank-2 matrix.
Eigen::Vector3d NullVectorOfRank2(const Eigen::Matrix3d& m) {
  const Eigen::Vector3d c0 = m.col(1).cross(m.col(2));
  const Eigen::Vector3d c1 = m.col(2).cross(m.col(0));
  const Eigen::Vector3d c2 = m.col(0).cross(m.col(1));
  const double n0 = c0.squaredNorm(), n1 = c1.squaredNorm(), n2 = c2.squaredNorm();
  if (n0 >= n1 && n0 >= n2) return c0 / std::sqrt(n0);
  if (n1 >= n2) return c1 / std::sqrt(n1);
  return c2 / std::sqrt(n2);
}

// The three P3P equations |l_i y_i - l_j y_j|^2 = a_ij for unit bearings:
// l_i^2 + l_j^2 - 2 b_ij l_i l_j = a_ij with b_ij = y_i . y_j.
struct Equations {
  double a01, a02, a12;
  double b01, b02, b12;
};

// Newton's method on the three equations: the closed form loses a few digits
// in the cubic and the eigenvectors, this recovers them.
void RefineDepths(const Equations& e, Eigen::Vector3d* lambda) {
  constexpr int kMaxNumIterations = 5;
  constexpr double kRelativeTolerance = 1e-15;
  const double scale = e.a01 + e.a02 + e.a12;
  for (int iteration = 0; iteration < kMaxNumIterations; ++iteration) {
    const double l0 = (*lambda)[0], l1 = (*lambda)[1], l2 = (*lambda)[2];
    const Eigen::Vector3d residual(l0 * l0 + l1 * l1 - 2.0 * e.b01 * l0 * l1 - e.a01,
                                   l0 * l0 + l2 * l2 - 2.0 * e.b02 * l0 * l2 - e.a02,
                                   l1 * l1 + l2 * l2 - 2.0 * e.b12 * l1 * l2 - e.a12);
    if (residual.cwiseAbs().maxCoeff() <= kRelativeTolerance * scale) return;
    Eigen::Matrix3d jacobian;
    jacobian << 2.0 * (l0 - e.b01 * l1), 2.0 * (l1 - e.b01 * l0), 0.0, 2.0 * (l0 - e.b02 * l2), 0.0,
        2.0 * (l2 - e.b02 * l0), 0.0, 2.0 * (l1 - e.b12 * l2), 2.0 * (l2 - e.b12 * l1);
    const Eigen::Matrix3d cofactor = Cofactor(jacobian);
    const double det = jacobian.col(0).dot(cofactor.col(0));
    if (std::abs(det) < 1e-300) return;
    // jacobian^-1 = cofactor^T / det.
    *lambda -= cofactor.transpose() * residual / det;
  }
}

}  // namespace

double SolveCubicOneRealRoot(double b, double c, double d) {
  // Depressed cubic t^3 + p t + q with x = t - b / 3.
  const double b_third = b / 3.0;
  const double p = c - b * b_third;
  const double q = (2.0 / 27.0) * b * b * b - b_third * c + d;
  const double p_third = p / 3.0;
  const double half_q = 0.5 * q;
  const double discriminant = half_q * half_q + p_third * p_third * p_third;
  double t;
  if (discriminant > 0.0) {
    // One real root (Cardano), written to avoid cancellation.
    const double u = -std::copysign(std::cbrt(std::abs(half_q) + std::sqrt(discriminant)), q);
    t = u == 0.0 ? 0.0 : u - p_third / u;
  } else if (p_third < 0.0) {
    // Three real roots (trigonometric form); the largest.
    const double r = std::sqrt(-p_third);
    const double cos_3phi = std::clamp(-half_q / (r * r * r), -1.0, 1.0);
    t = 2.0 * r * std::cos(std::acos(cos_3phi) / 3.0);
  } else {
    t = 0.0;
  }
  double x = t - b_third;
  for (int i = 0; i < 2; ++i) {
    const double f = ((x + b) * x + c) * x + d;
    const double df = (3.0 * x + 2.0 * b) * x + c;
    if (df == 0.0) break;
    x -= f / df;
  }
  return x;
}

int P3P(const std::array<Eigen::Vector3d, 3>& bearings,
        const std::array<Eigen::Vector3d, 3>& points3D, std::vector<Rigid3d>* cam_from_world) {
  cam_from_world->clear();
  const Eigen::Vector3d y0 = bearings[0].normalized();
  const Eigen::Vector3d y1 = bearings[1].normalized();
  const Eigen::Vector3d y2 = bearings[2].normalized();
  const Eigen::Vector3d& x0 = points3D[0];

  const Eigen::Vector3d d01 = points3D[0] - points3D[1];
  const Eigen::Vector3d d02 = points3D[0] - points3D[2];
  const Eigen::Vector3d d12 = points3D[1] - points3D[2];
  Equations e;
  e.a01 = d01.squaredNorm();
  e.a02 = d02.squaredNorm();
  e.a12 = d12.squaredNorm();
  e.b01 = y0.dot(y1);
  e.b02 = y0.dot(y2);
  e.b12 = y1.dot(y2);

  // World triangle frame; its inverse maps camera-frame differences to R.
  Eigen::Matrix3d world_frame;
  world_frame << d01, d02, d01.cross(d02);
  const Eigen::Matrix3d world_cofactor = Cofactor(world_frame);
  const double world_det = world_frame.col(0).dot(world_cofactor.col(0));
  if (!(std::abs(world_det) > 1e-12 * e.a01 * e.a02 * (e.a01 + e.a02))) {
    return 0;  // Collinear (or coincident) points.
  }
  const Eigen::Matrix3d world_frame_inverse = world_cofactor.transpose() / world_det;

  // Eliminating the constants a_ij pairwise gives two homogeneous quadrics
  // lambda^T D lambda = 0 that every solution satisfies (Sec. 3 of the paper).
  Eigen::Matrix3d D1, D2;
  D1 << e.a12, -e.a12 * e.b01, 0.0,                  //
      -e.a12 * e.b01, e.a12 - e.a01, e.a01 * e.b12,  //
      0.0, e.a01 * e.b12, -e.a01;
  D2 << e.a12, 0.0, -e.a12 * e.b02,  //
      0.0, -e.a02, e.a02 * e.b12,    //
      -e.a12 * e.b02, e.a02 * e.b12, e.a12 - e.a02;

  // det(D1 + gamma D2) = c3 gamma^3 + c2 gamma^2 + c1 gamma + c0. A root
  // makes D0 degenerate: a pair of planes through the origin that contain
  // every solution. Any real root works: if D0's planes are complex, there are
  // no real solutions at all.
  const Eigen::Matrix3d cofactor1 = Cofactor(D1);
  const Eigen::Matrix3d cofactor2 = Cofactor(D2);
  const double c3 = D2.col(0).dot(cofactor2.col(0));
  const double c2 = (D1.array() * cofactor2.array()).sum();
  const double c1 = (cofactor1.array() * D2.array()).sum();
  const double c0 = D1.col(0).dot(cofactor1.col(0));
  Eigen::Matrix3d D0;
  bool use_D1_on_planes;
  if (std::abs(c3) > 1e-14 * (std::abs(c2) + std::abs(c1) + std::abs(c0))) {
    const double gamma = SolveCubicOneRealRoot(c2 / c3, c1 / c3, c0 / c3);
    D0 = D1 + gamma * D2;
    // On the planes lambda^T D1 lambda = -gamma lambda^T D2 lambda: solve with
    // the quadric of larger magnitude there.
    use_D1_on_planes = std::abs(gamma) > 1.0;
  } else {
    D0 = D2;  // gamma at infinity.
    use_D1_on_planes = true;
  }
  const Eigen::Matrix3d& D = use_D1_on_planes ? D1 : D2;

  // D0 = s1 e1 e1^T + s2 e2 e2^T with null vector e3. Its nonzero eigenvalues
  // solve s^2 - trace s + m = 0, m being the sum of principal 2x2 minors.
  const Eigen::Vector3d e3 = NullVectorOfRank2(D0);
  const double trace = D0.trace();
  const double minors = Cofactor(D0).trace();
  const double discriminant = trace * trace - 4.0 * minors;
  if (minors > 0.0 || discriminant < 0.0) return 0;  // Complex planes.
  const double s1 = 0.5 * (trace + std::copysign(std::sqrt(discriminant), trace));
  if (s1 == 0.0) return 0;
  const double s2 = minors / s1;
  const Eigen::Vector3d e1 = NullVectorOfRank2(D0 - s1 * Eigen::Matrix3d::Identity());
  const Eigen::Vector3d e2 = e3.cross(e1);
  const double slope = std::sqrt(std::max(0.0, -s2 / s1));

  for (const double sign : {1.0, -1.0}) {
    // Plane n . lambda = 0 with s1 (e1.l)^2 + s2 (e2.l)^2 = 0 on it.
    const Eigen::Vector3d n = e1 + sign * slope * e2;
    // Eliminate lambda_k (k = 0 or 1, whichever is better conditioned), then
    // lambda = lambda_2 (tau p + q) with tau = lambda_j / lambda_2.
    const int k = std::abs(n[0]) >= std::abs(n[1]) ? 0 : 1;
    const int j = 1 - k;
    if (n[k] == 0.0) continue;
    Eigen::Vector3d p, q;
    p[k] = -n[j] / n[k];
    p[j] = 1.0;
    p[2] = 0.0;
    q[k] = -n[2] / n[k];
    q[j] = 0.0;
    q[2] = 1.0;
    const Eigen::Vector3d Dp = D * p;
    const double A = p.dot(Dp);
    const double B = q.dot(Dp);
    const double C = q.dot(D * q);
    const double quadratic_discriminant = B * B - A * C;
    if (quadratic_discriminant < 0.0) continue;
    // Roots of A tau^2 + 2 B tau + C = 0 without cancellation.
    const double root = -(B + std::copysign(std::sqrt(quadratic_discriminant), B));
    double taus[2];
    int num_taus = 0;
    if (A != 0.0) taus[num_taus++] = root / A;
    if (root != 0.0) taus[num_taus++] = C / root;
    // The pair (j, 2) fixes the scale: lambda_2^2 (tau^2 - 2 b tau + 1) = a.
    const double b_j2 = j == 0 ? e.b02 : e.b12;
    const double a_j2 = j == 0 ? e.a02 : e.a12;
    for (int i = 0; i < num_taus; ++i) {
      const double tau = taus[i];
      if (!(tau > 0.0)) continue;
      const double denominator = tau * tau - 2.0 * b_j2 * tau + 1.0;
      if (!(denominator > 0.0)) continue;
      const double lambda2 = std::sqrt(a_j2 / denominator);
      Eigen::Vector3d lambda = lambda2 * (tau * p + q);
      if (!(lambda[k] > 0.0)) continue;
      RefineDepths(e, &lambda);
      if (!(lambda.minCoeff() > 0.0)) continue;

      const Eigen::Vector3d p0 = lambda[0] * y0;
      const Eigen::Vector3d p01 = p0 - lambda[1] * y1;
      const Eigen::Vector3d p02 = p0 - lambda[2] * y2;
      Eigen::Matrix3d camera_frame;
      camera_frame << p01, p02, p01.cross(p02);
      const Eigen::Matrix3d rotation = camera_frame * world_frame_inverse;
      Eigen::Quaterniond quaternion(rotation);
      quaternion.normalize();
      cam_from_world->emplace_back(quaternion, p0 - quaternion * x0);
    }
  }
  return static_cast<int>(cam_from_world->size());
}

}  // namespace anchorloc
