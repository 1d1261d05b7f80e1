#include "util/option_check.h"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "util/error.h"

namespace anchorloc {
namespace {

struct InnerOptions {
  double max_ratio = 0.8;
  bool Check() const {
    CHECK_OPTION_GT(max_ratio, 0.0);
    CHECK_OPTION_LE(max_ratio, 1.0);
    return true;
  }
};

struct OuterOptions {
  int min_num_trials = 10;
  int max_num_trials = 100;
  double scale = 1.0;
  std::string mode = "pca";
  InnerOptions inner;
  bool Check() const {
    CHECK_OPTION_GE(max_num_trials, 1);
    CHECK_OPTION_LE(min_num_trials, max_num_trials);
    CHECK_OPTION_FINITE(scale);
    CHECK_OPTION(mode == "pca" || mode == "xy", mode, "be pca or xy");
    CHECK_OPTION_NESTED(inner);
    return true;
  }
};

std::optional<OptionViolation> ViolationOf(const OuterOptions& options) {
  return FindOptionViolation([&options] { return options.Check(); });
}

TEST(OptionCheck, ValidOptionsHaveNoViolation) {
  EXPECT_FALSE(ViolationOf(OuterOptions()).has_value());
}

TEST(OptionCheck, NamesTheFieldTheRuleAndTheValue) {
  OuterOptions options;
  options.max_num_trials = 0;
  const std::optional<OptionViolation> violation = ViolationOf(options);
  ASSERT_TRUE(violation.has_value());
  EXPECT_EQ(violation->field, &options.max_num_trials);
  EXPECT_EQ(violation->Message(), "max_num_trials must be >= 1, got 0");
}

TEST(OptionCheck, ABoundThatIsAFieldShowsItsValue) {
  OuterOptions options;
  options.min_num_trials = 200;
  const std::optional<OptionViolation> violation = ViolationOf(options);
  ASSERT_TRUE(violation.has_value());
  EXPECT_EQ(violation->field, &options.min_num_trials);
  EXPECT_EQ(violation->Message(), "min_num_trials must be <= max_num_trials (100), got 200");
}

TEST(OptionCheck, FiniteAndFreeFormRules) {
  OuterOptions infinite;
  infinite.scale = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ViolationOf(infinite)->Message(), "scale must be finite, got inf");
  OuterOptions mode;
  mode.mode = "yz";
  EXPECT_EQ(ViolationOf(mode)->field, &mode.mode);
  EXPECT_EQ(ViolationOf(mode)->Message(), "mode must be pca or xy, got yz");
}

TEST(OptionCheck, NestedFieldsArePrefixedAndNaNFails) {
  OuterOptions options;
  options.inner.max_ratio = std::nan("");
  const std::optional<OptionViolation> violation = ViolationOf(options);
  ASSERT_TRUE(violation.has_value());
  EXPECT_EQ(violation->field, &options.inner.max_ratio);
  EXPECT_EQ(violation->field_name, "inner.max_ratio");
  EXPECT_EQ(violation->rule, "must be > 0.0, got nan");
}

TEST(OptionCheck, ThrowIfInvalidNamesWhatAndTheRule) {
  EXPECT_NO_THROW(ThrowIfInvalid(OuterOptions(), "OuterOptions"));
  OuterOptions options;
  options.inner.max_ratio = 1.5;
  try {
    ThrowIfInvalid(options, "OuterOptions");
    FAIL() << "no throw";
  } catch (const Error& error) {
    EXPECT_STREQ(error.what(), "invalid OuterOptions: inner.max_ratio must be <= 1.0, got 1.5");
  }
}

TEST(OptionCheck, CheckWorksWithoutACollector) {
  OuterOptions options;
  options.max_num_trials = 0;
  EXPECT_FALSE(options.Check());
  EXPECT_TRUE(OuterOptions().Check());
}

TEST(OptionCheck, AFalseCheckWithoutAReportStillFails) {
  const std::optional<OptionViolation> violation = FindOptionViolation([] { return false; });
  ASSERT_TRUE(violation.has_value());
  EXPECT_EQ(violation->field, nullptr);
  EXPECT_EQ(violation->Message(), "a rule of Check() is broken");
}

}  // namespace
}  // namespace anchorloc
