// The one-line progress display of the registration commands on stderr.
#pragma once

#include <string>

#include "sfm/sequential_registration.h"
#include "util/timer.h"

namespace anchorloc {

// Prints "<command>: frames done/total, registered %, frames/s, ETA" on one
// stderr line, rewritten at most twice a second; a newline after the last.
class ProgressLine {
 public:
  explicit ProgressLine(std::string command) : command_(std::move(command)) {}
  void Update(const RegistrationProgress& progress);

 private:
  std::string command_;
  Timer since_print_;
  bool printed_ = false;
};

}  // namespace anchorloc
