#include "fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace anchorloc {
namespace fuzz {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void Die(const std::string& message) {
  std::fprintf(stderr, "fuzz harness setup: %s\n", message.c_str());
  std::abort();
}

fs::path* scratch_dir = nullptr;

void RemoveScratchDir() {
  std::error_code error;
  fs::remove_all(*scratch_dir, error);
}

}  // namespace

const fs::path& ScratchDir() {
  if (scratch_dir == nullptr) {
    // Reached only from the fuzzing thread; the path lives until exit.
    const fs::path base =
        fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    scratch_dir = new fs::path(base / ("anchorloc_fuzz_" + std::to_string(getpid())));
    std::error_code error;
    fs::create_directories(*scratch_dir, error);
    if (error) Die("cannot create " + scratch_dir->string() + ": " + error.message());
    std::atexit(RemoveScratchDir);
  }
  return *scratch_dir;
}

void WriteBytes(const fs::path& path, const uint8_t* data, size_t size) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  file.close();
  if (!file) Die("cannot write " + path.string());
}

std::string ReadSeed(const std::string& relative) {
  const fs::path path = fs::path(ANCHORLOC_FUZZ_CORPUS_DIR) / relative;
  std::ifstream file(path, std::ios::binary);
  if (!file) Die("missing seed file " + path.string());
  std::ostringstream content;
  content << file.rdbuf();
  return content.str();
}

}  // namespace fuzz
}  // namespace anchorloc
