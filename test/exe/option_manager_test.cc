#include "exe/option_manager.h"

#include <gtest/gtest.h>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

struct ExampleOptions {
  int num_temporal_neighbors = 25;  // frames
  double max_error = 4.0;           // pixels
  bool Check() const {
    CHECK_OPTION_GT(num_temporal_neighbors, 0);
    CHECK_OPTION_GT(max_error, 0);
    return true;
  }
};

TEST(OptionManager, ParsesSectionKeysAndPaths) {
  ExampleOptions options;
  std::string database_path;
  bool overwrite = false;
  OptionManager manager("example", "example --database_path D");
  manager.AddRequired("database_path", &database_path, "database");
  manager.AddDefault("Example.num_temporal_neighbors", &options.num_temporal_neighbors, "n");
  manager.AddDefault("Example.max_error", &options.max_error, "px");
  manager.AddDefault("overwrite", &overwrite, "replace output");
  manager.AddCheck("Example", [&] { return options.Check(); });
  const char* argv[] = {"example", "--database_path", "db.db", "--Example.num_temporal_neighbors",
                        "7",       "--overwrite",     "1"};
  ASSERT_EQ(manager.Parse(7, argv), ParseStatus::kOk);
  EXPECT_EQ(database_path, "db.db");
  EXPECT_EQ(options.num_temporal_neighbors, 7);
  EXPECT_EQ(options.max_error, 4.0);
  EXPECT_TRUE(overwrite);
}

TEST(OptionManager, MissingRequiredUnknownAndFailedCheckAreErrors) {
  ExampleOptions options;
  std::string database_path;
  OptionManager manager("example", "usage");
  manager.AddRequired("database_path", &database_path, "database");
  manager.AddDefault("Example.num_temporal_neighbors", &options.num_temporal_neighbors, "n");
  manager.AddCheck("Example", [&] { return options.Check(); });
  const char* missing[] = {"example"};
  EXPECT_EQ(manager.Parse(1, missing), ParseStatus::kError);
  const char* unknown[] = {"example", "--database_path", "d", "--bogus", "1"};
  EXPECT_EQ(manager.Parse(5, unknown), ParseStatus::kError);
  const char* bad_value[] = {"example", "--database_path", "d", "--Example.num_temporal_neighbors",
                             "0"};
  EXPECT_EQ(manager.Parse(5, bad_value), ParseStatus::kError);
  const char* not_a_number[] = {"example", "--database_path", "d",
                                "--Example.num_temporal_neighbors", "x"};
  EXPECT_EQ(manager.Parse(5, not_a_number), ParseStatus::kError);
  // A word that belongs to no option (a value given twice, a path without
  // its key) is refused and named, not dropped.
  const char* stray[] = {"example", "--database_path", "d", "extra"};
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(manager.Parse(4, stray), ParseStatus::kError);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(),
            "example: unexpected argument 'extra': every option is --name value (see -h)\n");
}

TEST(OptionManager, AFailedCheckNamesTheOptionKeyAndTheRule) {
  ExampleOptions options;
  double unbound = 1.0;  // a field with no key
  OptionManager manager("example", "usage");
  manager.AddDefault("Example.num_temporal_neighbors", &options.num_temporal_neighbors, "n");
  manager.AddCheck("Example", [&] { return options.Check(); });
  const char* bad_value[] = {"example", "--Example.num_temporal_neighbors", "-3"};
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(manager.Parse(3, bad_value), ParseStatus::kError);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(),
            "example: --Example.num_temporal_neighbors must be > 0, got -3 (see -h)\n");
  // A field without a key is named by the section and its field name.
  options.num_temporal_neighbors = 5;
  options.max_error = -1.0;
  try {
    manager.ThrowIfInvalid("Example", [&] { return options.Check(); });
    FAIL() << "no throw";
  } catch (const Error& error) {
    EXPECT_STREQ(error.what(), "invalid Example options: max_error must be > 0, got -1");
  }
  EXPECT_NO_THROW(manager.ThrowIfInvalid("Example", [&] { return unbound > 0; }));
}

TEST(OptionManager, HelpListsDefaults) {
  ExampleOptions options;
  OptionManager manager("example", "usage");
  manager.AddDefault("Example.max_error", &options.max_error, "px");
  double confidence = 0.9999;
  manager.AddDefault("Example.confidence", &confidence, "probability");
  const char* argv[] = {"example", "-h"};
  testing::internal::CaptureStdout();
  EXPECT_EQ(manager.Parse(2, argv), ParseStatus::kHelpPrinted);
  const std::string help = testing::internal::GetCapturedStdout();
  EXPECT_NE(help.find("--Example.max_error"), std::string::npos);
  EXPECT_NE(help.find("(=4)"), std::string::npos);
  EXPECT_NE(help.find("(=0.9999)"), std::string::npos) << help;
}

TEST(OptionManager, HelpPrintsDecimalsWithoutExponents) {
  double angle = -50.0, fraction = 0.004, tiny = 1e-9, third = 1.0 / 3.0;
  OptionManager manager("example", "usage");
  manager.AddDefault("Example.angle_deg", &angle, "deg");
  manager.AddDefault("Example.fraction", &fraction, "share");
  manager.AddDefault("Example.tolerance", &tiny, "tolerance");
  manager.AddDefault("Example.third", &third, "a third");
  const char* argv[] = {"example", "-h"};
  testing::internal::CaptureStdout();
  EXPECT_EQ(manager.Parse(2, argv), ParseStatus::kHelpPrinted);
  const std::string help = testing::internal::GetCapturedStdout();
  EXPECT_NE(help.find("(=-50)"), std::string::npos) << help;
  EXPECT_NE(help.find("(=0.004)"), std::string::npos) << help;
  EXPECT_NE(help.find("(=1e-09)"), std::string::npos) << help;
  EXPECT_NE(help.find("(=0.3333333333333333)"), std::string::npos) << help;
}

TEST(RunGuarded, ErrorsBecomeNonZeroExit) {
  EXPECT_EQ(RunGuarded("t", [] { return 0; }), 0);
  EXPECT_NE(RunGuarded("t", []() -> int { ThrowError("images.bin: bad"); }), 0);
  EXPECT_NE(RunGuarded("t", []() -> int { throw std::runtime_error("x"); }), 0);
}

}  // namespace
}  // namespace anchorloc
