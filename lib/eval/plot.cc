#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <cairo.h>

#include "util/error.h"

namespace anchorloc {
namespace {

constexpr const char* kFontFamily = "DejaVu Sans";
constexpr double kTickFontPx = 12;
constexpr double kLabelFontPx = 14;
constexpr double kTitleFontPx = 15;

}  // namespace

struct Canvas::Impl {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
};

Canvas::Canvas(int width_px, int height_px)
    : impl_(std::make_unique<Impl>()), width_px_(width_px), height_px_(height_px) {
  impl_->surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_px, height_px);
  if (cairo_surface_status(impl_->surface) != CAIRO_STATUS_SUCCESS) {
    ThrowError("cannot create a ", width_px, "x", height_px,
               " image: ", cairo_status_to_string(cairo_surface_status(impl_->surface)));
  }
  impl_->cr = cairo_create(impl_->surface);
  cairo_set_source_rgb(impl_->cr, 1, 1, 1);
  cairo_paint(impl_->cr);
  cairo_set_line_width(impl_->cr, 1.0);
  cairo_set_line_join(impl_->cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(impl_->cr, CAIRO_LINE_CAP_BUTT);
}

Canvas::~Canvas() {
  cairo_destroy(impl_->cr);
  cairo_surface_destroy(impl_->surface);
}

void Canvas::SetColor(const Color& color) {
  cairo_set_source_rgba(impl_->cr, color.r, color.g, color.b, color.a);
}

void Canvas::SetLineWidth(double width_px) { cairo_set_line_width(impl_->cr, width_px); }

void Canvas::SetDash(double on_px, double off_px) {
  if (on_px <= 0) {
    cairo_set_dash(impl_->cr, nullptr, 0, 0);
    return;
  }
  const double dashes[2] = {on_px, off_px};
  cairo_set_dash(impl_->cr, dashes, 2, 0);
}

void Canvas::Line(double x0, double y0, double x1, double y1) {
  cairo_move_to(impl_->cr, x0, y0);
  cairo_line_to(impl_->cr, x1, y1);
  cairo_stroke(impl_->cr);
}

void Canvas::Polyline(const std::vector<Eigen::Vector2d>& points) {
  if (points.size() < 2) return;
  cairo_move_to(impl_->cr, points[0].x(), points[0].y());
  for (size_t i = 1; i < points.size(); ++i) {
    cairo_line_to(impl_->cr, points[i].x(), points[i].y());
  }
  cairo_stroke(impl_->cr);
}

void Canvas::FillCircle(double x, double y, double radius_px) {
  cairo_new_sub_path(impl_->cr);
  cairo_arc(impl_->cr, x, y, radius_px, 0, 2 * M_PI);
  cairo_fill(impl_->cr);
}

void Canvas::StrokeCircle(double x, double y, double radius_px) {
  cairo_new_sub_path(impl_->cr);
  cairo_arc(impl_->cr, x, y, radius_px, 0, 2 * M_PI);
  cairo_stroke(impl_->cr);
}

void Canvas::FillRect(double x, double y, double width, double height) {
  cairo_rectangle(impl_->cr, x, y, width, height);
  cairo_fill(impl_->cr);
}

void Canvas::StrokeRect(double x, double y, double width, double height) {
  cairo_rectangle(impl_->cr, x, y, width, height);
  cairo_stroke(impl_->cr);
}

void Canvas::FillArrowHead(double x, double y, const Eigen::Vector2d& direction, double size_px) {
  const Eigen::Vector2d forward = direction.normalized();
  const Eigen::Vector2d side(-forward.y(), forward.x());
  const Eigen::Vector2d tip = Eigen::Vector2d(x, y) + forward * size_px;
  const Eigen::Vector2d base = Eigen::Vector2d(x, y);
  cairo_move_to(impl_->cr, tip.x(), tip.y());
  cairo_line_to(impl_->cr, base.x() + 0.6 * size_px * side.x(),
                base.y() + 0.6 * size_px * side.y());
  cairo_line_to(impl_->cr, base.x() - 0.6 * size_px * side.x(),
                base.y() - 0.6 * size_px * side.y());
  cairo_close_path(impl_->cr);
  cairo_fill(impl_->cr);
}

void Canvas::ClipRect(double x, double y, double width, double height) {
  cairo_reset_clip(impl_->cr);
  cairo_rectangle(impl_->cr, x, y, width, height);
  cairo_clip(impl_->cr);
}

void Canvas::ResetClip() { cairo_reset_clip(impl_->cr); }

void Canvas::Text(const std::string& text, double x, double y, double size_px, TextAlign horizontal,
                  TextAlign vertical_align, bool vertical, bool bold) {
  cairo_t* cr = impl_->cr;
  cairo_select_font_face(cr, kFontFamily, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_px);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  // Vertical placement uses the font's ascent so that labels of one row line
  // up whatever their letters.
  cairo_font_extents_t font;
  cairo_font_extents(cr, &font);
  double dx = 0;
  if (horizontal == TextAlign::kCenter) dx = -extents.x_advance / 2;
  if (horizontal == TextAlign::kEnd) dx = -extents.x_advance;
  double dy = 0;
  const double cap = 0.72 * size_px;
  if (vertical_align == TextAlign::kStart) dy = cap;
  if (vertical_align == TextAlign::kCenter) dy = cap / 2;
  cairo_save(cr);
  cairo_translate(cr, x, y);
  if (vertical) cairo_rotate(cr, -M_PI / 2);
  cairo_move_to(cr, dx, dy);
  cairo_show_text(cr, text.c_str());
  cairo_restore(cr);
  cairo_new_path(cr);
}

double Canvas::TextWidth(const std::string& text, double size_px, bool bold) {
  cairo_select_font_face(impl_->cr, kFontFamily, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(impl_->cr, size_px);
  cairo_text_extents_t extents;
  cairo_text_extents(impl_->cr, text.c_str(), &extents);
  return extents.x_advance;
}

void Canvas::WritePng(const std::filesystem::path& path) {
  cairo_surface_flush(impl_->surface);
  const cairo_status_t status = cairo_surface_write_to_png(impl_->surface, path.string().c_str());
  if (status != CAIRO_STATUS_SUCCESS) {
    ThrowError(path.string(), ": cannot write PNG: ", cairo_status_to_string(status));
  }
}

double AxisScale::ToUnit(double value) const {
  if (log) return (std::log10(value) - std::log10(min)) / (std::log10(max) - std::log10(min));
  return (value - min) / (max - min);
}

std::vector<double> AxisTicks(const AxisScale& scale, int max_count) {
  std::vector<double> ticks;
  if (scale.log) {
    const int first = static_cast<int>(std::ceil(std::log10(scale.min) - 1e-9));
    const int last = static_cast<int>(std::floor(std::log10(scale.max) + 1e-9));
    for (int k = first; k <= last; ++k) ticks.push_back(std::pow(10.0, k));
    return ticks;
  }
  const double span = scale.max - scale.min;
  if (!(span > 0) || max_count < 1) return ticks;
  const double raw_step = span / max_count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw_step)));
  double step = 10 * magnitude;
  for (const double factor : {1.0, 2.0, 5.0, 10.0}) {
    if (factor * magnitude >= raw_step) {
      step = factor * magnitude;
      break;
    }
  }
  const double first = std::ceil(scale.min / step - 1e-9) * step;
  for (double tick = first; tick <= scale.max + 1e-9 * step; tick += step) {
    ticks.push_back(std::abs(tick) < 1e-12 * step ? 0.0 : tick);
  }
  return ticks;
}

std::string FormatTickLabel(double value) {
  char buffer[64];
  for (int decimals = 0; decimals <= 9; ++decimals) {
    std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
    if (std::abs(std::atof(buffer) - value) <= 1e-9 * std::max(1.0, std::abs(value))) break;
  }
  return buffer;
}

Eigen::Vector2d PlotPanel::ToPixel(double x_value, double y_value) const {
  return Eigen::Vector2d(left + x.ToUnit(x_value) * width,
                         top + (1.0 - y.ToUnit(y_value)) * height);
}

bool PlotPanel::Contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= left - 1e-6 && pixel.x() <= left + width + 1e-6 && pixel.y() >= top - 1e-6 &&
         pixel.y() <= top + height + 1e-6;
}

void DrawPanelAxes(Canvas& canvas, const PlotPanel& panel, const std::string& x_label,
                   const std::string& y_label, const std::string& title, const AxesStyle& style) {
  const double right = panel.left + panel.width;
  const double bottom = panel.top + panel.height;
  const std::vector<double> x_ticks = AxisTicks(panel.x, std::max(2, int(panel.width / 70)));
  const std::vector<double> y_ticks = style.y_ticks
                                          ? AxisTicks(panel.y, std::max(2, int(panel.height / 45)))
                                          : std::vector<double>();
  canvas.SetLineWidth(1.0);
  canvas.SetColor({0.90, 0.90, 0.90});
  for (const double tick : x_ticks) {
    const double px = panel.ToPixel(tick, panel.y.log ? panel.y.min : 0).x();
    canvas.Line(px, panel.top, px, bottom);
  }
  for (const double tick : y_ticks) {
    const double py = panel.ToPixel(panel.x.log ? panel.x.min : 0, tick).y();
    canvas.Line(panel.left, py, right, py);
  }
  canvas.SetColor({0, 0, 0});
  canvas.StrokeRect(panel.left, panel.top, panel.width, panel.height);
  double widest_y_label = 0;
  for (const double tick : x_ticks) {
    const double px = panel.ToPixel(tick, panel.y.log ? panel.y.min : 0).x();
    canvas.Line(px, bottom, px, bottom + 5);
    if (!style.x_tick_labels) continue;
    canvas.Text(FormatTickLabel(tick), px, bottom + 8, kTickFontPx, TextAlign::kCenter,
                TextAlign::kStart);
  }
  for (const double tick : y_ticks) {
    const double py = panel.ToPixel(panel.x.log ? panel.x.min : 0, tick).y();
    const std::string label = FormatTickLabel(tick);
    canvas.Line(panel.left - 5, py, panel.left, py);
    canvas.Text(label, panel.left - 8, py, kTickFontPx, TextAlign::kEnd, TextAlign::kCenter);
    widest_y_label = std::max(widest_y_label, canvas.TextWidth(label, kTickFontPx));
  }
  if (!x_label.empty()) {
    canvas.Text(x_label, panel.left + panel.width / 2, bottom + 28, kLabelFontPx,
                TextAlign::kCenter, TextAlign::kStart);
  }
  canvas.Text(y_label, panel.left - 14 - widest_y_label, panel.top + panel.height / 2, kLabelFontPx,
              TextAlign::kCenter, TextAlign::kEnd, /*vertical=*/true);
  if (!title.empty()) {
    canvas.Text(title, panel.left + panel.width / 2, panel.top - 10, kTitleFontPx,
                TextAlign::kCenter, TextAlign::kEnd, false, /*bold=*/true);
  }
}

Color ColorMap(double t) {
  // Viridis sampled at nine evenly spaced points, interpolated linearly.
  static const double kViridis[9][3] = {{68, 1, 84},    {71, 45, 123},  {59, 82, 139},
                                        {44, 114, 142}, {33, 145, 140}, {40, 174, 128},
                                        {94, 201, 98},  {173, 220, 48}, {253, 231, 37}};
  t = std::clamp(std::isnan(t) ? 0.0 : t, 0.0, 1.0);
  const double position = t * 8;
  const int lower = std::min(7, static_cast<int>(position));
  const double w = position - lower;
  Color color;
  color.r = ((1 - w) * kViridis[lower][0] + w * kViridis[lower + 1][0]) / 255;
  color.g = ((1 - w) * kViridis[lower][1] + w * kViridis[lower + 1][1]) / 255;
  color.b = ((1 - w) * kViridis[lower][2] + w * kViridis[lower + 1][2]) / 255;
  return color;
}

Color ErrorColor(double value, double max_value) {
  if (value > max_value) return kOverflowColor;
  return ColorMap(value / max_value);
}

void DrawColorBar(Canvas& canvas, double left, double top, double width, double height,
                  double max_value, const std::string& label) {
  // The overflow box sits above the gradient, separated by a small gap.
  const double box = width;
  const double gap = 14;
  const double bar_top = top + box + gap;
  const double bar_height = height - box - gap;
  const int steps = std::max(1, static_cast<int>(bar_height));
  for (int i = 0; i < steps; ++i) {
    canvas.SetColor(ColorMap((i + 0.5) / steps));
    canvas.FillRect(left, bar_top + bar_height - (i + 1) * bar_height / steps, width,
                    bar_height / steps + 0.5);
  }
  canvas.SetColor(kOverflowColor);
  canvas.FillRect(left, top, width, box);
  canvas.SetColor({0, 0, 0});
  canvas.SetLineWidth(1.0);
  canvas.StrokeRect(left, bar_top, width, bar_height);
  canvas.StrokeRect(left, top, width, box);
  canvas.Text("> " + FormatTickLabel(max_value) + " mm (wrong)", left + width + 6, top + box / 2,
              kTickFontPx, TextAlign::kStart, TextAlign::kCenter);
  const AxisScale scale{0, max_value, false};
  double widest = 0;
  for (const double tick : AxisTicks(scale, std::max(2, int(bar_height / 40)))) {
    const double py = bar_top + bar_height * (1 - scale.ToUnit(tick));
    canvas.Line(left + width, py, left + width + 4, py);
    const std::string text = FormatTickLabel(tick);
    canvas.Text(text, left + width + 6, py, kTickFontPx, TextAlign::kStart, TextAlign::kCenter);
    widest = std::max(widest, canvas.TextWidth(text, kTickFontPx));
  }
  canvas.Text(label, left + width + 14 + widest, bar_top + bar_height / 2, kLabelFontPx,
              TextAlign::kCenter, TextAlign::kStart, /*vertical=*/true);
}

Color SeriesColor(size_t index) {
  static const int kPalette[10] = {0x4e79a7, 0xf28e2b, 0x59a14f, 0xb07aa1, 0xe15759,
                                   0x76b7b2, 0xedc948, 0xff9da7, 0x9c755f, 0xbab0ac};
  const int rgb = kPalette[index % 10];
  return {((rgb >> 16) & 0xff) / 255.0, ((rgb >> 8) & 0xff) / 255.0, (rgb & 0xff) / 255.0};
}

namespace {
constexpr double kLegendRow = 20;
constexpr double kLegendSwatch = 22;
}  // namespace

double LegendWidth(const std::vector<std::string>& labels) {
  Canvas measure(1, 1);
  double widest = 0;
  for (const std::string& label : labels) {
    widest = std::max(widest, measure.TextWidth(label, kTickFontPx));
  }
  return kLegendSwatch + widest + 24;
}

void DrawLegend(Canvas& canvas, double left, double top, const std::vector<std::string>& labels,
                const std::vector<Color>& colors) {
  if (labels.empty()) return;
  constexpr double kRow = kLegendRow;
  constexpr double kSwatch = kLegendSwatch;
  const double width = LegendWidth(labels);
  const double height = kRow * labels.size() + 8;
  canvas.SetColor({1, 1, 1, 0.9});
  canvas.FillRect(left, top, width, height);
  canvas.SetColor({0.4, 0.4, 0.4});
  canvas.SetLineWidth(1.0);
  canvas.StrokeRect(left, top, width, height);
  for (size_t i = 0; i < labels.size(); ++i) {
    const double y = top + 4 + kRow * (i + 0.5);
    canvas.SetColor(colors[i]);
    canvas.SetLineWidth(3.0);
    canvas.Line(left + 8, y, left + 8 + kSwatch, y);
    canvas.SetColor({0, 0, 0});
    canvas.Text(labels[i], left + 16 + kSwatch, y, kTickFontPx, TextAlign::kStart,
                TextAlign::kCenter);
  }
  canvas.SetLineWidth(1.0);
}

}  // namespace anchorloc
