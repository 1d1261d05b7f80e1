// Errors for broken preconditions and malformed inputs (see docs: "Errors").
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace anchorloc {

// Thrown for malformed files and broken preconditions; the message names the
// file, the record and what is wrong.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Concatenates the arguments with operator<< into one string.
template <typename... Args>
std::string StrCat(const Args&... args) {
  std::ostringstream stream;
  (stream << ... << args);
  return stream.str();
}

// Throws anchorloc::Error whose message is the concatenated arguments.
template <typename... Args>
[[noreturn]] void ThrowError(const Args&... args) {
  throw Error(StrCat(args...));
}

}  // namespace anchorloc
