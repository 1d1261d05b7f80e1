#include "util/binary_io.h"

#include <fstream>

#include "util/error.h"
#include "util/file.h"

namespace anchorloc {

BinaryReader::BinaryReader(const std::filesystem::path& path)
    : data_(ReadFileContents(path)), name_(path.string()) {}

BinaryReader::BinaryReader(std::string data, std::string name)
    : data_(std::move(data)), name_(std::move(name)) {}

void BinaryReader::Fail(std::string_view problem) const {
  if (record_.empty()) {
    ThrowError(name_, ": ", problem, " (at byte offset ", offset_, ")");
  }
  ThrowError(name_, ": ", record_, ": ", problem, " (at byte offset ", offset_, ")");
}

void BinaryReader::Require(const size_t num_bytes, std::string_view field) {
  if (remaining() < num_bytes) {
    Fail(StrCat("file truncated: ", field, " needs ", num_bytes, " bytes but ", remaining(),
                " remain of ", data_.size()));
  }
}

std::string BinaryReader::ReadNulTerminatedString(std::string_view field) {
  const size_t end = data_.find('\0', offset_);
  if (end == std::string::npos) {
    Fail(StrCat("file truncated: ", field, " has no terminating NUL in the ", remaining(),
                " remaining bytes"));
  }
  std::string text = data_.substr(offset_, end - offset_);
  offset_ = end + 1;
  return text;
}

void BinaryReader::CheckCount(const uint64_t count, const uint64_t bytes_per_item,
                              std::string_view what) {
  if (bytes_per_item > 0 && count > remaining() / bytes_per_item) {
    Fail(StrCat(what, " is ", count, ", but ", count, " x ", bytes_per_item, " bytes exceed the ",
                remaining(), " remaining bytes"));
  }
}

void BinaryReader::ExpectEnd() {
  if (remaining() != 0) {
    Fail(StrCat(remaining(), " unexpected bytes after the last record"));
  }
}

void BinaryWriter::WriteNulTerminatedString(const std::string& text) {
  data_.append(text);
  data_.push_back('\0');
}

void BinaryWriter::WriteToFile(const std::filesystem::path& path) const {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) ThrowError(path.string(), ": cannot open for writing");
  file.write(data_.data(), static_cast<std::streamsize>(data_.size()));
  file.close();
  if (!file) ThrowError(path.string(), ": write error");
}

}  // namespace anchorloc
