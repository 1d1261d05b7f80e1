#include "synthetic/inspection_pass.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

constexpr double kDegree = M_PI / 180.0;

double RingAngleDeg(const Rigid3d& cam_from_world) {
  const Eigen::Vector3d center = ProjectionCenter(cam_from_world);
  return std::atan2(center.y(), center.x()) / kDegree;
}

TEST(InspectionPass, FramesFollowTheRingAtTheirOffsets) {
  InspectionPassOptions options;
  options.num_frames = 120;
  options.sweep_deg = 90.0;
  options.jitter_mm = 0.0;
  const CombustorOptions combustor;
  const std::vector<SyntheticFrame> frames = MakeInspectionPass("db1", options, combustor);
  ASSERT_EQ(frames.size(), 120u);
  EXPECT_EQ(frames[0].name, "db1/000000.png");
  EXPECT_EQ(frames[119].name, "db1/000119.png");
  EXPECT_NEAR(RingAngleDeg(frames[0].cam_from_world), options.start_angle_deg, 1e-6);
  EXPECT_NEAR(RingAngleDeg(frames[119].cam_from_world), options.start_angle_deg + 90.0, 1e-6);
  double previous = RingAngleDeg(frames[0].cam_from_world);
  for (const SyntheticFrame& frame : frames) {
    const Eigen::Vector3d center = ProjectionCenter(frame.cam_from_world);
    const double radius = std::hypot(center.x(), center.y());
    EXPECT_NEAR(radius, options.radius_mm, options.radius_wobble_mm + 1e-9);
    EXPECT_NEAR(center.z(), options.height_mm, options.height_wobble_mm + 1e-9);
    const double angle = RingAngleDeg(frame.cam_from_world);
    EXPECT_GE(angle, previous - 1e-9);  // never backwards
    EXPECT_LT(angle - previous, 3.0);   // no jumps
    previous = angle;
    ASSERT_EQ(frame.exposure_cam_from_world.size(), static_cast<size_t>(options.exposure_samples));
    // Mid-exposure: the exposure poses straddle the frame's pose.
    const Eigen::Vector3d first = ProjectionCenter(frame.exposure_cam_from_world.front());
    const Eigen::Vector3d last = ProjectionCenter(frame.exposure_cam_from_world.back());
    EXPECT_NEAR(((first + last) / 2.0 - center).norm(), 0.0, 0.01);
  }
  // The view: yaw from the direction of travel towards the outer liner.
  const Rigid3d& pose = frames[60].cam_from_world;
  const Eigen::Vector3d forward = pose.rotation.inverse() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d center = ProjectionCenter(pose);
  const Eigen::Vector3d radial = Eigen::Vector3d(center.x(), center.y(), 0.0).normalized();
  EXPECT_GT(forward.dot(radial), 0.0);  // yaw 50: towards the outer liner
}

TEST(InspectionPass, OutAndBackReturnsAndPausesStop) {
  InspectionPassOptions options;
  options.num_frames = 300;
  options.sweep_deg = 60.0;
  options.out_and_back = 1;
  options.num_pauses = 2;
  options.pause_duration_s = 1.0;
  options.jitter_mm = 0.0;
  options.speed_variation = 0.0;
  const std::vector<SyntheticFrame> frames =
      MakeInspectionPass("query", options, CombustorOptions());
  EXPECT_NEAR(RingAngleDeg(frames.front().cam_from_world), options.start_angle_deg, 1e-6);
  EXPECT_NEAR(RingAngleDeg(frames.back().cam_from_world), options.start_angle_deg, 1e-6);
  double farthest = -180.0;
  int num_still = 0;
  for (size_t k = 0; k + 1 < frames.size(); ++k) {
    farthest = std::max(farthest, RingAngleDeg(frames[k].cam_from_world));
    const double step = std::abs(RingAngleDeg(frames[k + 1].cam_from_world) -
                                 RingAngleDeg(frames[k].cam_from_world));
    if (step < 1e-3) ++num_still;
  }
  EXPECT_NEAR(farthest, options.start_angle_deg + 60.0, 0.5);
  // Two stops of 1 s at 30 Hz: about 60 frames that do not travel.
  EXPECT_GT(num_still, 40);
  EXPECT_LT(num_still, 90);
}

// Elevation of the optical axis above the ring plane (deg).
double ViewPitchDeg(const Rigid3d& cam_from_world) {
  const Eigen::Vector3d forward = cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ();
  return std::asin(forward.z()) / kDegree;
}

TEST(InspectionPass, StopTurnsAndTiltsWithoutMoving) {
  InspectionPassOptions options;
  options.num_frames = 301;  // 10 s at 30 Hz; the one stop is at 5 +- 1 s
  options.sweep_deg = 60.0;
  options.pitch_deg = 40.0;
  options.pitch_wobble_deg = options.yaw_wobble_deg = options.roll_wobble_deg = 0.0;
  options.jitter_mm = options.jitter_deg = 0.0;
  options.num_pauses = 1;
  options.pause_duration_s = 3.0;
  options.pause_look_deg = 120.0;
  options.pause_pitch_deg = -40.0;
  const std::vector<SyntheticFrame> frames =
      MakeInspectionPass("query", options, CombustorOptions());
  // The frame that looks lowest is the middle of the stop.
  size_t lowest = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (ViewPitchDeg(frames[k].cam_from_world) < ViewPitchDeg(frames[lowest].cam_from_world)) {
      lowest = k;
    }
  }
  ASSERT_GT(lowest, 45u);
  ASSERT_LT(lowest + 45, frames.size());
  // Turn and tilt peak together at the middle (sampled at 30 Hz: within 0.1 deg).
  EXPECT_NEAR(ViewPitchDeg(frames[lowest].cam_from_world), 0.0, 0.1);
  const auto axis = [&](size_t k) {
    return (frames[k].cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ()).normalized();
  };
  const auto horizontal = [](Eigen::Vector3d v) {
    return Eigen::Vector3d(v.x(), v.y(), 0.0).normalized();
  };
  // 1.5 s before, the probe still looks up at 40 deg; the horizontal part of
  // its view turned by 120 deg, less the ring angle travelled meanwhile (none).
  const size_t before = lowest - 45;
  EXPECT_NEAR(ViewPitchDeg(frames[before].cam_from_world), 40.0, 0.5);
  const double turn_deg =
      std::acos(std::clamp(horizontal(axis(before)).dot(horizontal(axis(lowest))), -1.0, 1.0)) /
      kDegree;
  EXPECT_NEAR(turn_deg, 120.0, 1.0);
  // The camera centre stays put during the stop (the speed ramps down to
  // zero before it starts).
  for (size_t k = lowest - 44; k <= lowest + 44; ++k) {
    EXPECT_LT((ProjectionCenter(frames[k].cam_from_world) -
               ProjectionCenter(frames[lowest].cam_from_world))
                  .norm(),
              1e-6);
  }
}

TEST(InspectionPass, PortPitchOffsetTiltsBothEndsOnly) {
  InspectionPassOptions options;
  options.num_frames = 301;  // 10 s at 30 Hz
  options.pitch_deg = 50.0;
  options.pitch_wobble_deg = 0.0;
  options.jitter_deg = 0.0;
  options.initial_turn_s = 3.0;
  options.port_pitch_offset_deg = -40.0;
  const std::vector<SyntheticFrame> frames =
      MakeInspectionPass("query", options, CombustorOptions());
  // Full offset at the first and the last frame, none from 3 s in to 3 s
  // before the end (exact: the fade is a smoothstep that reaches 0).
  EXPECT_NEAR(ViewPitchDeg(frames.front().cam_from_world), 10.0, 1e-6);
  EXPECT_NEAR(ViewPitchDeg(frames.back().cam_from_world), 10.0, 1e-6);
  for (size_t k = 90; k <= 210; ++k) {
    EXPECT_NEAR(ViewPitchDeg(frames[k].cam_from_world), 50.0, 1e-6) << "frame " << k;
  }
}

TEST(InspectionPass, RefusesCamerasInsideWallsOrTube) {
  InspectionPassOptions options;
  options.num_frames = 50;
  options.radius_mm = 158.0;  // 2 mm from the outer liner
  EXPECT_THROW(MakeInspectionPass("db1", options, CombustorOptions()), Error);
  options = InspectionPassOptions();
  options.num_frames = 50;
  options.start_angle_deg = -5.0;
  options.sweep_deg = 10.0;
  options.radius_mm = 150.0;  // through the guide tube at 55 mm
  options.height_mm = 55.0;
  options.height_wobble_mm = 0.0;
  EXPECT_THROW(MakeInspectionPass("db1", options, CombustorOptions()), Error);
  options = InspectionPassOptions();
  options.num_frames = 10;
  options.num_pauses = 3;  // stops longer than the pass
  EXPECT_THROW(MakeInspectionPass("db1", options, CombustorOptions()), Error);
  options = InspectionPassOptions();
  options.exposure_samples = 0;
  EXPECT_THROW(MakeInspectionPass("db1", options, CombustorOptions()), Error);
  options = InspectionPassOptions();
  options.dash_speed_factor = 0.5;  // a dash is never slower
  EXPECT_THROW(MakeInspectionPass("db1", options, CombustorOptions()), Error);
}

// A dash: the probe covers more ring angle a frame inside it than just
// before it, its frames carry the dash's exposure poses, and a dash of no
// duration leaves every pose as it was.
TEST(InspectionPass, DashIsFastAndBlurred) {
  InspectionPassOptions options;
  options.num_frames = 120;  // 4 s at 30 Hz
  options.sweep_deg = 60.0;
  options.speed_variation = 0.0;
  options.jitter_mm = 0.0;
  options.jitter_deg = 0.0;
  const std::vector<SyntheticFrame> plain = MakeInspectionPass("db1", options, CombustorOptions());
  options.dash_start_s = 2.0;
  options.dash_speed_factor = 3.0;
  options.dash_exposure_s = 0.05;
  options.dash_exposure_samples = 8;
  const std::vector<SyntheticFrame> none = MakeInspectionPass("db1", options, CombustorOptions());
  for (size_t k = 0; k < plain.size(); ++k) {
    EXPECT_EQ(none[k].cam_from_world.translation, plain[k].cam_from_world.translation) << k;
    EXPECT_EQ(none[k].exposure_cam_from_world.size(), plain[k].exposure_cam_from_world.size());
  }
  options.dash_duration_s = 1.0;  // frames 60 to 90
  const std::vector<SyntheticFrame> dash = MakeInspectionPass("db1", options, CombustorOptions());
  const auto step_deg = [&](size_t k) {
    return RingAngleDeg(dash[k + 1].cam_from_world) - RingAngleDeg(dash[k].cam_from_world);
  };
  // Full speed inside (2.5 to 3 s), none of the ramp before 1.5 s: 3 times.
  EXPECT_NEAR(step_deg(80) / step_deg(30), 3.0, 0.05);
  EXPECT_NEAR(RingAngleDeg(dash.back().cam_from_world) - RingAngleDeg(dash[0].cam_from_world), 60.0,
              1e-6);
  EXPECT_EQ(dash[75].exposure_cam_from_world.size(), 8u);
  EXPECT_EQ(dash[40].exposure_cam_from_world.size(), 2u);  // the default exposure
  // The blur: its exposure poses span the 0.05 s shutter at 3 times the speed.
  const auto distance = [](const Rigid3d& a, const Rigid3d& b) {
    return (ProjectionCenter(a) - ProjectionCenter(b)).norm();
  };
  EXPECT_GT(
      distance(dash[75].exposure_cam_from_world.front(), dash[75].exposure_cam_from_world.back()),
      distance(dash[75].cam_from_world, dash[76].cam_from_world));
}

TEST(InspectionPass, SameSeedSamePath) {
  InspectionPassOptions options;
  options.num_frames = 40;
  const auto a = MakeInspectionPass("db1", options, CombustorOptions());
  const auto b = MakeInspectionPass("db1", options, CombustorOptions());
  options.seed = 2;
  const auto c = MakeInspectionPass("db1", options, CombustorOptions());
  double difference = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].cam_from_world.translation, b[k].cam_from_world.translation);
    EXPECT_EQ(a[k].cam_from_world.rotation.coeffs(), b[k].cam_from_world.rotation.coeffs());
    difference += (a[k].cam_from_world.translation - c[k].cam_from_world.translation).norm();
  }
  EXPECT_GT(difference, 1.0);
}

}  // namespace
}  // namespace anchorloc
