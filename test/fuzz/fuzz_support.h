// Helpers shared by the libFuzzer harnesses: a scratch folder in memory
// (/dev/shm when present), writing the fuzz input to a file, and the
// colmap-written seed files that harnesses use as the unfuzzed parts of a
// multi-file input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace anchorloc {
namespace fuzz {

// A folder private to this process, created on first use and removed at exit.
const std::filesystem::path& ScratchDir();

// Writes `size` bytes to `path` (truncating); aborts if that fails, since a
// harness that cannot write its input tests nothing.
void WriteBytes(const std::filesystem::path& path, const uint8_t* data, size_t size);

// The whole content of the seed file `relative` under test/fuzz/corpus;
// aborts if it is missing.
std::string ReadSeed(const std::string& relative);

}  // namespace fuzz
}  // namespace anchorloc
