// Little-endian binary reading and writing for COLMAP's .bin files. The
// reader works on the whole file in memory and throws anchorloc::Error naming
// the file, the current record and the byte offset when data runs out.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <type_traits>

namespace anchorloc {

// Sequential little-endian reader over the bytes of one file.
class BinaryReader {
 public:
  // Reads the whole file; throws naming the path if it cannot be read.
  explicit BinaryReader(const std::filesystem::path& path);
  // Reads from `data`; `name` is used in error messages (usually a path).
  BinaryReader(std::string data, std::string name);

  // Sets the record named in subsequent errors, e.g. "image 17 (record 3 of 10)".
  void SetRecord(std::string record) { record_ = std::move(record); }
  const std::string& record() const { return record_; }

  // Reads one integer or floating-point value; `field` names it in errors.
  template <typename T>
  T Read(std::string_view field);

  // Reads a NUL-terminated string (the NUL is consumed, not returned).
  std::string ReadNulTerminatedString(std::string_view field);

  // Throws unless `count` items of `bytes_per_item` bytes each fit in the
  // remaining bytes; call before allocating anything from a count read from
  // the file.
  void CheckCount(uint64_t count, uint64_t bytes_per_item, std::string_view what);

  // Throws if bytes remain after the last record.
  void ExpectEnd();

  // Throws anchorloc::Error "<name>: <record>: <problem> (at byte offset N)".
  [[noreturn]] void Fail(std::string_view problem) const;

  const std::string& name() const { return name_; }
  size_t offset() const { return offset_; }
  size_t remaining() const { return data_.size() - offset_; }

 private:
  void Require(size_t num_bytes, std::string_view field);

  std::string data_;
  std::string name_;
  std::string record_;
  size_t offset_ = 0;
};

// Appends little-endian values to an in-memory buffer, then writes a file.
class BinaryWriter {
 public:
  template <typename T>
  void Write(T value);

  // Writes the characters of `text` followed by a NUL.
  void WriteNulTerminatedString(const std::string& text);

  const std::string& data() const { return data_; }

  // Writes the buffer to `path` (truncating); throws naming the path on failure.
  void WriteToFile(const std::filesystem::path& path) const;

 private:
  std::string data_;
};

namespace internal {

// The unsigned integer with the same width as T.
template <typename T>
using UnsignedOfSize =
    std::conditional_t<sizeof(T) == 1, uint8_t,
                       std::conditional_t<sizeof(T) == 2, uint16_t,
                                          std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>>;

template <typename T>
constexpr void CheckBinaryType() {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>,
                "only integers and floating-point values have a binary layout");
  static_assert(sizeof(T) == 1 || sizeof(T) == 2 || sizeof(T) == 4 || sizeof(T) == 8,
                "unsupported width");
}

}  // namespace internal

template <typename T>
T BinaryReader::Read(std::string_view field) {
  internal::CheckBinaryType<T>();
  using U = internal::UnsignedOfSize<T>;
  Require(sizeof(T), field);
  // Assemble the bytes explicitly so the layout does not depend on the host.
  U bits = 0;
  for (size_t i = 0; i < sizeof(T); ++i) {
    bits |= static_cast<U>(static_cast<unsigned char>(data_[offset_ + i])) << (8 * i);
  }
  offset_ += sizeof(T);
  T value;
  std::memcpy(&value, &bits, sizeof(T));
  return value;
}

template <typename T>
void BinaryWriter::Write(const T value) {
  internal::CheckBinaryType<T>();
  using U = internal::UnsignedOfSize<T>;
  U bits;
  std::memcpy(&bits, &value, sizeof(T));
  for (size_t i = 0; i < sizeof(T); ++i) {
    data_.push_back(static_cast<char>((bits >> (8 * i)) & 0xFF));
  }
}

}  // namespace anchorloc
