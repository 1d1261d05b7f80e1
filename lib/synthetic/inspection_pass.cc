#include "synthetic/inspection_pass.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "synthetic/random.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

constexpr double kDegree = M_PI / 180.0;
constexpr double kPauseRampS = 0.5;  // speed ramps down to a stop and up again over this

// Smooth noise in [-1, 1]: three sines of random phase at about `frequency`
// (Hz) and its harmonics, amplitudes 1, 1/2, 1/4 (a cheap 1D fBm that is a
// closed-form function of t, so any exposure instant can be evaluated).
class SmoothNoise {
 public:
  SmoothNoise(uint64_t seed, double frequency) {
    KeyedRandom random(seed);
    double ratio = 1.0;
    for (int k = 0; k < 3; ++k) {
      frequencies_[k] = frequency * ratio * (0.8 + 0.4 * random.Uniform());
      phases_[k] = 2.0 * M_PI * random.Uniform();
      ratio *= 2.1;
    }
  }
  double operator()(double t) const {
    double sum = 0.0;
    double amplitude = 1.0;
    for (int k = 0; k < 3; ++k, amplitude *= 0.5) {
      sum += amplitude * std::sin(2.0 * M_PI * frequencies_[k] * t + phases_[k]);
    }
    return sum / 1.75;
  }

 private:
  double frequencies_[3];
  double phases_[3];
};

double SmoothStep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// Everything a pass's pose at time t depends on, precomputed once.
class PassPath {
 public:
  PassPath(const InspectionPassOptions& options, const CombustorOptions& combustor)
      : options_(options),
        combustor_(combustor),
        duration_s_(std::max(1, options.num_frames - 1) / options.frame_rate_hz),
        radius_noise_(HashCombine(options.seed, 1), options.wobble_cycles / duration_s_),
        height_noise_(HashCombine(options.seed, 2), options.wobble_cycles / duration_s_),
        yaw_noise_(HashCombine(options.seed, 3), 1.3 * options.wobble_cycles / duration_s_),
        pitch_noise_(HashCombine(options.seed, 4), 1.1 * options.wobble_cycles / duration_s_),
        roll_noise_(HashCombine(options.seed, 5), 0.9 * options.wobble_cycles / duration_s_),
        speed_noise_(HashCombine(options.seed, 6), 2.0 * options.wobble_cycles / duration_s_) {
    for (int k = 0; k < 6; ++k) {
      jitter_.emplace_back(HashCombine(options.seed, 10 + k), options.jitter_hz);
    }
    KeyedRandom random(HashCombine(options.seed, 20));
    for (int k = 0; k < options.num_pauses; ++k) {
      const double slot = duration_s_ / options.num_pauses;
      pause_times_.push_back(slot * (k + 0.5 + 0.2 * (random.Uniform() - 0.5)));
      pause_sides_.push_back(random.Uniform() < 0.5 ? -1.0 : 1.0);
    }
    TabulateProgress();
  }

  Rigid3d CamFromWorld(double t) const {
    const double progress = Progress(t);
    const double s = options_.out_and_back != 0 ? 1.0 - std::abs(1.0 - 2.0 * progress) : progress;
    const double angle = (options_.start_angle_deg + options_.sweep_deg * s) * kDegree;
    const Eigen::Vector3d radial(std::cos(angle), std::sin(angle), 0.0);
    const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d travel =
        (options_.sweep_deg >= 0.0 ? 1.0 : -1.0) * axis.cross(radial);  // ring tangent
    // The offsets wander with the distance travelled, not with time: during
    // a stop the probe turns but its tip stays where it is.
    const double travel_s = progress * duration_s_;
    const double radius = options_.radius_mm + options_.radius_wobble_mm * radius_noise_(travel_s);
    const double height = options_.height_mm + options_.height_wobble_mm * height_noise_(travel_s);
    const Eigen::Vector3d jitter(jitter_[0](t), jitter_[1](t), jitter_[2](t));
    const Eigen::Vector3d eye = radius * radial + height * axis + options_.jitter_mm * jitter;
    double look = 0.0;
    double tilt = 0.0;
    for (size_t k = 0; k < pause_times_.size(); ++k) {
      // Inside a stop the probe turns to one side (and tilts) and back once.
      const double local = (t - pause_times_[k]) / options_.pause_duration_s + 0.5;
      if (local > 0.0 && local < 1.0) {
        const double turn = std::sin(M_PI * local) * std::sin(M_PI * local);
        look += pause_sides_[k] * options_.pause_look_deg * turn;
        tilt += options_.pause_pitch_deg * turn;
      }
    }
    look += options_.initial_yaw_offset_deg *
            SmoothStep(1.0 - std::max(0.0, t) / options_.initial_turn_s);
    const double yaw = (options_.yaw_deg + options_.yaw_wobble_deg * yaw_noise_(t) + look +
                        options_.jitter_deg * jitter_[3](t)) *
                       kDegree;
    tilt += options_.port_pitch_offset_deg *
            (SmoothStep(1.0 - std::max(0.0, t) / options_.initial_turn_s) +
             SmoothStep(1.0 - std::max(0.0, duration_s_ - t) / options_.initial_turn_s));
    const double pitch = (options_.pitch_deg + options_.pitch_wobble_deg * pitch_noise_(t) + tilt +
                          options_.jitter_deg * jitter_[4](t)) *
                         kDegree;
    const double roll =
        (options_.roll_wobble_deg * roll_noise_(t) + options_.jitter_deg * jitter_[5](t)) * kDegree;
    const Eigen::Vector3d direction =
        std::cos(pitch) * (std::cos(yaw) * travel + std::sin(yaw) * radial) +
        std::sin(pitch) * axis;
    const Rigid3d look_at = LookAt(eye, eye + direction, axis);
    const Rigid3d rolled(Eigen::Quaterniond(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ())),
                         Eigen::Vector3d::Zero());
    return rolled * look_at;
  }

 private:
  // Speed relative to the mean, before normalization.
  double RelativeSpeed(double t) const {
    double speed = std::max(0.05, 1.0 + options_.speed_variation * speed_noise_(t));
    for (const double pause_time : pause_times_) {
      const double outside = std::abs(t - pause_time) - 0.5 * options_.pause_duration_s;
      speed *= SmoothStep(outside / kPauseRampS);
    }
    if (options_.dash_duration_s > 0.0) {
      const double half = 0.5 * options_.dash_duration_s;
      const double inside = half - std::abs(t - (options_.dash_start_s + half));
      speed *= 1.0 + (options_.dash_speed_factor - 1.0) * SmoothStep(inside / kPauseRampS + 1.0);
    }
    return speed;
  }

  // Progress s(t) in [0, 1] over [0, duration] by trapezoidal integration of
  // the speed on a fine grid; linear in between and beyond (exposures reach
  // past both ends).
  void TabulateProgress() {
    constexpr int kStepsPerFrame = 16;
    step_s_ = 1.0 / (options_.frame_rate_hz * kStepsPerFrame);
    const int num_steps = std::max(1, static_cast<int>(std::ceil(duration_s_ / step_s_)));
    step_s_ = duration_s_ / num_steps;
    progress_.assign(num_steps + 1, 0.0);
    for (int k = 1; k <= num_steps; ++k) {
      progress_[k] =
          progress_[k - 1] +
          0.5 * step_s_ * (RelativeSpeed((k - 1) * step_s_) + RelativeSpeed(k * step_s_));
    }
    const double total = progress_.back();
    for (double& value : progress_) value /= total;
  }

  double Progress(double t) const {
    const int last = static_cast<int>(progress_.size()) - 1;
    const double x = t / step_s_;
    const int k = std::clamp(static_cast<int>(std::floor(x)), 0, last - 1);
    const double slope = (progress_[k + 1] - progress_[k]);
    return progress_[k] + (x - k) * slope;
  }

  InspectionPassOptions options_;
  CombustorOptions combustor_;
  double duration_s_;
  SmoothNoise radius_noise_, height_noise_, yaw_noise_, pitch_noise_, roll_noise_, speed_noise_;
  std::vector<SmoothNoise> jitter_;
  std::vector<double> pause_times_;
  std::vector<double> pause_sides_;
  double step_s_ = 1.0;
  std::vector<double> progress_;
};

// Distance from a point to the segment [a, b].
double DistanceToSegment(const Eigen::Vector3d& point, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double s = std::clamp((point - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (point - (a + s * ab)).norm();
}

}  // namespace

bool InspectionPassOptions::Check() const {
  CHECK_OPTION_GE(num_frames, 1);
  CHECK_OPTION_GT(frame_rate_hz, 0.0);
  CHECK_OPTION(out_and_back == 0 || out_and_back == 1, out_and_back, "be 0 or 1");
  CHECK_OPTION_GE(radius_wobble_mm, 0.0);
  CHECK_OPTION_GE(height_wobble_mm, 0.0);
  CHECK_OPTION_GE(wobble_cycles, 0.0);
  CHECK_OPTION(std::abs(pitch_deg) < 75.0, pitch_deg, "be within (-75, 75) degrees");
  CHECK_OPTION(std::abs(pitch_deg + pause_pitch_deg) < 75.0, pause_pitch_deg,
               "keep pitch_deg + pause_pitch_deg within (-75, 75) degrees");
  CHECK_OPTION(std::abs(pitch_deg + port_pitch_offset_deg) < 75.0, port_pitch_offset_deg,
               "keep pitch_deg + port_pitch_offset_deg within (-75, 75) degrees");
  CHECK_OPTION_GE(speed_variation, 0.0);
  CHECK_OPTION_LT(speed_variation, 1.0);
  CHECK_OPTION_GE(num_pauses, 0);
  CHECK_OPTION_GT(pause_duration_s, 0.0);
  CHECK_OPTION_GT(initial_turn_s, 0.0);
  CHECK_OPTION_GE(jitter_mm, 0.0);
  CHECK_OPTION_GE(jitter_deg, 0.0);
  CHECK_OPTION_GT(jitter_hz, 0.0);
  CHECK_OPTION_GE(exposure_s, 0.0);
  CHECK_OPTION_GE(exposure_samples, 1);
  CHECK_OPTION_LE(exposure_samples, 16);
  CHECK_OPTION_GE(wall_margin_mm, 0.0);
  CHECK_OPTION_GE(dash_start_s, 0.0);
  CHECK_OPTION_GE(dash_duration_s, 0.0);
  CHECK_OPTION_GE(dash_speed_factor, 1.0);
  CHECK_OPTION_GE(dash_exposure_s, 0.0);
  CHECK_OPTION_GE(dash_exposure_samples, 1);
  CHECK_OPTION_LE(dash_exposure_samples, 16);
  return true;
}

CameraTrajectory MakeInspectionTrajectory(const InspectionPassOptions& options,
                                          const CombustorOptions& combustor) {
  ThrowIfInvalid(options, "InspectionPassOptions");
  const double duration_s = std::max(1, options.num_frames - 1) / options.frame_rate_hz;
  if (options.num_pauses * (options.pause_duration_s + 2.0 * kPauseRampS) > 0.8 * duration_s) {
    ThrowError("InspectionPassOptions: ", options.num_pauses, " stops of ",
               options.pause_duration_s, " s do not fit in a pass of ", duration_s, " s");
  }
  const auto path = std::make_shared<const PassPath>(options, combustor);
  return [path](double t) { return path->CamFromWorld(t); };
}

std::vector<SyntheticFrame> MakeInspectionPass(const std::string& name,
                                               const InspectionPassOptions& options,
                                               const CombustorOptions& combustor) {
  const CameraTrajectory trajectory = MakeInspectionTrajectory(options, combustor);
  const double port_angle = combustor.port_angle_deg * kDegree;
  const Eigen::Vector3d port_radial(std::cos(port_angle), std::sin(port_angle), 0.0);
  const Eigen::Vector3d tube_base =
      combustor.outer_radius_mm * port_radial + combustor.port_height_mm * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d tube_end = tube_base - combustor.probe_length_mm * port_radial;
  std::vector<SyntheticFrame> frames;
  for (int k = 0; k < options.num_frames; ++k) {
    const double t = k / options.frame_rate_hz;
    SyntheticFrame frame;
    char file_name[32];
    std::snprintf(file_name, sizeof(file_name), "%06d.png", k);
    frame.name = name + "/" + file_name;
    frame.cam_from_world = trajectory(t);
    const bool in_dash = options.dash_duration_s > 0.0 && t >= options.dash_start_s &&
                         t <= options.dash_start_s + options.dash_duration_s;
    const double exposure_s = in_dash ? options.dash_exposure_s : options.exposure_s;
    const int exposure_samples = in_dash ? options.dash_exposure_samples : options.exposure_samples;
    if (exposure_samples > 1) {
      frame.exposure_cam_from_world = ExposurePoses(trajectory, t, exposure_s, exposure_samples);
    }
    // Every exposure pose must keep its distance from the walls and the tube.
    std::vector<Rigid3d> poses = frame.exposure_cam_from_world;
    poses.push_back(frame.cam_from_world);
    for (const Rigid3d& pose : poses) {
      const Eigen::Vector3d eye = ProjectionCenter(pose);
      const double radius = std::hypot(eye.x(), eye.y());
      const double clearance =
          std::min({radius - combustor.inner_radius_mm, combustor.outer_radius_mm - radius, eye.z(),
                    combustor.height_mm - eye.z(),
                    DistanceToSegment(eye, tube_base, tube_end) - combustor.probe_radius_mm});
      if (clearance < options.wall_margin_mm) {
        ThrowError("pass ", name, " frame ", k, ": the camera at (", eye.transpose(), ") mm is ",
                   clearance, " mm from a wall or the probe tube (margin ", options.wall_margin_mm,
                   " mm); change its radius, height or wobble");
      }
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

}  // namespace anchorloc
