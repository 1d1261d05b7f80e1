#include "support/test_support.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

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

namespace {

// The build tree (set by CTest), else the working directory.
fs::path BinaryDir() {
  const char* binary_dir = std::getenv("ANCHORLOC_BINARY_DIR");
  return binary_dir != nullptr ? fs::path(binary_dir) : fs::current_path();
}

}  // namespace

fs::path CommandPath(const std::string& name) { return BinaryDir() / "commands" / name; }

fs::path SourceRoot() { return fs::path(__FILE__).parent_path().parent_path().parent_path(); }

namespace {

// An exclusive flock on a file, released on destruction.
class FileLock {
 public:
  explicit FileLock(const fs::path& path) : fd_(::open(path.c_str(), O_RDWR | O_CREAT, 0644)) {
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0) {
      ThrowError("cannot lock ", path.string());
    }
  }
  ~FileLock() {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

}  // namespace

fs::path TestPresetDataset() {
  const fs::path generator = CommandPath("synthesize_inspection");
  const fs::path script = SourceRoot() / "scripts" / "build_reference.sh";
  const uint64_t version = HashFile(generator) ^ (HashFile(script) * 1099511628211ull);
  const fs::path fixtures = BinaryDir() / "test" / "fixtures";
  fs::create_directories(fixtures);
  const fs::path dataset = fixtures / StrCat("test_preset_", std::hex, version);
  const FileLock lock(fixtures / "test_preset.lock");
  if (fs::exists(dataset / "COMPLETE")) return dataset;
  fs::remove_all(dataset);
  const fs::path log = fixtures / "test_preset.log";
  const CommandResult render = RunCommand(StrCat(
      ShellQuote(generator.string()), " --preset test --output_path ", ShellQuote(dataset.string())));
  if (render.exit_code != 0) ThrowError("synthesize_inspection failed:\n", render.output);
  const CommandResult build = RunCommand(
      StrCat("bash ", ShellQuote(script.string()), " ", ShellQuote(dataset.string())));
  if (build.exit_code != 0) ThrowError("build_reference.sh failed:\n", build.output);
  std::ofstream(dataset / "COMPLETE") << "built\n";
  return dataset;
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
