#include "inspection/report_figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "eval/plot.h"
#include "geometry/rigid3.h"
#include "util/error.h"
#include "util/string.h"

namespace anchorloc {

const char* MethodColor(const FrameRecord& frame) {
  if (!frame.registered) return "#d62728";
  switch (frame.method) {
    case RegistrationMethod::kAnchor: return "#1f77b4";
    case RegistrationMethod::kForward: return "#2ca02c";
    case RegistrationMethod::kBackward: return "#17becf";
    case RegistrationMethod::kRetry: return "#bcbd22";
    case RegistrationMethod::kRelocalized: return "#ff7f0e";
    case RegistrationMethod::kSingleImage: return "#9467bd";
    case RegistrationMethod::kBridged: return "#8c564b";
    case RegistrationMethod::kNone: break;
  }
  return "#7f7f7f";
}

namespace {

Color HexColor(const char* hex) {
  unsigned r = 0, g = 0, b = 0;
  std::sscanf(hex, "#%02x%02x%02x", &r, &g, &b);
  return {r / 255.0, g / 255.0, b / 255.0, 1.0};
}

// The 95th percentile of the registered frames' inliers (at least 1): the
// top of the inlier colour scale.
double InlierScale(const ReportData& data) {
  std::vector<double> inliers;
  for (const ReportFrame& frame : data.frames) {
    if (frame.record.registered) inliers.push_back(frame.record.num_inliers);
  }
  if (inliers.empty()) return 1.0;
  std::sort(inliers.begin(), inliers.end());
  return std::max(1.0, inliers[static_cast<size_t>(0.95 * (inliers.size() - 1))]);
}

}  // namespace

void WriteOverviewFigure(const ReportData& data, const std::filesystem::path& path) {
  Canvas canvas(1000, 900);
  const auto view = [&](const Eigen::Vector3d& point) {
    const Eigen::Vector3d d = point - data.coverage.map_origin;
    return Eigen::Vector2d(d.dot(data.coverage.map_e1), d.dot(data.coverage.map_e2));
  };
  // Square axes over the points and cameras.
  Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector2d high = -low;
  const auto extend = [&](const Eigen::Vector3d& point) {
    const Eigen::Vector2d p = view(point);
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  };
  for (const point3D_t id : data.reference_points) extend(data.model.GetPoint3D(id).xyz);
  for (const ReportFrame& frame : data.frames) {
    if (frame.image_id != kInvalidImageId) extend(frame.center);
  }
  const double side = std::max((high - low).maxCoeff(), 1e-9) * 1.05;
  const Eigen::Vector2d middle = 0.5 * (low + high);
  PlotPanel panel;
  panel.left = 80;
  panel.top = 50;
  panel.width = 780;
  panel.height = 780;
  panel.x = {middle.x() - side / 2, middle.x() + side / 2};
  panel.y = {middle.y() - side / 2, middle.y() + side / 2};
  DrawPanelAxes(canvas, panel, "e1 (model units)", "e2 (model units)",
                "Reference (grey), reference cameras (blue), frames by inliers, marks (red)");
  canvas.ClipRect(panel.left, panel.top, panel.width, panel.height);
  const auto to_pixel = [&](const Eigen::Vector3d& point) {
    const Eigen::Vector2d q = view(point);
    return panel.ToPixel(q.x(), q.y());
  };
  const size_t stride = std::max<size_t>(1, data.reference_points.size() / 60000);
  canvas.SetColor({0.55, 0.55, 0.55, 0.5});
  for (size_t i = 0; i < data.reference_points.size(); i += stride) {
    const Eigen::Vector2d p = to_pixel(data.model.GetPoint3D(data.reference_points[i]).xyz);
    canvas.FillRect(p.x(), p.y(), 1.2, 1.2);
  }
  canvas.SetColor({0.35, 0.55, 0.9, 0.6});
  for (const image_t image_id : data.reference_images) {
    const Eigen::Vector2d p =
        to_pixel(ProjectionCenter(data.model.GetImage(image_id).cam_from_world));
    canvas.FillCircle(p.x(), p.y(), 2.0);
  }
  const double scale = InlierScale(data);
  canvas.SetLineWidth(1.5);
  const ReportFrame* previous = nullptr;
  for (const ReportFrame& frame : data.frames) {
    if (frame.image_id == kInvalidImageId) {
      previous = nullptr;
      continue;
    }
    const Eigen::Vector2d p = to_pixel(frame.center);
    canvas.SetColor(ColorMap(frame.record.num_inliers / scale));
    if (previous != nullptr) {
      const Eigen::Vector2d pq = to_pixel(previous->center);
      canvas.Line(pq.x(), pq.y(), p.x(), p.y());
    }
    canvas.FillCircle(p.x(), p.y(), 2.5);
    previous = &frame;
  }
  if (data.marks) {
    for (const LocatedLabel& label : data.marks->labels) {
      const Eigen::Vector2d p = to_pixel(label.point);
      canvas.SetColor({0.85, 0.1, 0.1, 1.0});
      canvas.FillCircle(p.x(), p.y(), 4.0);
      canvas.SetColor({0.4, 0.0, 0.0, 1.0});
      canvas.Text(label.label, p.x() + 6, p.y(), 11, TextAlign::kStart, TextAlign::kCenter);
    }
  }
  canvas.ResetClip();
  DrawColorBar(canvas, panel.left + panel.width + 30, panel.top + 40, 20, 400, scale, "inliers");
  canvas.WritePng(path);
}

void WriteTimelineFigure(const ReportData& data, const std::filesystem::path& path) {
  Canvas canvas(1200, 420);
  const size_t num_frames = std::max<size_t>(1, data.frames.size());
  PlotPanel inliers;
  inliers.left = 80;
  inliers.top = 150;
  inliers.width = 1000;
  inliers.height = 220;
  double max_inliers = 1.0;
  for (const ReportFrame& frame : data.frames) {
    max_inliers = std::max(max_inliers, static_cast<double>(frame.record.num_inliers));
  }
  inliers.x = {0.0, static_cast<double>(num_frames)};
  inliers.y = {0.0, max_inliers * 1.05};
  // The strip: one cell a frame.
  const double top = 60;
  const double height = 50;
  const double cell = inliers.width / num_frames;
  for (size_t i = 0; i < data.frames.size(); ++i) {
    canvas.SetColor(HexColor(MethodColor(data.frames[i].record)));
    canvas.FillRect(inliers.left + i * cell, top, std::max(cell, 1.0), height);
  }
  canvas.SetColor({0.2, 0.2, 0.2, 1.0});
  canvas.StrokeRect(inliers.left, top, inliers.width, height);
  size_t num_registered = 0;
  for (const ReportFrame& frame : data.frames) num_registered += frame.record.registered ? 1 : 0;
  canvas.Text(StrCat("Frames: ", num_registered, " of ", data.frames.size(),
                     " registered (colour: how; red: failed)"),
              inliers.left, 30, 15, TextAlign::kStart, TextAlign::kCenter, false, true);
  DrawPanelAxes(canvas, inliers, "frame (time order)", "inliers", "");
  canvas.SetColor({0.1, 0.1, 0.1, 1.0});
  canvas.SetLineWidth(1.2);
  std::vector<Eigen::Vector2d> line;
  for (size_t i = 0; i < data.frames.size(); ++i) {
    line.push_back(inliers.ToPixel(i + 0.5, data.frames[i].record.num_inliers));
  }
  canvas.Polyline(line);
  std::vector<std::string> labels;
  std::vector<Color> colors;
  for (const RegistrationMethod method :
       {RegistrationMethod::kAnchor, RegistrationMethod::kForward, RegistrationMethod::kBackward,
        RegistrationMethod::kRetry, RegistrationMethod::kRelocalized, RegistrationMethod::kBridged,
        RegistrationMethod::kSingleImage}) {
    FrameRecord record;
    record.registered = true;
    record.method = method;
    labels.push_back(RegistrationMethodName(method));
    colors.push_back(HexColor(MethodColor(record)));
  }
  labels.push_back("failed");
  colors.push_back(HexColor(MethodColor(FrameRecord())));
  DrawLegend(canvas, inliers.left + inliers.width - LegendWidth(labels), inliers.top + 8, labels,
             colors);
  canvas.WritePng(path);
}

void WriteCoverageFigure(const ReportData& data, const std::filesystem::path& path) {
  const Coverage& coverage = data.coverage;
  const int num_panels = std::max<int>(1, coverage.panels.size());
  const int panel_height = 220;
  Canvas canvas(1200, 90 + num_panels * (panel_height + 70));
  canvas.Text(StrCat("Coverage: ", FormatTickLabel(std::round(1000.0 * coverage.Fraction()) / 10.0),
                     "% of ", coverage.patches.size(),
                     " surface patches seen (green); unseen red, "
                     "numbered by area"),
              80, 30, 15, TextAlign::kStart, TextAlign::kCenter, false, true);
  for (int k = 0; k < static_cast<int>(coverage.panels.size()); ++k) {
    const CoveragePanel& sheet = coverage.panels[k];
    PlotPanel panel;
    panel.left = 80;
    panel.top = 70 + k * (panel_height + 70);
    panel.width = 1050;
    panel.height = panel_height;
    // The drawn columns: display_count from display_first.
    const double u_start = sheet.DisplayUStart();
    const double u_span = sheet.display_count * sheet.u_step;
    const auto column = [&](int u) { return sheet.DisplayColumn(u); };
    panel.x = {u_start, u_start + u_span};
    panel.y = {sheet.v_min, sheet.v_min + sheet.num_v * sheet.v_step};
    const bool ring = sheet.wraps;
    const bool end_face = StringStartsWith(sheet.name, "end");
    DrawPanelAxes(canvas, panel, ring ? "angle around the axis (deg)" : "u (model units)",
                  ring ? (end_face ? "radius" : "height") : "v (model units)", sheet.name);
    for (const CoveragePatch& patch : coverage.patches) {
      if (patch.panel != k || column(patch.u) >= sheet.display_count) continue;
      const double u0 = u_start + column(patch.u) * sheet.u_step;
      const Eigen::Vector2d a = panel.ToPixel(u0, sheet.v_min + (patch.v + 1) * sheet.v_step);
      const Eigen::Vector2d b =
          panel.ToPixel(u0 + sheet.u_step, sheet.v_min + patch.v * sheet.v_step);
      canvas.SetColor(patch.seen ? Color{0.2, 0.65, 0.3, 1.0} : Color{0.85, 0.15, 0.15, 1.0});
      canvas.FillRect(a.x(), a.y(), std::max(1.0, b.x() - a.x()), std::max(1.0, b.y() - a.y()));
    }
    // Number the five largest unseen regions of this panel at a cell of theirs.
    int numbered = 0;
    for (size_t r = 0; r < coverage.unseen.size() && numbered < 5; ++r) {
      const UnseenRegion& region = coverage.unseen[r];
      if (region.panel != k) continue;
      const CoveragePatch& patch = coverage.patches[region.patches[region.patches.size() / 2]];
      if (column(patch.u) >= sheet.display_count) continue;
      const Eigen::Vector2d p = panel.ToPixel(u_start + (column(patch.u) + 0.5) * sheet.u_step,
                                              sheet.v_min + (patch.v + 0.5) * sheet.v_step);
      canvas.SetColor({1, 1, 1, 1});
      canvas.Text(StrCat(r + 1), p.x(), p.y(), 12, TextAlign::kCenter, TextAlign::kCenter, false,
                  true);
      ++numbered;
    }
  }
  canvas.WritePng(path);
}

}  // namespace anchorloc
