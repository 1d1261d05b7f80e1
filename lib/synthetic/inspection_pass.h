// Borescope passes around the combustor ring: a probe that enters at the
// insert point and travels around the annulus, with its own radial and
// height offsets, viewing direction, speed profile (including stops to look
// around) and hand jitter; poses over each exposure give motion blur.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synthetic/combustor_scene.h"
#include "synthetic/sequence.h"
#include "synthetic/trajectory.h"

namespace anchorloc {

struct InspectionPassOptions {
  int num_frames = 600;
  double frame_rate_hz = 30.0;
  // Ring angle (deg) of the first frame (the port is at CombustorOptions::
  // port_angle_deg) and the ring angle travelled over the pass (sign = direction).
  double start_angle_deg = -25.0;
  double sweep_deg = 385.0;
  // 1: go out by sweep_deg over the first half of the pass and come back to
  // the start (the probe is pulled out), still facing the outward direction.
  int out_and_back = 0;
  // Mean camera distance from the engine axis and height above the exit (mm),
  // with slow drifts of these amplitudes (mm), wobble_cycles cycles a pass.
  double radius_mm = 125.0;
  double height_mm = 35.0;
  double radius_wobble_mm = 5.0;
  double height_wobble_mm = 5.0;
  double wobble_cycles = 3.0;
  // Viewing direction: yaw from the outward direction of travel towards the outer
  // liner, pitch towards the dome (deg), with slow look-around amplitudes (deg).
  double yaw_deg = 50.0;
  double pitch_deg = 15.0;
  double yaw_wobble_deg = 15.0;
  double pitch_wobble_deg = 8.0;
  double roll_wobble_deg = 5.0;
  // A yaw offset (deg) at the first frame that fades out linearly over
  // initial_turn_s: the probe first looks at the port it came in by.
  double initial_yaw_offset_deg = 0.0;
  double initial_turn_s = 3.0;
  // A pitch offset (deg) at the first and the last frame that fades out over
  // initial_turn_s from each end: the probe looks down at the port as it
  // enters and again before it leaves.
  double port_pitch_offset_deg = 0.0;
  // Speed: relative variation in [0, 1) about the mean; num_pauses stops,
  // each pause_duration_s long, during which the probe turns pause_look_deg
  // (yaw) to one side and tilts by pause_pitch_deg, and back (looking around
  // without moving).
  double speed_variation = 0.15;
  int num_pauses = 0;
  double pause_duration_s = 2.0;
  double pause_look_deg = 40.0;
  double pause_pitch_deg = 0.0;
  // Hand jitter: amplitudes (mm, deg) of smooth noise at about jitter_hz.
  double jitter_mm = 0.05;
  double jitter_deg = 0.1;
  double jitter_hz = 3.0;
  // Shutter time (s) and the poses it is sampled at (1 = no motion blur).
  double exposure_s = 1.0 / 60.0;
  int exposure_samples = 2;
  // A dash: over [dash_start_s, dash_start_s + dash_duration_s] the probe is
  // pushed dash_speed_factor times as fast (ramping up over the 0.5 s before
  // and down over the 0.5 s after; the pass still covers sweep_deg, slower
  // elsewhere), and frames whose
  // mid-exposure lies in it are exposed dash_exposure_s at
  // dash_exposure_samples poses: a fast, blurred stretch where tracking
  // starves. dash_duration_s 0: none (the frames are those without it).
  double dash_start_s = 0.0;
  double dash_duration_s = 0.0;
  double dash_speed_factor = 1.0;
  double dash_exposure_s = 0.0;
  int dash_exposure_samples = 1;
  // Closest allowed distance (mm) from a camera centre to any wall or the probe tube.
  double wall_margin_mm = 6.0;
  // Seeds the drifts, stops and jitter.
  uint64_t seed = 1;
  bool Check() const;
};

// The continuous path of a pass: cam_from_world at time t (s, frame k at k / rate).
CameraTrajectory MakeInspectionTrajectory(const InspectionPassOptions& options,
                                          const CombustorOptions& combustor);

// Frames "<name>/000000.png", ... of a pass, with mid-exposure truth and
// exposure poses. Throws anchorloc::Error on invalid options or if a
// camera centre comes closer than wall_margin_mm to a wall or the probe tube.
std::vector<SyntheticFrame> MakeInspectionPass(const std::string& name,
                                               const InspectionPassOptions& options,
                                               const CombustorOptions& combustor);

}  // namespace anchorloc
