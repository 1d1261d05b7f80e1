// Issue #16's stress, end to end: synthesize_inspection --preset
// test_faint_dash (a 1.5 s dash, three times as fast with a 0.08 s shutter,
// among swirlers that differ only by faint noise), its colmap reference, one
// anchor (query frame 0) and sequential_register. Without revising
// contradicted tracks, a relocalisation after the dash lands one swirler
// off and tracking stays there; with it (the default), the relocalisation
// that later contradicts that track puts both on trial and no frame is left
// on the wrong copy.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "anchors/anchor_io.h"
#include "scene/reconstruction_io.h"
#include "support/reconstruction_checks.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::Quote;

class RepeatedParts : public test::SharedInputsTest<RepeatedParts> {
 public:
  static constexpr const char* kDirName = "repeated_parts";

  static bool BuildInputs() {
    data_ = test::RenderedDataset("test_faint_dash", "");
    std::ofstream(Dir() / "anchors.txt") << "query/000000.png\n";
    {
      std::ofstream place(Dir() / "place_images.txt");
      for (const AnchorLabel& label : ReadAnchorLabels(data_ / "anchor_labels.txt")) {
        if (label.is_anchor && !StringStartsWith(label.name, "query/")) place << label.name << '\n';
      }
    }
    test::WriteQueryFrameList(data_, Dir() / "frames.txt");
    return Run(
        StrCat(Quote(test::CommandPath("anchor_register")), " --database_path ",
               Quote(data_ / "database.db"), " --reference_path ", Quote(data_ / "reference"),
               " --anchor_list_path ", Quote(Dir() / "anchors.txt"), " --place_image_list_path ",
               Quote(Dir() / "place_images.txt"), " --output_path ", Quote(Dir() / "augmented")));
  }

  // sequential_register into DIR/name with `options`; its output.
  static test::CommandResult Register(const std::string& name, const std::string& options) {
    return test::RunCommand(StrCat(Quote(test::CommandPath("sequential_register")),
                                   " --database_path ", Quote(data_ / "database.db"),
                                   " --input_path ", Quote(Dir() / "augmented"),
                                   " --image_list_path ", Quote(Dir() / "frames.txt"),
                                   " --output_path ", Quote(Dir() / name), " ", options, " 2>&1"));
  }

  static std::vector<double> Errors(const std::string& name) {
    return test::PositionErrors(ReadReconstruction(Dir() / name),
                                ReadReconstruction(data_ / "ground_truth"), "query/");
  }

  static inline fs::path data_;
};

size_t NumWrong(const std::vector<double>& errors) {
  return static_cast<size_t>(
      std::count_if(errors.begin(), errors.end(), [](double error) { return error > 5.0; }));
}

TEST_F(RepeatedParts, ARelocalisationThatContradictsTheTrackRevisesIt) {
  // Before: seen 58 of 80 registered, 10 of them one swirler (41 mm) off.
  const test::CommandResult before =
      Register("before", "--SequentialRegistration.revise_contradicted_tracks 0");
  ASSERT_EQ(before.exit_code, 0) << before.output;
  const std::vector<double> errors_before = Errors("before");
  EXPECT_GE(NumWrong(errors_before), 3u) << "the stress no longer lands on a wrong copy";

  // After: seen 58 of 80, none off; the log names the trial and its outcome.
  const test::CommandResult after = Register("after", "");
  ASSERT_EQ(after.exit_code, 0) << after.output;
  const std::vector<double> errors = Errors("after");
  EXPECT_EQ(NumWrong(errors), 0u) << "worst " << errors.back() << " mm";
  EXPECT_GE(errors.size(), errors_before.size());
  EXPECT_GE(errors.size(), 55u) << "of 80";
  EXPECT_LT(test::Median(errors), 0.3) << "median error (mm)";
  EXPECT_NE(after.output.find("registered again from it"), std::string::npos) << after.output;
  std::cout << "faint dash: before " << errors_before.size() << " registered, "
            << NumWrong(errors_before) << " wrong; after " << errors.size() << " registered, "
            << NumWrong(errors) << " wrong, median " << test::Median(errors) << " mm\n";
}

}  // namespace
}  // namespace anchorloc
