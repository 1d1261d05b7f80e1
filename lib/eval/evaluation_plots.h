// The evaluation's PNG plots: the trajectory seen from above with cameras
// coloured by position error (Fig. 4 of Taira et al.), the error against frame
// index, and the cumulative error curve.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "eval/trajectory.h"
#include "eval/trajectory_evaluation.h"

namespace anchorloc {

// How the plots look.
struct PlotOptions {
  // Plane of the top view: "pca" (the two main axes of the truth camera
  // centres, seen along the third), or "xy", "xz", "yz" of the truth world.
  std::string top_view = "pca";

  // Longer side of each trajectory panel, in pixels.
  int panel_size_px = 420;

  bool Check() const;
};

// A projection of world points (truth units) onto the plot plane in mm.
struct TopView {
  Eigen::Matrix<double, 2, 3> axes = Eigen::Matrix<double, 2, 3>::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double mm_per_unit = 1.0;
  std::string x_label;
  std::string y_label;
  Eigen::Vector2d Project(const Eigen::Vector3d& point) const {
    return mm_per_unit * (axes * (point - origin));
  }
};

// The top view for `mode` (PlotOptions::top_view) fitted to the truth centres.
// "pca" is centred on their centroid; the signs of its axes are fixed so
// that the result does not depend on the point order.
TopView ComputeTopView(const std::vector<Eigen::Vector3d>& truth_centers, const std::string& mode,
                       double mm_per_unit);

// Writes the top-view plot: one panel per estimate, the truth in grey, each
// measured camera coloured by position error on a 0 .. largest-threshold bar
// (beyond: red); cameras outside the truth's extent are drawn as arrows at the
// border. Throws anchorloc::Error if the PNG cannot be written.
void WriteTrajectoryPlot(const Trajectory& truth,
                         const std::vector<EstimateEvaluation>& evaluations,
                         const EvaluationOptions& options, const PlotOptions& plot_options,
                         const std::filesystem::path& path);

// Writes position error (log mm) against frame index, one colour per estimate,
// thresholds dashed, and a strip marking the frames each estimate lacks.
void WriteErrorByFramePlot(const std::vector<EstimateEvaluation>& evaluations,
                           const EvaluationOptions& options, const std::filesystem::path& path);

// Writes the share of frames with truth whose error is at most x, against x
// (log mm), one curve per estimate.
void WriteCumulativeErrorPlot(const std::vector<EstimateEvaluation>& evaluations,
                              const EvaluationOptions& options, const std::filesystem::path& path);

}  // namespace anchorloc
