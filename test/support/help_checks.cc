#include "support/help_checks.h"

#include <sstream>
#include <utility>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/string.h"

namespace anchorloc::test {
namespace {

// The option names -h prints ("  --name ..." lines) and whether each shows a default.
std::vector<std::pair<std::string, bool>> HelpOptions(const std::string& output) {
  std::vector<std::pair<std::string, bool>> options;
  std::istringstream stream(output);
  std::string line;
  while (std::getline(stream, line)) {
    if (!StringStartsWith(line, "  --")) continue;
    options.emplace_back(SplitWhitespace(line)[0].substr(2), line.find("(=") != std::string::npos);
  }
  return options;
}

}  // namespace

const std::vector<std::string> kMatchingOptionNames = {
    "use_database_matches",     "compute_missing_matches", "min_num_matches",
    "guided_search_radius_px",  "max_epipolar_error_px",   "guided_max_ratio",
    "guided_max_distance",      "guided_cross_check",      "brute_force_max_ratio",
    "brute_force_max_distance", "brute_force_cross_check"};

const std::vector<std::string> kPoseOptionNames = {
    "max_error_px",          "min_num_inliers", "min_inlier_ratio",    "min_num_ransac_trials",
    "max_num_ransac_trials", "random_seed",     "refine_loss_scale_px"};

std::set<std::string> WithSection(const std::string& section, const std::vector<std::string>& names,
                                  std::set<std::string> base) {
  for (const std::string& name : names) base.insert(section + "." + name);
  return base;
}

void ExpectHelpLists(const std::string& command, const std::set<std::string>& without_default,
                     const std::set<std::string>& expected) {
  const CommandResult result = RunCommand(Quote(CommandPath(command)) + " -h");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  std::set<std::string> listed;
  for (const auto& [name, has_default] : HelpOptions(result.output)) {
    listed.insert(name);
    EXPECT_TRUE(has_default || without_default.count(name) > 0) << command << " --" << name;
  }
  EXPECT_EQ(listed, expected) << command << " -h:\n" << result.output;
}

void ExpectOptionRefused(const std::string& command, const std::string& arguments,
                         const std::string& message) {
  const CommandResult result = RunCommand(Quote(CommandPath(command)) + " " + arguments);
  EXPECT_NE(result.exit_code, 0) << result.output;
  const std::string line = command + ": " + message + " (see -h)";
  EXPECT_NE(result.output.find(line), std::string::npos) << "expected: " << line << "\n"
                                                         << result.output;
}

}  // namespace anchorloc::test
