// inspection_report on the test preset's registered query (anchor_register
// and sequential_register on the shared dataset, its 40 marked spots): the
// files it writes, the page checked in a real browser (headless Chromium:
// no console error, a drawn 3D canvas, timeline and coverage map, a timeline
// click and a camera pick that select a frame whose thumbnails load), the
// coverage of a model stripped of most of its frames, and bad inputs.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/rigid3.h"
#include "image/png_io.h"
#include "labelled_anchors.h"
#include "scene/reconstruction.h"
#include "scene/reconstruction_io.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

// A number the page's self-test reported ("name":value), or NaN.
double Check(const std::string& json, const std::string& name) {
  std::smatch match;
  if (!std::regex_search(json, match, std::regex("\"" + name + "\":(-?[0-9.eE+-]+|true|false)"))) {
    return std::nan("");
  }
  if (match[1] == "true") return 1.0;
  if (match[1] == "false") return 0.0;
  return std::stod(match[1]);
}

// The share of patches seen, from coverage.csv's seen column.
double CoverageOf(const fs::path& report) {
  const std::vector<std::string> lines = ReadLines(report / "coverage.csv");
  if (lines.size() < 2) ThrowError(report.string(), ": empty coverage.csv");
  size_t seen = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> fields = StringSplit(lines[i], ",");
    seen += fields.at(10) == "1";
  }
  return static_cast<double>(seen) / (lines.size() - 1);
}

class InspectionReport : public test::SharedInputsTest<InspectionReport> {
 public:
  static constexpr const char* kDirName = "inspection_report";

  static bool BuildInputs() {
    data_ = test::TestPresetDataset();  // shared with the other e2e tests
    return Run(test::TestPresetChainCommand(data_, Dir()));
  }

  // inspection_report on a registered model, a ring about the model's z axis
  // (the synthetic chamber's), with `extra` arguments.
  static test::CommandResult Report(const fs::path& registered, const fs::path& out,
                                    const std::string& extra) {
    return test::RunCommand(StrCat(Quote(test::CommandPath("inspection_report")), " --input_path ",
                                   Quote(registered), " --reference_path ",
                                   Quote(data_ / "reference"), " --output_path ", Quote(out),
                                   " --Coverage.map ring --Coverage.axis 0,0,1 ", extra, " 2>&1"));
  }

  static inline fs::path data_;
};

TEST_F(InspectionReport, WritesThePageFiguresAndTables) {
  const fs::path out = Dir() / "report";
  const test::CommandResult result = Report(Dir() / "registered", out,
                                            StrCat("--point_list_path ", Quote(data_ / "marks.txt"),
                                                   " --image_path ", Quote(data_ / "images")));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find((out / "index.html").string()), std::string::npos) << result.output;
  for (const char* file : {"index.html", "report.js", "data.js", "js/three.min.js",
                           "js/OrbitControls.js", "coverage.csv", "unseen_areas.csv",
                           "marks/points.csv", "marks/views.csv", "marks/skipped.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(out / file)) << file;
  }
  for (const char* figure : {"overview.png", "timeline.png", "coverage.png"}) {
    const Bitmap bitmap = ReadPng(out / figure);
    std::set<int> values;
    for (size_t i = 0; i < bitmap.data.size(); i += 97) values.insert(bitmap.data[i]);
    EXPECT_GT(values.size(), 10u) << figure << " looks blank";
  }
  // Every frame of the query has a thumbnail, and so has each view shown.
  size_t num_thumbs = 0;
  for (const auto& entry : fs::directory_iterator(out / "thumbs"))
    num_thumbs += entry.is_regular_file();
  EXPECT_GE(num_thumbs, 80u);
  // The whole query sees most of the reference it was registered against.
  const double coverage = CoverageOf(out);
  EXPECT_GT(coverage, 0.5);
  std::cout << "test preset: coverage " << coverage << std::endl;

  // The page in a real browser, with its self-test.
  // Its own profile folder: HOME may not be writable.
  const std::string chromium = StrCat(
      "chromium --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run "
      "--use-angle=swiftshader --enable-unsafe-swiftshader --window-size=1400,1800 "
      "--virtual-time-budget=15000 --user-data-dir=",
      Quote(Dir() / "chromium_profile"), " ");
  const test::CommandResult dom =
      test::RunCommand(StrCat(chromium, "--enable-logging=stderr --v=0 --dump-dom ",
                              Quote("file://" + (out / "index.html").string() + "#selftest"), " 2>",
                              Quote(Dir() / "chromium.log")));
  ASSERT_EQ(dom.exit_code, 0) << dom.output;
  std::smatch match;
  ASSERT_TRUE(
      std::regex_search(dom.output, match, std::regex("<pre id=\"selftest\">([^<]*)</pre>")))
      << dom.output.substr(0, 2000);
  const std::string json = match[1];
  ASSERT_NE(json, "pending") << "the page's script did not finish; see " << Dir() / "chromium.log";
  EXPECT_NE(json.find("\"errors\":[]"), std::string::npos) << json;
  // Console messages the page itself logged (Chromium's own GPU notes aside).
  for (const std::string& line : ReadLines(Dir() / "chromium.log")) {
    if (line.find(":CONSOLE") == std::string::npos) continue;
    if (line.find("GL Driver Message") != std::string::npos) continue;
    ADD_FAILURE() << "console: " << line;
  }
  EXPECT_GT(Check(json, "view3d_drawn_pixels"), 0.01 * Check(json, "view3d_pixels")) << json;
  EXPECT_GT(Check(json, "timeline_drawn_pixels"), 1000) << json;
  EXPECT_GT(Check(json, "coverage_drawn_pixels"), 1000) << json;
  EXPECT_GT(Check(json, "points_drawn"), 1000) << json;
  EXPECT_EQ(Check(json, "frames_drawn"), 80) << json;
  EXPECT_EQ(Check(json, "timeline_cells"), 80) << json;
  EXPECT_GE(Check(json, "marks_drawn"), 38) << json;
  EXPECT_EQ(Check(json, "timeline_click_selected"), 1) << json;
  EXPECT_EQ(Check(json, "pick_selected"), 1) << json;
  EXPECT_LT(Check(json, "pick_offset_px"), 10) << json;
  EXPECT_GE(Check(json, "detail_images"), 2) << json;  // the frame and a reference view
  EXPECT_EQ(Check(json, "detail_images_loaded"), Check(json, "detail_images")) << json;

  // A screenshot, as the docs show it.
  const fs::path shot = Dir() / "screenshot.png";
  const test::CommandResult screenshot =
      test::RunCommand(StrCat(chromium, "--screenshot=", Quote(shot), " ",
                              Quote("file://" + (out / "index.html").string()), " 2>&1"));
  ASSERT_EQ(screenshot.exit_code, 0) << screenshot.output;
  const Bitmap page = ReadPng(shot);
  EXPECT_EQ(page.width, 1400);
  std::set<int> values;
  for (size_t i = 0; i < page.data.size(); i += 101) values.insert(page.data[i]);
  EXPECT_GT(values.size(), 20u) << "the screenshot looks blank";
}

// The registered model with only the quarter of the frames at one end of
// the query's sweep (their centres' angle about z): far less is seen. Seen:
// 69% of the patches with every frame, 47% with that quarter.
TEST_F(InspectionReport, OneEndOfTheSweepSeesLess) {
  Reconstruction model = ReadReconstruction(Dir() / "registered");
  const Reconstruction reference = ReadReconstruction(data_ / "reference");
  std::set<std::string> reference_names;
  for (const image_t id : reference.ImageIds()) reference_names.insert(reference.GetImage(id).name);
  std::vector<std::pair<double, image_t>> frames;
  for (const image_t id : model.ImageIds()) {
    const Image& image = model.GetImage(id);
    if (reference_names.count(image.name) > 0) continue;
    const Eigen::Vector3d center = ProjectionCenter(image.cam_from_world);
    frames.push_back({std::atan2(center.y(), center.x()), id});
  }
  ASSERT_EQ(frames.size(), 80u);
  std::sort(frames.begin(), frames.end());
  for (size_t i = frames.size() / 4; i < frames.size(); ++i) model.DeleteImage(frames[i].second);
  const fs::path end = Dir() / "end_registered";
  fs::create_directories(end);
  WriteReconstructionBinary(model, end);
  const test::CommandResult whole = Report(Dir() / "registered", Dir() / "report_whole", "");
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  const test::CommandResult result = Report(end, Dir() / "report_end", "");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  // No registration_log.csv: the frames are the images outside the reference.
  EXPECT_NE(result.output.find("no registration_log.csv"), std::string::npos) << result.output;
  const double whole_coverage = CoverageOf(Dir() / "report_whole");
  const double end_coverage = CoverageOf(Dir() / "report_end");
  std::cout << "coverage: whole query " << whole_coverage << ", one end of its sweep "
            << end_coverage << std::endl;
  EXPECT_LT(end_coverage, 0.8 * whole_coverage);
  EXPECT_GT(end_coverage, 0.2 * whole_coverage);
  EXPECT_GT(ReadLines(Dir() / "report_end" / "unseen_areas.csv").size(),
            ReadLines(Dir() / "report_whole" / "unseen_areas.csv").size() - 1);
}

TEST_F(InspectionReport, BadMarksAreNamedAndTheRestReported) {
  // A frame of the query and one of the reference (registered, not a frame).
  const std::vector<std::string> frames = ReadLines(Dir() / "frames.txt");
  ASSERT_GE(frames.size(), 10u);
  const fs::path marks = Dir() / "bad_marks.txt";
  {
    std::ofstream file(marks);
    file << frames[5] << " 100 100 good\n"
         << frames[5] << " 5000 100 outside\n"
         << "query/no_such_frame.png 10 10 unknown\n"
         << frames[6] << " 10\n";
  }
  const fs::path out = Dir() / "report_bad_marks";
  const test::CommandResult result =
      Report(Dir() / "registered", out, StrCat("--point_list_path ", Quote(marks)));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const std::string& line : {":2:", ":3:", ":4:"}) {
    EXPECT_NE(result.output.find(marks.string() + line), std::string::npos)
        << line << result.output;
  }
  const std::string data = ReadFileContents(out / "data.js");
  EXPECT_NE(data.find(marks.string() + ":3:"), std::string::npos);
  EXPECT_EQ(ReadLines(out / "marks" / "skipped.csv").size(), 4u);  // header and three
}

TEST_F(InspectionReport, BadInputsFailWithAClearMessageAndTouchNothing) {
  const auto hash_registered = [] {
    uint64_t hash = 0;
    for (const auto& entry : fs::directory_iterator(Dir() / "registered")) {
      if (entry.is_regular_file()) hash = hash * 31 + test::HashFile(entry.path());
    }
    return hash;
  };
  const uint64_t before = hash_registered();
  // The reference is not the one the model was registered against.
  const fs::path other = Dir() / "other_reference";
  fs::create_directories(other);
  Reconstruction empty;
  WriteReconstructionBinary(empty, other);
  test::CommandResult result =
      test::RunCommand(StrCat(Quote(test::CommandPath("inspection_report")), " --input_path ",
                              Quote(other), " --reference_path ", Quote(data_ / "reference"),
                              " --output_path ", Quote(Dir() / "report_wrong"), " 2>&1"));
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.output.find("lacks the reference image"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(Dir() / "report_wrong"));
  // A missing mark list, a bad map and a bad axis.
  result = Report(Dir() / "registered", Dir() / "report_no_marks",
                  StrCat("--point_list_path ", Quote(Dir() / "missing.txt")));
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.output.find("missing.txt"), std::string::npos) << result.output;
  result = test::RunCommand(StrCat(
      Quote(test::CommandPath("inspection_report")), " --input_path ", Quote(Dir() / "registered"),
      " --reference_path ", Quote(data_ / "reference"), " --output_path ",
      Quote(Dir() / "report_bad_axis"), " --Coverage.map ring --Coverage.axis 0,0 2>&1"));
  EXPECT_NE(result.exit_code, 0);
  EXPECT_NE(result.output.find("Coverage.axis"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(Dir() / "report_bad_axis"));
  EXPECT_EQ(hash_registered(), before);
}

}  // namespace
}  // namespace anchorloc
