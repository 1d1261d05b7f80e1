// Rules of options structs, as COLMAP's CHECK_OPTION_* state them: each
// `bool Check() const` is a list of CHECK_OPTION_* lines; the first rule
// broken is reported (the field, its address and the rule) and Check()
// returns false. FindOptionViolation and ThrowIfInvalid collect the report,
// so a message names the option and what it must be ("max_temporal_gap must
// be >= 1, got 0"); the command line names it by its key (exe/option_manager).
#pragma once

#include <cmath>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>

namespace anchorloc {

// The rule a Check() found broken.
struct OptionViolation {
  const void* field = nullptr;  // the field's address (nullptr if not stated)
  std::string field_name;       // as Check() writes it, nested: "matching.guided.max_ratio"
  std::string rule;             // "must be >= 1, got 0"

  std::string Message() const;  // "field_name rule"
};

// Runs `check` (a Check() const) and returns the violation it reported if it
// returned false; one without a field if it returned false without a report.
std::optional<OptionViolation> FindOptionViolation(const std::function<bool()>& check);

// Throws anchorloc::Error "invalid WHAT: <violation>" if options.Check() fails.
template <typename Options>
void ThrowIfInvalid(const Options& options, const std::string& what);

namespace internal {

void ReportOptionViolation(const void* field, const char* field_name, std::string rule);
// Prefixes the reported violation's field name with `prefix` and a dot (a
// nested struct's Check() failed inside its parent's).
void PrefixOptionViolation(const char* prefix);
[[noreturn]] void ThrowInvalidOptions(const std::string& what, const OptionViolation& violation);

template <typename T, typename = void>
struct IsStreamable : std::false_type {};
template <typename T>
struct IsStreamable<T, std::void_t<decltype(std::declval<std::ostream&>() << std::declval<T>())>>
    : std::true_type {};

// The value as text ("" if it cannot be written to a stream).
template <typename T>
std::string OptionValueText(const T& value) {
  if constexpr (IsStreamable<T>::value) {
    std::ostringstream text;
    text.precision(17);
    text << value;
    return text.str();
  } else {
    return "";
  }
}

// ", got VALUE", or "" for a value without text.
template <typename T>
std::string GotText(const T& value) {
  const std::string text = OptionValueText(value);
  return text.empty() ? text : ", got " + text;
}

// True if `text` is a number as written ("1", "0.5", "-1"), not a name.
bool IsNumberLiteral(const char* text);

// "must be OP BOUND, got VALUE"; a bound that is no literal is followed by
// its value ("<= max_num_trials (1000)").
template <typename T, typename U>
std::string ComparisonRule(const char* op, const char* bound_text, const U& bound, const T& value) {
  std::string rule = std::string("must be ") + op + " " + bound_text;
  const std::string bound_value = OptionValueText(bound);
  if (!IsNumberLiteral(bound_text) && !bound_value.empty()) rule += " (" + bound_value + ")";
  return rule + GotText(value);
}

}  // namespace internal

template <typename Options>
void ThrowIfInvalid(const Options& options, const std::string& what) {
  if (const std::optional<OptionViolation> violation =
          FindOptionViolation([&options] { return options.Check(); })) {
    internal::ThrowInvalidOptions(what, *violation);
  }
}

}  // namespace anchorloc

// Inside a `bool Check() const`: returns false, reporting the rule, unless
// `field OP bound` holds (NaN breaks every comparison).
#define ANCHORLOC_CHECK_OPTION_OP(field, op, bound)                                            \
  do {                                                                                         \
    if (!((field)op(bound))) {                                                                 \
      ::anchorloc::internal::ReportOptionViolation(                                            \
          &(field), #field, ::anchorloc::internal::ComparisonRule(#op, #bound, bound, field)); \
      return false;                                                                            \
    }                                                                                          \
  } while (false)
#define CHECK_OPTION_EQ(field, bound) ANCHORLOC_CHECK_OPTION_OP(field, ==, bound)
#define CHECK_OPTION_GT(field, bound) ANCHORLOC_CHECK_OPTION_OP(field, >, bound)
#define CHECK_OPTION_GE(field, bound) ANCHORLOC_CHECK_OPTION_OP(field, >=, bound)
#define CHECK_OPTION_LT(field, bound) ANCHORLOC_CHECK_OPTION_OP(field, <, bound)
#define CHECK_OPTION_LE(field, bound) ANCHORLOC_CHECK_OPTION_OP(field, <=, bound)

// Returns false, reporting "must be finite, got VALUE", unless the field is finite.
#define CHECK_OPTION_FINITE(field)                                                     \
  do {                                                                                 \
    if (!std::isfinite(field)) {                                                       \
      ::anchorloc::internal::ReportOptionViolation(                                    \
          &(field), #field, "must be finite" + ::anchorloc::internal::GotText(field)); \
      return false;                                                                    \
    }                                                                                  \
  } while (false)

// Returns false, reporting `field` and "must RULE, got VALUE" unless
// `condition` holds: for rules that are no single comparison. RULE is a
// string ("be 0 or >= 16"); VALUE is left out for a field without text.
#define CHECK_OPTION(condition, field, rule)                                                      \
  do {                                                                                            \
    if (!(condition)) {                                                                           \
      ::anchorloc::internal::ReportOptionViolation(                                               \
          &(field), #field, std::string("must ") + rule + ::anchorloc::internal::GotText(field)); \
      return false;                                                                               \
    }                                                                                             \
  } while (false)

// Returns false unless the nested options struct `member` passes its Check();
// its violation's field name gets the prefix "member.".
#define CHECK_OPTION_NESTED(member)                          \
  do {                                                       \
    if (!(member).Check()) {                                 \
      ::anchorloc::internal::PrefixOptionViolation(#member); \
      return false;                                          \
    }                                                        \
  } while (false)
