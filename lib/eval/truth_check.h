// The ground truth checked against the images: a true pose must agree with the
// verified matches of its image, or every error measured against it is off.
#pragma once

#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "eval/trajectory.h"
#include "scene/camera.h"
#include "scene/feature_types.h"
#include "util/types.h"

namespace anchorloc {

class Database;
struct EstimateEvaluation;

struct TruthCheckOptions {
  // A frame disagrees with its images if even its best-agreeing verified pair
  // has a median Sampson error above this, pixels (correct poses of real
  // sequences give 0.1 to 0.3 px; a wrong rotation tens to thousands).
  double max_error_px = 2.0;
  // Pairs with fewer verified inlier matches than this are left out.
  int min_num_matches = 30;

  bool Check() const;
};

// One truth frame's pairs with the other truth frames.
struct FrameTruthCheck {
  std::string name;
  size_t num_pairs = 0;
  // The lowest median Sampson error over the frame's pairs, px, and the
  // partner frame of that pair.
  double best_pair_error_px = 0;
  std::string best_partner;
  // The median over the frame's pairs of each pair's median, px.
  double median_pair_error_px = 0;
  bool disagrees = false;
};

struct TruthCheck {
  // Truth frames with at least one usable pair, in the truth's order.
  std::vector<FrameTruthCheck> frames;
  size_t num_pairs = 0;
  double max_error_px = 0;  // the options' threshold

  std::vector<const FrameTruthCheck*> Disagreeing() const;
  // The median over frames of best_pair_error_px; 0 without frames.
  double MedianBestPairErrorPx() const;
};

// The verified matches of a database between images that are truth frames,
// read once for any number of checks.
struct TruthFrameMatches {
  struct Image {
    std::string frame_name;                  // the truth's name of the image
    Camera camera;                           // the database's
    std::vector<Eigen::Vector2d> keypoints;  // pixels
  };
  struct Pair {
    image_t image_id1 = 0;
    image_t image_id2 = 0;
    FeatureMatches inlier_matches;
  };
  // The images of at least one pair below.
  std::unordered_map<image_t, Image> images;
  std::vector<Pair> pairs;
};

// Reads the verified pairs of `database` whose two images are frames of
// `truth` (by name; by_base_name: by the name without folders), with those
// images' keypoints and cameras.
TruthFrameMatches ReadTruthFrameMatches(const Database& database, const Trajectory& truth,
                                        bool by_base_name);

// For every verified pair of `matches` (at least min_num_matches inliers):
// the median, over its inlier matches, of the Sampson distance to the
// epipolar geometry of the truth's relative pose (Hartley and Zisserman,
// Multiple View Geometry, 2nd ed., Sec. 11.4.3), measured in normalized
// coordinates and scaled by the pair's mean focal length. Pairs of
// coincident true centres are left out, and images that are not frames of
// `truth`. A frame in `truth_cameras` (by its truth name) is measured with
// that camera (a truth model's calibrated intrinsics), the others with the
// database's.
TruthCheck CheckTruthAgainstMatches(
    const TruthFrameMatches& matches, const Trajectory& truth, const TruthCheckOptions& options,
    const std::unordered_map<std::string, Camera>* truth_cameras = nullptr);
// The same, reading the matches from `database` (ReadTruthFrameMatches).
TruthCheck CheckTruthAgainstMatches(
    const Database& database, const Trajectory& truth, const TruthCheckOptions& options,
    bool by_base_name, const std::unordered_map<std::string, Camera>* truth_cameras = nullptr);

// An estimate's poses against the same matches as its truth. Where the
// images agree better with the estimated pose than with the true one, part
// of the error measured against the truth is the truth's own.
// One evaluated frame of an estimate against the matches.
struct FrameMatchCheck {
  std::string name;
  // The frame's median pair error (FrameTruthCheck::median_pair_error_px),
  // px, at the estimate's poses and at the true poses.
  double error_px = 0;
  double truth_error_px = 0;
};

struct EstimateMatchCheck {
  // The frames below, in the evaluation's order.
  std::vector<FrameMatchCheck> frames;
  // Evaluated frames the estimate registered (aligned, with truth) that have
  // a usable pair at both poses.
  size_t num_frames = 0;
  // The median over those frames of each frame's median pair error
  // (FrameTruthCheck::median_pair_error_px), px, at the estimate's poses and
  // at the true poses.
  double median_error_px = std::numeric_limits<double>::quiet_NaN();
  double truth_median_error_px = std::numeric_limits<double>::quiet_NaN();
  // Frames whose median pair error is lower at the estimated pose (by more
  // than 1e-9 px, rounding).
  size_t num_below_truth = 0;
};

// Checks `truth` with every frame that `estimate` holds at its pose there,
// aligned as `evaluation` (of `estimate`) was: the reference images too, so a
// reference of its own world frame (a mapper's) is checked as the estimate
// has it; the frames the estimate lacks at their true poses. Each frame is
// measured with its camera in `cameras` (by truth name; the estimate's
// calibration), else the database's, as in CheckTruthAgainstMatches. Each
// evaluated frame the estimate registered is compared with `truth_check`,
// the truth's own check of the same matches and options. Nothing is
// checked if the alignment failed.
EstimateMatchCheck CheckEstimateAgainstMatches(
    const TruthFrameMatches& matches, const Trajectory& truth, const TruthCheck& truth_check,
    const Trajectory& estimate, const EstimateEvaluation& evaluation,
    const TruthCheckOptions& options,
    const std::unordered_map<std::string, Camera>* cameras = nullptr);

}  // namespace anchorloc
