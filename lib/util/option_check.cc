#include "util/option_check.h"

#include <cctype>

#include "util/error.h"

namespace anchorloc {
namespace {

// The violation being collected by FindOptionViolation on this thread, if any.
thread_local std::optional<OptionViolation>* collected_violation = nullptr;

}  // namespace

std::string OptionViolation::Message() const {
  return field_name.empty() ? rule : field_name + " " + rule;
}

std::optional<OptionViolation> FindOptionViolation(const std::function<bool()>& check) {
  std::optional<OptionViolation> violation;
  std::optional<OptionViolation>* const outer = collected_violation;
  collected_violation = &violation;
  bool passed = false;
  try {
    passed = check();
  } catch (...) {
    collected_violation = outer;
    throw;
  }
  collected_violation = outer;
  if (passed) return std::nullopt;
  if (!violation) {
    violation.emplace();
    violation->rule = "a rule of Check() is broken";
  }
  return violation;
}

namespace internal {

void ReportOptionViolation(const void* field, const char* field_name, std::string rule) {
  if (collected_violation == nullptr) return;
  OptionViolation& violation = collected_violation->emplace();
  violation.field = field;
  violation.field_name = field_name;
  violation.rule = std::move(rule);
}

void PrefixOptionViolation(const char* prefix) {
  if (collected_violation == nullptr || !*collected_violation) return;
  std::string& name = (*collected_violation)->field_name;
  name = name.empty() ? prefix : std::string(prefix) + "." + name;
}

bool IsNumberLiteral(const char* text) {
  const char first = text[0] == '-' || text[0] == '+' ? text[1] : text[0];
  return std::isdigit(static_cast<unsigned char>(first)) != 0 || first == '.';
}

void ThrowInvalidOptions(const std::string& what, const OptionViolation& violation) {
  ThrowError("invalid ", what, ": ", violation.Message());
}

}  // namespace internal
}  // namespace anchorloc
