// A test suite whose tests share inputs built once: a temporary folder, the
// log of the commands that built them, and whether that worked. Each test
// stops at its start, showing the log, if the inputs could not be built.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "util/error.h"

namespace anchorloc::test {

// Suite derives from SharedInputsTest<Suite> and defines
//   static constexpr const char* kDirName = "...";  // the folder's name stem
//   static bool BuildInputs();  // false (or an anchorloc::Error) on failure
// which uses Dir(), Log() and Run().
template <typename Suite>
class SharedInputsTest : public ::testing::Test {
 public:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<TempDir>(Suite::kDirName);
    log_.clear();
    try {
      inputs_ok_ = Suite::BuildInputs();
    } catch (const Error& error) {
      log_ += error.what();
      inputs_ok_ = false;
    }
  }
  static void TearDownTestSuite() { dir_.reset(); }

 protected:
  void SetUp() override { ASSERT_TRUE(inputs_ok_) << "building the inputs failed:\n" << log_; }

  static const std::filesystem::path& Dir() { return dir_->path(); }
  static std::string* Log() { return &log_; }
  // Runs a shell command, appending it and its output to the log.
  static bool Run(const std::string& command) { return RunLogged(command, &log_); }

 private:
  static inline std::unique_ptr<TempDir> dir_;
  static inline std::string log_;
  static inline bool inputs_ok_ = false;
};

}  // namespace anchorloc::test
