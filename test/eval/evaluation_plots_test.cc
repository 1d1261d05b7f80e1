#include "eval/evaluation_plots.h"

#include <cstdio>
#include <memory>

#include <gtest/gtest.h>
#include <png.h>

#include "eval/eval_test_util.h"
#include "eval/plot.h"
#include "support/test_support.h"

// Fontconfig (under cairo's text) keeps its configuration cache until exit
// by design; LeakSanitizer (ANCHORLOC_SANITIZE builds) would report it.
extern "C" const char* __lsan_default_suppressions() { return "leak:libfontconfig.so"; }

namespace anchorloc {
namespace {
namespace fs = std::filesystem;

// An 8-bit RGB image read back from a PNG.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;
  // Pixels within `tolerance` (per channel, 0..255) of the colour.
  size_t CountNear(const Color& color, int tolerance) const {
    size_t count = 0;
    for (size_t i = 0; i + 2 < rgb.size(); i += 3) {
      if (std::abs(rgb[i] - int(color.r * 255 + 0.5)) <= tolerance &&
          std::abs(rgb[i + 1] - int(color.g * 255 + 0.5)) <= tolerance &&
          std::abs(rgb[i + 2] - int(color.b * 255 + 0.5)) <= tolerance) {
        ++count;
      }
    }
    return count;
  }
};

RgbImage ReadPng(const fs::path& path) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  RgbImage result;
  if (!png_image_begin_read_from_file(&image, path.string().c_str())) return result;
  image.format = PNG_FORMAT_RGB;
  result.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, result.rgb.data(), 0, nullptr)) return {};
  result.width = static_cast<int>(image.width);
  result.height = static_cast<int>(image.height);
  return result;
}

// A 120-frame truth and two estimates: "good" within 0.5 mm, registering
// frames 0..99; "bad" with every 10th frame 40 mm off.
struct Scenario {
  Trajectory truth = test::MakeHelixTrajectory(120);
  std::vector<EstimateEvaluation> evaluations;
  EvaluationOptions options;
  explicit Scenario(bool with_wrong_frames) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> noise(-0.28, 0.28);
    Trajectory good;
    Trajectory bad;
    for (size_t i = 0; i < truth.Size(); ++i) {
      const std::string name = test::FrameName(i);
      Rigid3d world_from_cam = truth.Find(name)->Inverse();
      world_from_cam.translation += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      if (i < 100) good.Add(name, world_from_cam.Inverse());
      if (with_wrong_frames && i % 10 == 0) world_from_cam.translation.z() += 40;
      bad.Add(name, world_from_cam.Inverse());
    }
    const auto frames = SelectEvaluationFrames(truth, {}, {});
    evaluations = {EvaluateEstimate(truth, good, frames, options, "good"),
                   EvaluateEstimate(truth, bad, frames, options, "bad")};
  }
};

TEST(EvaluationPlots, TrajectoryPlotColoursWrongCamerasRed) {
  test::TempDir dir("plots");
  for (const bool with_wrong_frames : {false, true}) {
    const Scenario scenario(with_wrong_frames);
    const fs::path path = dir / (with_wrong_frames ? "wrong.png" : "clean.png");
    WriteTrajectoryPlot(scenario.truth, scenario.evaluations, scenario.options, PlotOptions(),
                        path);
    const RgbImage image = ReadPng(path);
    ASSERT_GT(image.width, 2 * PlotOptions().panel_size_px) << "two panels side by side";
    // The colour bar's overflow box (18 x 18) is red in both; the 12 wrong
    // cameras (dots of radius 3, partly overlapping) add more than 100 pixels.
    const size_t red = image.CountNear(kOverflowColor, 8);
    const size_t bar_box = 18 * 18;
    if (with_wrong_frames) {
      EXPECT_GT(red, bar_box + 100);
    } else {
      EXPECT_LE(red, bar_box);
    }
    // Low errors are drawn in the dark end of the colour map.
    EXPECT_GT(image.CountNear(ColorMap(0.05), 25), 200u);
  }
}

TEST(EvaluationPlots, ErrorAndCumulativePlotsDrawEverySeries) {
  test::TempDir dir("plots");
  const Scenario scenario(true);
  WriteErrorByFramePlot(scenario.evaluations, scenario.options, dir / "by_frame.png");
  WriteCumulativeErrorPlot(scenario.evaluations, scenario.options, dir / "cumulative.png");
  for (const char* name : {"by_frame.png", "cumulative.png"}) {
    const RgbImage image = ReadPng(dir / name);
    ASSERT_GT(image.width, 600) << name;
    EXPECT_GT(image.CountNear(SeriesColor(0), 10), 100u) << name;
    EXPECT_GT(image.CountNear(SeriesColor(1), 10), 100u) << name;
  }
}

TEST(EvaluationPlots, TopViewOfAPlanarPathIsItsPlane) {
  // Points in the plane z = 5: PCA axes span x and y; their normal is z.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 50; ++i) {
    const double angle = 2 * M_PI * i / 50;  // whole turns: the axes are exactly x and y
    points.emplace_back(3.0 * std::cos(angle), std::sin(angle), 5);
  }
  const TopView view = ComputeTopView(points, "pca", 1.0);
  EXPECT_LT(std::abs(view.axes.row(0).z()), 1e-12);
  EXPECT_LT(std::abs(view.axes.row(1).z()), 1e-12);
  EXPECT_NEAR(std::abs(view.axes(0, 0)), 1.0, 1e-9);  // the long (3x) axis first
  // Fixed axes: "xz" drops y and scales to mm.
  const TopView xz = ComputeTopView(points, "xz", 1000.0);
  EXPECT_LT((xz.Project({1, 2, 3}) - Eigen::Vector2d(1000, 3000)).norm(), 1e-9);
  EXPECT_EQ(xz.y_label, "z [mm]");
  EXPECT_THROW(ComputeTopView(points, "xw", 1.0), Error);
}

TEST(Plot, TicksAndLabels) {
  EXPECT_EQ(AxisTicks({0, 10, false}, 5), std::vector<double>({0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(AxisTicks({0.01, 100, true}, 5), std::vector<double>({0.01, 0.1, 1, 10, 100}));
  EXPECT_EQ(FormatTickLabel(0.5), "0.5");
  EXPECT_EQ(FormatTickLabel(1000), "1000");
  EXPECT_EQ(FormatTickLabel(0.01), "0.01");
  EXPECT_EQ(FormatTickLabel(-2.25), "-2.25");
}

}  // namespace
}  // namespace anchorloc
