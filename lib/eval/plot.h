// A small 2D plotting toolkit over cairo (cairo stays inside plot.cc): a
// raster canvas written as PNG, linear and log axes with ticks and labels, a
// perceptual colour map with its colour bar, and legends.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace anchorloc {

// An RGBA colour with channels in [0, 1].
struct Color {
  double r = 0;
  double g = 0;
  double b = 0;
  double a = 1;
};

// Horizontal or vertical placement of text relative to its anchor point.
enum class TextAlign { kStart, kCenter, kEnd };

// A white raster image to draw on, in pixels with y pointing down.
class Canvas {
 public:
  Canvas(int width_px, int height_px);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  int width() const { return width_px_; }
  int height() const { return height_px_; }

  void SetColor(const Color& color);
  void SetLineWidth(double width_px);
  // Dashed strokes; on_px = 0 restores solid lines.
  void SetDash(double on_px, double off_px);

  void Line(double x0, double y0, double x1, double y1);
  void Polyline(const std::vector<Eigen::Vector2d>& points);
  void FillCircle(double x, double y, double radius_px);
  void StrokeCircle(double x, double y, double radius_px);
  void FillRect(double x, double y, double width, double height);
  void StrokeRect(double x, double y, double width, double height);
  // A filled triangle pointing from (x, y) along `direction` (an outward marker).
  void FillArrowHead(double x, double y, const Eigen::Vector2d& direction, double size_px);

  // Restricts drawing to a rectangle until ResetClip().
  void ClipRect(double x, double y, double width, double height);
  void ResetClip();

  // Draws text (sans-serif) anchored at (x, y); `vertical` rotates it by -90 degrees.
  void Text(const std::string& text, double x, double y, double size_px, TextAlign horizontal,
            TextAlign vertical_align, bool vertical = false, bool bold = false);
  double TextWidth(const std::string& text, double size_px, bool bold = false);

  // Writes the image; throws anchorloc::Error naming the file on failure.
  void WritePng(const std::filesystem::path& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int width_px_ = 0;
  int height_px_ = 0;
};

// Maps data values on one axis to [0, 1], linearly or by log10.
struct AxisScale {
  double min = 0;
  double max = 1;
  bool log = false;  // requires 0 < min < max
  double ToUnit(double value) const;
};

// Tick positions in [min, max]: "nice" steps (1, 2, 5 x 10^k) for a linear
// axis with at most about `max_count` ticks; decades for a log axis.
std::vector<double> AxisTicks(const AxisScale& scale, int max_count);

// A tick label: shortest of fixed notation that shows the value exactly at
// the tick step, e.g. 0.5, 10, 1000, 0.01.
std::string FormatTickLabel(double value);

// A plot area on a canvas with its two axes; y grows upwards.
struct PlotPanel {
  double left = 0;
  double top = 0;
  double width = 1;
  double height = 1;
  AxisScale x;
  AxisScale y;
  Eigen::Vector2d ToPixel(double x_value, double y_value) const;
  bool Contains(const Eigen::Vector2d& pixel) const;
};

// Which parts of the axes DrawPanelAxes draws.
struct AxesStyle {
  bool x_tick_labels = true;  // false: ticks only (a panel stacked above another)
  bool y_ticks = true;        // false: no y ticks, labels or grid (a strip of rows)
};

// Draws a panel's grid, frame, ticks, tick labels, axis labels and title.
void DrawPanelAxes(Canvas& canvas, const PlotPanel& panel, const std::string& x_label,
                   const std::string& y_label, const std::string& title,
                   const AxesStyle& style = AxesStyle());

// Width in pixels of the legend DrawLegend draws for these labels.
double LegendWidth(const std::vector<std::string>& labels);

// The viridis colour map at t in [0, 1] (clamped).
Color ColorMap(double t);

// Colour of an error value on a bar from 0 to max_value; values beyond
// max_value get kOverflowColor.
Color ErrorColor(double value, double max_value);
constexpr Color kOverflowColor = {0.85, 0.10, 0.10, 1.0};

// A vertical colour bar from 0 (bottom) to max_value (top) with ticks, the
// label beside it and an overflow box "> max" on top.
void DrawColorBar(Canvas& canvas, double left, double top, double width, double height,
                  double max_value, const std::string& label);

// A distinct colour for the index-th data series (Tableau 10 palette).
Color SeriesColor(size_t index);

// A boxed legend with one coloured line per label, its top-left at (left, top).
void DrawLegend(Canvas& canvas, double left, double top, const std::vector<std::string>& labels,
                const std::vector<Color>& colors);

}  // namespace anchorloc
