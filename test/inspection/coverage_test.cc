#include "inspection/coverage.h"

#include <array>
#include <cmath>

#include <gtest/gtest.h>

#include "geometry/rigid3.h"
#include "scene/camera.h"
#include "util/error.h"

namespace anchorloc {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The pose of a camera at `center` looking along `direction` (image x
// horizontal where `direction` is not vertical).
Rigid3d LookingAlong(const Eigen::Vector3d& center, const Eigen::Vector3d& direction) {
  const Eigen::Vector3d z = direction.normalized();
  const Eigen::Vector3d helper =
      std::abs(z.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = helper.cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  const Eigen::Quaterniond cam_from_world(world_from_cam.transpose());
  return Rigid3d(cam_from_world, -(cam_from_world * center));
}

// Builds models: one camera (f = 120 px, 320 x 240: about 106 x 90 deg),
// images, and points each observed (track only) by given images.
class SceneBuilder {
 public:
  SceneBuilder() {
    model_.AddCamera(Camera::Create(1, CameraModelId::kSimplePinhole, 120, 320, 240));
  }

  image_t AddImage(const Rigid3d& cam_from_world, bool reference) {
    Image image;
    image.image_id = static_cast<image_t>(model_.NumImages() + 1);
    image.name = (reference ? "ref_" : "frame_") + std::to_string(image.image_id);
    image.camera_id = 1;
    image.cam_from_world = cam_from_world;
    model_.AddImage(image);
    (reference ? reference_images_ : frames_).push_back(image.image_id);
    if (reference) reference_set_.insert(image.image_id);
    return image.image_id;
  }

  void AddPoint(const Eigen::Vector3d& xyz, const std::vector<image_t>& observers) {
    Point3D point;
    point.xyz = xyz;
    for (const image_t image_id : observers) point.track.push_back({image_id, 0});
    const point3D_t id = static_cast<point3D_t>(points_.size() + 1);
    model_.AddPoint3DWithId(id, point);
    points_.push_back(id);
  }

  Coverage Compute(const CoverageOptions& options) const {
    return ComputeCoverage(model_, points_, reference_set_, frames_, options);
  }

  Reconstruction model_;
  std::vector<point3D_t> points_;
  std::vector<image_t> reference_images_;
  std::unordered_set<image_t> reference_set_;
  std::vector<image_t> frames_;
};

// A combustor-like annulus about z: inner wall r = 100, outer wall r = 160
// (z in [0, 80]) and the dome z = 80 between them; points every 1 deg and
// 4 mm. 72 reference positions (every 5 deg, r = 130, z = 40) each look out,
// in and up; each point is observed by the reference image of its surface
// nearest in angle. Frames at r = 130, z = 40 every 2 deg from 0 to
// `last_frame_deg` look out and in (pitch -30, 0, 30 deg) and up.
SceneBuilder Annulus(double last_frame_deg) {
  SceneBuilder scene;
  const auto radial = [](double angle_deg) {
    return Eigen::Vector3d(std::cos(angle_deg * kDeg), std::sin(angle_deg * kDeg), 0.0);
  };
  const auto position = [&](double angle_deg) {
    return Eigen::Vector3d(130.0 * radial(angle_deg) + Eigen::Vector3d(0, 0, 40));
  };
  std::vector<std::array<image_t, 3>> reference(72);  // out, in, up
  for (int k = 0; k < 72; ++k) {
    const double angle = 5.0 * k;
    reference[k][0] = scene.AddImage(LookingAlong(position(angle), radial(angle)), true);
    reference[k][1] = scene.AddImage(LookingAlong(position(angle), -radial(angle)), true);
    reference[k][2] = scene.AddImage(LookingAlong(position(angle), Eigen::Vector3d::UnitZ()), true);
  }
  const auto observer = [&](double angle_deg, int kind) {
    return reference[static_cast<int>(std::lround(angle_deg / 5.0)) % 72][kind];
  };
  for (int a = 0; a < 360; ++a) {
    for (double z = 0.0; z <= 80.0; z += 4.0) {
      scene.AddPoint(160.0 * radial(a) + Eigen::Vector3d(0, 0, z), {observer(a, 0)});
      scene.AddPoint(100.0 * radial(a) + Eigen::Vector3d(0, 0, z), {observer(a, 1)});
    }
    for (double r = 104.0; r < 160.0; r += 4.0) {
      scene.AddPoint(r * radial(a) + Eigen::Vector3d(0, 0, 80), {observer(a, 2)});
    }
  }
  for (double angle = 0.0; angle <= last_frame_deg + 1e-9; angle += 2.0) {
    for (const double pitch : {-30.0, 0.0, 30.0}) {
      const Eigen::Vector3d up(0, 0, std::tan(pitch * kDeg));
      scene.AddImage(LookingAlong(position(angle), radial(angle) + up), false);
      scene.AddImage(LookingAlong(position(angle), -radial(angle) + up), false);
    }
    scene.AddImage(LookingAlong(position(angle), Eigen::Vector3d::UnitZ()), false);
  }
  return scene;
}

CoverageOptions RingOptions() {
  CoverageOptions options;
  options.map = CoverageMap::kRing;
  options.patch_size = 8.0;
  return options;
}

TEST(Coverage, AnnulusSeenHalfWayRoundIsHalfCovered) {
  const SceneBuilder scene = Annulus(160.0);
  const Coverage coverage = scene.Compute(RingOptions());
  // Three sheets: the two walls and the dome.
  ASSERT_EQ(coverage.panels.size(), 3u);
  EXPECT_EQ(coverage.panels[0].name, "wall r=100");
  EXPECT_EQ(coverage.panels[1].name, "wall r=160");
  EXPECT_EQ(coverage.panels[2].name, "end z=80");
  // The frames span 160 of 360 deg, and see some 15 to 25 deg beyond each
  // end (a 106 deg field of view 30 mm from a wall).
  EXPECT_GE(coverage.Fraction(), 0.40);
  EXPECT_LE(coverage.Fraction(), 0.60);
  // Every patch well inside the frames' span is seen, and none well outside.
  for (const CoveragePatch& patch : coverage.patches) {
    double angle = std::atan2(patch.centroid.y(), patch.centroid.x()) / kDeg;
    if (angle < 0.0) angle += 360.0;
    if (angle > 30.0 && angle < 130.0) EXPECT_TRUE(patch.seen) << "patch at " << angle << " deg";
    if (angle > 220.0 && angle < 320.0) {
      EXPECT_FALSE(patch.seen) << "patch at " << angle << " deg";
    }
  }
  // Unseen: one region per sheet, over the other half of the ring.
  ASSERT_GE(coverage.unseen.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const UnseenRegion& region = coverage.unseen[k];
    EXPECT_LT(region.u_min, 220.0);
    EXPECT_GT(region.u_max, 320.0);
    EXPECT_LT(region.u_max - region.u_min, 240.0);
  }
}

TEST(Coverage, AnnulusSeenAllRoundIsCovered) {
  const Coverage coverage = Annulus(358.0).Compute(RingOptions());
  EXPECT_GE(coverage.Fraction(), 0.95);
  // Nearly every point lies in a patch of 3 or more.
  EXPECT_GE(coverage.num_points, 0.95 * 360 * (2 * 21 + 14));
}

TEST(Coverage, PatchesOutOfReachOrEdgeOnAreUnseen) {
  const SceneBuilder scene = Annulus(358.0);
  CoverageOptions options = RingOptions();
  // The reference looks from 30 to 50 mm away; 0.1 of that reaches nothing.
  options.max_distance_ratio = 0.1;
  EXPECT_EQ(scene.Compute(options).Fraction(), 0.0);
  options = RingOptions();
  // Only what is seen within 5 deg of its normal: far less.
  options.max_angle_deg = 5.0;
  EXPECT_LT(scene.Compute(options).Fraction(), 0.2);
}

// A plane z = 0 (points every 1 mm over [0, 100]^2) seen by reference images
// from z = 40 looking down, and by frames over x < 57 only.
TEST(Coverage, PlaneSeenOverHalfIsHalfCovered) {
  SceneBuilder scene;
  std::vector<image_t> reference;
  for (double x = 10.0; x <= 90.0; x += 20.0) {
    for (double y = 10.0; y <= 90.0; y += 20.0) {
      reference.push_back(
          scene.AddImage(LookingAlong(Eigen::Vector3d(x, y, 40), -Eigen::Vector3d::UnitZ()), true));
    }
  }
  for (double x = 0.0; x <= 100.0; x += 1.0) {
    for (double y = 0.0; y <= 100.0; y += 1.0) {
      const int column = std::min(4, static_cast<int>(x / 20.0));
      const int row = std::min(4, static_cast<int>(y / 20.0));
      scene.AddPoint(Eigen::Vector3d(x, y, 0), {reference[column * 5 + row]});
    }
  }
  // Frames 20 mm above x = 10 .. 30: each sees about +-27 mm along x.
  for (double x = 10.0; x <= 30.0; x += 10.0) {
    for (double y = 10.0; y <= 90.0; y += 10.0) {
      scene.AddImage(LookingAlong(Eigen::Vector3d(x, y, 20), -Eigen::Vector3d::UnitZ()), false);
    }
  }
  CoverageOptions options;
  options.map = CoverageMap::kPlane;
  const Coverage coverage = scene.Compute(options);
  ASSERT_EQ(coverage.panels.size(), 1u);
  // Default patch: 1/40 of the extent (99 mm, the outer 1% left out).
  EXPECT_NEAR(coverage.patch_size, 2.45, 0.1);
  EXPECT_GE(coverage.Fraction(), 0.40);
  EXPECT_LE(coverage.Fraction(), 0.65);
  for (const CoveragePatch& patch : coverage.patches) {
    if (patch.centroid.x() < 30.0) EXPECT_TRUE(patch.seen) << patch.centroid.transpose();
    if (patch.centroid.x() > 70.0) EXPECT_FALSE(patch.seen) << patch.centroid.transpose();
  }
}

// A small near square (z = 10, |x|, |y| <= 4, points on even coordinates)
// hides part of a far plane (z = 30, points on odd coordinates) from a frame
// at the origin looking along +z that observes the near square's points: far
// points behind it are occluded, the others seen. 1 mm patches hold one
// point each (the plane map puts both planes on one sheet).
TEST(Coverage, PointsBehindObservedSurfaceAreOccluded) {
  SceneBuilder scene;
  const image_t reference =
      scene.AddImage(LookingAlong(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ()), true);
  const image_t frame =
      scene.AddImage(LookingAlong(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ()), false);
  Image& image = scene.model_.GetImage(frame);
  const Camera& camera = scene.model_.GetCamera(1);
  for (double x = -4.0; x <= 4.0 + 1e-9; x += 2.0) {
    for (double y = -4.0; y <= 4.0 + 1e-9; y += 2.0) {
      const Eigen::Vector3d xyz(x, y, 10.0);
      Point2D point2D;
      point2D.xy = camera.ImgFromCam(image.cam_from_world * xyz);
      point2D.point3D_id = static_cast<point3D_t>(scene.points_.size() + 1);
      image.points2D.push_back(point2D);
      scene.AddPoint(xyz, {reference});
    }
  }
  const size_t num_near = scene.points_.size();
  for (double x = -29.0; x <= 29.0 + 1e-9; x += 2.0) {
    for (double y = -19.0; y <= 19.0 + 1e-9; y += 2.0) {
      scene.AddPoint(Eigen::Vector3d(x, y, 30.0), {reference});
    }
  }
  CoverageOptions options;
  options.map = CoverageMap::kPlane;
  options.patch_size = 1.0;
  options.min_patch_points = 1;
  options.max_distance_ratio = 10.0;
  const Coverage coverage = scene.Compute(options);
  size_t num_hidden = 0;
  for (const CoveragePatch& patch : coverage.patches) {
    ASSERT_EQ(patch.points.size(), 1u);
    if (patch.points[0] <= num_near) continue;
    const Eigen::Vector3d& xyz = patch.centroid;
    // Behind the square: |x|, |y| < 12 at z = 30 (3 times the square); the
    // occlusion buckets (15 px = 3.75 mm at z = 30, with their neighbours)
    // blur its rim by up to 2 buckets either way.
    if (std::abs(xyz.x()) < 8.0 && std::abs(xyz.y()) < 8.0) {
      EXPECT_FALSE(patch.seen) << xyz.transpose();
      ++num_hidden;
    }
    if (std::abs(xyz.x()) > 25.0) {
      EXPECT_TRUE(patch.seen) << xyz.transpose();
    }
  }
  EXPECT_EQ(num_hidden, 64u);  // x, y in {-7, -5, ..., 7}
}

TEST(Coverage, BadInputThrows) {
  SceneBuilder scene;
  CoverageOptions options;
  EXPECT_THROW(scene.Compute(options), Error);  // no points
  options.max_angle_deg = 95.0;
  EXPECT_THROW(scene.Compute(options), Error);
}

}  // namespace
}  // namespace anchorloc
