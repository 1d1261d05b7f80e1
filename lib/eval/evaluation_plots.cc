#include "eval/evaluation_plots.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>
#include <Eigen/Eigenvalues>

#include "eval/evaluation_report.h"
#include "eval/plot.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

constexpr Color kTruthColor = {0.62, 0.62, 0.62, 1.0};
constexpr Color kTextColor = {0, 0, 0, 1};
constexpr Color kThresholdColor = {0.3, 0.3, 0.3, 1.0};

// Margins around a panel, in pixels: room for tick labels, axis labels, title.
constexpr double kMarginLeft = 90;
constexpr double kMarginRight = 30;
constexpr double kMarginTop = 40;
constexpr double kMarginBottom = 62;

// Flips an axis so that its largest-magnitude component is positive.
Eigen::Vector3d CanonicalSign(const Eigen::Vector3d& axis) {
  Eigen::Index largest = 0;
  axis.cwiseAbs().maxCoeff(&largest);
  return axis[largest] < 0 ? Eigen::Vector3d(-axis) : axis;
}

// The log-axis range that holds the thresholds and the measured errors; tiny
// errors (below a thousandth of the smallest threshold) sit on the bottom edge.
AxisScale ErrorAxis(const std::vector<EstimateEvaluation>& evaluations,
                    const EvaluationOptions& options) {
  double low = options.thresholds_mm.front();
  double high = options.thresholds_mm.back();
  for (const EstimateEvaluation& evaluation : evaluations) {
    for (const FrameEvaluation& frame : evaluation.frames) {
      if (std::isnan(frame.position_error_mm)) continue;
      if (frame.position_error_mm > 0) low = std::min(low, frame.position_error_mm);
      high = std::max(high, frame.position_error_mm);
    }
  }
  low = std::max(low, 1e-3 * options.thresholds_mm.front());
  AxisScale axis;
  axis.log = true;
  axis.min = std::pow(10.0, std::floor(std::log10(low) + 1e-9));
  axis.max = std::pow(10.0, std::ceil(std::log10(high) - 1e-9));
  if (axis.max <= axis.min) axis.max = 10 * axis.min;
  return axis;
}

double ClampToAxis(double value, const AxisScale& axis) {
  return std::clamp(value, axis.min, axis.max);
}

// The label of a log error axis; says so when tiny errors sit on its edge.
std::string ErrorAxisLabel(const std::vector<EstimateEvaluation>& evaluations,
                           const AxisScale& axis) {
  bool clamped = false;
  for (const EstimateEvaluation& evaluation : evaluations) {
    for (const FrameEvaluation& frame : evaluation.frames) {
      clamped = clamped || frame.position_error_mm < axis.min;
    }
  }
  const std::string label = "position error [mm] (log scale";
  if (!clamped) return label + ")";
  const std::string edge = FormatTickLabel(axis.min);
  return StrCat(label, "; below ", edge, " drawn at ", edge, ")");
}

std::string PanelLetter(size_t index) {
  return StrCat("(", static_cast<char>('a' + index % 26), ") ");
}

}  // namespace

bool PlotOptions::Check() const {
  CHECK_OPTION(top_view == "pca" || top_view == "xy" || top_view == "xz" || top_view == "yz",
               top_view, "be one of pca, xy, xz, yz");
  CHECK_OPTION_GE(panel_size_px, 100);
  CHECK_OPTION_LE(panel_size_px, 4000);
  return true;
}

TopView ComputeTopView(const std::vector<Eigen::Vector3d>& truth_centers, const std::string& mode,
                       double mm_per_unit) {
  TopView view;
  view.mm_per_unit = mm_per_unit;
  if (mode == "xy" || mode == "xz" || mode == "yz") {
    const int first = mode[0] - 'x';
    const int second = mode[1] - 'x';
    view.axes.setZero();
    view.axes(0, first) = 1;
    view.axes(1, second) = 1;
    view.x_label = StrCat(mode[0], " [mm]");
    view.y_label = StrCat(mode[1], " [mm]");
    return view;
  }
  if (mode != "pca") ThrowError("top view '", mode, "' is not one of pca, xy, xz, yz");
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& center : truth_centers) centroid += center;
  if (!truth_centers.empty()) centroid /= static_cast<double>(truth_centers.size());
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& center : truth_centers) {
    covariance += (center - centroid) * (center - centroid).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  // Eigenvalues ascend: the two largest span the plane the trajectory lies in.
  view.axes.row(0) = CanonicalSign(solver.eigenvectors().col(2)).transpose();
  view.axes.row(1) = CanonicalSign(solver.eigenvectors().col(1)).transpose();
  view.origin = centroid;
  view.x_label = "principal axis 1 [mm]";
  view.y_label = "principal axis 2 [mm]";
  return view;
}

void WriteTrajectoryPlot(const Trajectory& truth,
                         const std::vector<EstimateEvaluation>& evaluations,
                         const EvaluationOptions& options, const PlotOptions& plot_options,
                         const std::filesystem::path& path) {
  CHECK(!evaluations.empty());
  // The truth path in evaluation order (every estimate shares the frame list).
  std::vector<Eigen::Vector3d> truth_centers;
  for (const FrameEvaluation& frame : evaluations.front().frames) {
    if (frame.has_truth) truth_centers.push_back(ProjectionCenter(*truth.Find(frame.name)));
  }
  const TopView view = ComputeTopView(truth_centers, plot_options.top_view, options.mm_per_unit);
  std::vector<Eigen::Vector2d> truth_points;
  for (const Eigen::Vector3d& center : truth_centers) truth_points.push_back(view.Project(center));

  // Equal scales on both axes; limits from the truth so that gross outliers
  // do not shrink the trajectory to a dot.
  Eigen::Vector2d low(-1, -1);
  Eigen::Vector2d high(1, 1);
  if (!truth_points.empty()) {
    low = high = truth_points.front();
    for (const Eigen::Vector2d& p : truth_points) {
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
    }
  }
  Eigen::Vector2d span = high - low;
  const double largest = std::max({span.x(), span.y(), 1e-9});
  const Eigen::Vector2d middle = 0.5 * (low + high);
  span = span.cwiseMax(Eigen::Vector2d::Constant(0.3 * largest)) +
         Eigen::Vector2d::Constant(0.12 * largest);
  const double px_per_mm = plot_options.panel_size_px / std::max(span.x(), span.y());
  const double panel_width = span.x() * px_per_mm;
  const double panel_height = span.y() * px_per_mm;

  const size_t num_columns = std::min<size_t>(evaluations.size(), 3);
  const size_t num_rows = (evaluations.size() + num_columns - 1) / num_columns;
  const double cell_width = kMarginLeft + panel_width + kMarginRight;
  const double cell_height = kMarginTop + panel_height + kMarginBottom;
  constexpr double kColorBarArea = 150;
  Canvas canvas(static_cast<int>(num_columns * cell_width + kColorBarArea),
                static_cast<int>(num_rows * cell_height + 10));

  const double max_error = options.thresholds_mm.back();
  for (size_t e = 0; e < evaluations.size(); ++e) {
    const EstimateEvaluation& evaluation = evaluations[e];
    PlotPanel panel;
    panel.left = (e % num_columns) * cell_width + kMarginLeft;
    panel.top = (e / num_columns) * cell_height + kMarginTop;
    panel.width = panel_width;
    panel.height = panel_height;
    panel.x = {middle.x() - span.x() / 2, middle.x() + span.x() / 2, false};
    panel.y = {middle.y() - span.y() / 2, middle.y() + span.y() / 2, false};
    std::string title = StrCat(PanelLetter(e), evaluation.label, " (",
                               FormatCount(evaluation.summary.num_registered), " cameras)");
    if (!evaluation.alignment.success) title += ", not aligned";
    DrawPanelAxes(canvas, panel, view.x_label, view.y_label, title);

    canvas.ClipRect(panel.left, panel.top, panel.width, panel.height);
    std::vector<Eigen::Vector2d> truth_pixels;
    for (const Eigen::Vector2d& p : truth_points)
      truth_pixels.push_back(panel.ToPixel(p.x(), p.y()));
    canvas.SetColor(kTruthColor);
    canvas.SetLineWidth(1.5);
    canvas.Polyline(truth_pixels);
    for (const Eigen::Vector2d& p : truth_pixels) canvas.FillCircle(p.x(), p.y(), 1.6);

    // Largest errors drawn last so that they stay visible on top.
    std::vector<const FrameEvaluation*> measured;
    for (const FrameEvaluation& frame : evaluation.frames) {
      if (!std::isnan(frame.position_error_mm)) measured.push_back(&frame);
    }
    std::stable_sort(measured.begin(), measured.end(), [](const auto* a, const auto* b) {
      return a->position_error_mm < b->position_error_mm;
    });
    size_t num_outside = 0;
    const Eigen::Vector2d panel_center(panel.left + panel.width / 2, panel.top + panel.height / 2);
    for (const FrameEvaluation* frame : measured) {
      const Eigen::Vector2d point = view.Project(frame->aligned_center);
      const Eigen::Vector2d pixel = panel.ToPixel(point.x(), point.y());
      canvas.SetColor(ErrorColor(frame->position_error_mm, max_error));
      if (panel.Contains(pixel)) {
        canvas.FillCircle(pixel.x(), pixel.y(), 3.0);
        continue;
      }
      // Out of view: an arrow on the border, pointing towards the camera.
      ++num_outside;
      const Eigen::Vector2d direction = pixel - panel_center;
      const double t = std::min(std::abs(0.5 * panel.width / direction.x()),
                                std::abs(0.5 * panel.height / direction.y()));
      const Eigen::Vector2d border = panel_center + t * direction;
      canvas.FillArrowHead(border.x() - 9 * direction.normalized().x(),
                           border.y() - 9 * direction.normalized().y(), direction, 9);
    }
    canvas.ResetClip();
    canvas.SetColor(kTextColor);
    if (num_outside > 0) {
      canvas.Text(StrCat(FormatCount(num_outside), " outside the view (arrows)"), panel.left + 6,
                  panel.top + panel.height - 6, 11, TextAlign::kStart, TextAlign::kEnd);
    }
  }
  const double bar_top = kMarginTop;
  const double bar_height = std::min(panel_height, 360.0);
  DrawColorBar(canvas, num_columns * cell_width + 10, bar_top, 18, bar_height, max_error,
               "position error [mm]");
  canvas.SetColor(kTruthColor);
  canvas.SetLineWidth(1.5);
  const double legend_y = bar_top + bar_height + 24;
  canvas.Line(num_columns * cell_width + 10, legend_y, num_columns * cell_width + 34, legend_y);
  canvas.SetColor(kTextColor);
  canvas.Text("truth", num_columns * cell_width + 40, legend_y, 12, TextAlign::kStart,
              TextAlign::kCenter);
  canvas.WritePng(path);
}

void WriteErrorByFramePlot(const std::vector<EstimateEvaluation>& evaluations,
                           const EvaluationOptions& options, const std::filesystem::path& path) {
  CHECK(!evaluations.empty());
  const size_t num_frames = evaluations.front().frames.size();
  constexpr double kPanelWidth = 820;
  constexpr double kPanelHeight = 380;
  constexpr double kStripRow = 16;
  const double strip_height = kStripRow * evaluations.size() + 6;
  double label_width = 0;
  {
    Canvas measure(10, 10);
    for (const EstimateEvaluation& evaluation : evaluations) {
      label_width = std::max(label_width, measure.TextWidth(evaluation.label, 11));
    }
  }
  const double left = std::max(kMarginLeft, label_width + 20);
  std::vector<std::string> labels;
  std::vector<Color> colors;
  for (size_t e = 0; e < evaluations.size(); ++e) {
    labels.push_back(evaluations[e].label);
    colors.push_back(SeriesColor(e));
  }
  const double legend_width = LegendWidth(labels);
  Canvas canvas(static_cast<int>(left + kPanelWidth + 20 + legend_width + 10),
                static_cast<int>(kMarginTop + kPanelHeight + 30 + strip_height + kMarginBottom));
  PlotPanel panel;
  panel.left = left;
  panel.top = kMarginTop;
  panel.width = kPanelWidth;
  panel.height = kPanelHeight;
  panel.x = {-0.5, std::max<double>(num_frames, 1) - 0.5, false};
  panel.y = ErrorAxis(evaluations, options);
  DrawPanelAxes(canvas, panel, "", ErrorAxisLabel(evaluations, panel.y),
                "Position error against frame index", AxesStyle{false, true});

  canvas.SetLineWidth(1.0);
  canvas.SetDash(6, 4);
  canvas.SetColor(kThresholdColor);
  for (const double threshold : options.thresholds_mm) {
    const double py = panel.ToPixel(0, threshold).y();
    canvas.Line(panel.left, py, panel.left + panel.width, py);
  }
  canvas.SetDash(0, 0);
  canvas.ClipRect(panel.left, panel.top, panel.width, panel.height);
  const double radius = num_frames > 2000 ? 1.5 : 2.2;
  for (size_t e = 0; e < evaluations.size(); ++e) {
    canvas.SetColor(SeriesColor(e));
    for (const FrameEvaluation& frame : evaluations[e].frames) {
      if (std::isnan(frame.position_error_mm)) continue;
      const Eigen::Vector2d pixel = panel.ToPixel(static_cast<double>(frame.frame_index),
                                                  ClampToAxis(frame.position_error_mm, panel.y));
      canvas.FillCircle(pixel.x(), pixel.y(), radius);
    }
  }
  canvas.ResetClip();
  // Threshold labels on top of the points, on a light box so they stay legible.
  for (const double threshold : options.thresholds_mm) {
    const std::string text = StrCat(FormatTickLabel(threshold), " mm");
    const double width = canvas.TextWidth(text, 11);
    const double x = panel.left + panel.width - 4;
    const double y = panel.ToPixel(0, threshold).y() - 3;
    canvas.SetColor({1, 1, 1, 0.85});
    canvas.FillRect(x - width - 2, y - 10, width + 4, 11);
    canvas.SetColor(kThresholdColor);
    canvas.Text(text, x, y, 11, TextAlign::kEnd, TextAlign::kEnd);
  }
  DrawLegend(canvas, panel.left + panel.width + 20, panel.top, labels, colors);

  // The strip: one row per estimate, a tick for every frame it lacks.
  PlotPanel strip = panel;
  strip.top = panel.top + panel.height + 30;
  strip.height = strip_height;
  strip.y = {0, 1, false};
  canvas.SetColor({1, 1, 1});
  canvas.FillRect(strip.left, strip.top, strip.width, strip.height);
  for (size_t e = 0; e < evaluations.size(); ++e) {
    const double row_top = strip.top + 3 + kStripRow * e;
    canvas.SetColor(SeriesColor(e));
    canvas.SetLineWidth(std::max(1.0, strip.width / std::max<double>(num_frames, 1)));
    for (const FrameEvaluation& frame : evaluations[e].frames) {
      if (frame.registered) continue;
      const double px = strip.ToPixel(static_cast<double>(frame.frame_index), 0).x();
      canvas.Line(px, row_top + 2, px, row_top + kStripRow - 2);
    }
    canvas.SetColor(kTextColor);
    canvas.Text(evaluations[e].label, strip.left - 8, row_top + kStripRow / 2, 11, TextAlign::kEnd,
                TextAlign::kCenter);
  }
  canvas.SetLineWidth(1.0);
  canvas.SetColor(kTextColor);
  canvas.Text("frames not registered:", strip.left, strip.top - 6, 12, TextAlign::kStart,
              TextAlign::kEnd);
  DrawPanelAxes(canvas, strip, "frame index", "", "", AxesStyle{true, false});
  canvas.WritePng(path);
}

void WriteCumulativeErrorPlot(const std::vector<EstimateEvaluation>& evaluations,
                              const EvaluationOptions& options, const std::filesystem::path& path) {
  CHECK(!evaluations.empty());
  constexpr double kPanelWidth = 620;
  constexpr double kPanelHeight = 400;
  std::vector<std::string> labels;
  std::vector<Color> colors;
  for (size_t e = 0; e < evaluations.size(); ++e) {
    labels.push_back(evaluations[e].label);
    colors.push_back(SeriesColor(e));
  }
  Canvas canvas(static_cast<int>(kMarginLeft + kPanelWidth + 20 + LegendWidth(labels) + 10),
                static_cast<int>(kMarginTop + kPanelHeight + kMarginBottom));
  PlotPanel panel;
  panel.left = kMarginLeft;
  panel.top = kMarginTop;
  panel.width = kPanelWidth;
  panel.height = kPanelHeight;
  panel.x = ErrorAxis(evaluations, options);
  panel.y = {0, 100, false};
  DrawPanelAxes(canvas, panel, ErrorAxisLabel(evaluations, panel.x), "frames within error [%]",
                "Cumulative position error");

  canvas.SetLineWidth(1.0);
  canvas.SetDash(6, 4);
  canvas.SetColor(kThresholdColor);
  for (const double threshold : options.thresholds_mm) {
    const double px = panel.ToPixel(threshold, 0).x();
    canvas.Line(px, panel.top, px, panel.top + panel.height);
  }
  canvas.SetDash(0, 0);
  canvas.ClipRect(panel.left, panel.top, panel.width, panel.height);
  canvas.SetLineWidth(2.0);
  for (size_t e = 0; e < evaluations.size(); ++e) {
    const EstimateEvaluation& evaluation = evaluations[e];
    std::vector<double> errors;
    for (const FrameEvaluation& frame : evaluation.frames) {
      if (!std::isnan(frame.position_error_mm)) errors.push_back(frame.position_error_mm);
    }
    std::sort(errors.begin(), errors.end());
    const double denominator = std::max<double>(evaluation.summary.num_with_truth, 1);
    // A step curve: flat until each sorted error, then up by one frame.
    std::vector<Eigen::Vector2d> points = {panel.ToPixel(panel.x.min, 0)};
    for (size_t k = 0; k < errors.size(); ++k) {
      const double x = ClampToAxis(errors[k], panel.x);
      points.push_back(panel.ToPixel(x, 100.0 * k / denominator));
      points.push_back(panel.ToPixel(x, 100.0 * (k + 1) / denominator));
    }
    points.push_back(panel.ToPixel(panel.x.max, 100.0 * errors.size() / denominator));
    canvas.SetColor(SeriesColor(e));
    canvas.Polyline(points);
  }
  canvas.ResetClip();
  // Threshold labels: vertical, reading upwards from below the top edge,
  // right of their line, on a light box above the curves.
  for (const double threshold : options.thresholds_mm) {
    const std::string text = StrCat(FormatTickLabel(threshold), " mm");
    const double px = panel.ToPixel(threshold, 0).x();
    canvas.SetColor({1, 1, 1, 0.85});
    canvas.FillRect(px + 2, panel.top + 2, 11, canvas.TextWidth(text, 11) + 4);
    canvas.SetColor(kThresholdColor);
    canvas.Text(text, px + 3, panel.top + 4, 11, TextAlign::kEnd, TextAlign::kStart,
                /*vertical=*/true);
  }
  DrawLegend(canvas, panel.left + panel.width + 20, panel.top, labels, colors);
  canvas.WritePng(path);
}

}  // namespace anchorloc
