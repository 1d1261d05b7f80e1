#include "support/test_support.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "util/error.h"
#include "util/file.h"

namespace anchorloc::test {
namespace fs = std::filesystem;

TempDir::TempDir(const std::string& name) {
  std::random_device device;
  path_ = fs::current_path() / StrCat("tmp_", name, "_", std::hex, device());
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  if (std::getenv("ANCHORLOC_KEEP_TEST_DIRS") == nullptr) {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
}

CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) {
    result.output.append(buffer, n);
  }
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

CommandResult RunColmap(const std::string& arguments) {
  return RunCommand("QT_QPA_PLATFORM=offscreen colmap " + arguments);
}

fs::path CommandPath(const std::string& name) {
  const char* binary_dir = std::getenv("ANCHORLOC_BINARY_DIR");
  const fs::path root = binary_dir != nullptr ? fs::path(binary_dir) : fs::current_path();
  return root / "commands" / name;
}

bool FilesIdentical(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (!fs::is_regular_file(a, ec) || !fs::is_regular_file(b, ec)) return false;
  return ReadFileContents(a) == ReadFileContents(b);
}

uint64_t HashFile(const fs::path& path) {
  const std::string contents = ReadFileContents(path);
  uint64_t hash = 1469598103934665603ull;
  for (const char c : contents) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

}  // namespace anchorloc::test
