// Small string helpers used by the text parsers and the CLI.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace anchorloc {

// Splits on any of the delimiter characters; empty fields are kept.
std::vector<std::string> StringSplit(std::string_view text, std::string_view delimiters);

// Splits on runs of whitespace; no empty fields.
std::vector<std::string> SplitWhitespace(std::string_view text);

// Removes leading and trailing whitespace.
std::string StringTrim(std::string_view text);

bool StringStartsWith(std::string_view text, std::string_view prefix);
bool StringEndsWith(std::string_view text, std::string_view suffix);

// The text with ASCII letters in lower case (".PNG" -> ".png").
std::string StringToLower(std::string_view text);

// A JSON string literal: quotes, backslashes and control characters escaped.
std::string JsonString(const std::string& text);

// A JSON number with `precision` significant digits (17: round trip), or
// null for NaN and infinities.
std::string JsonNumber(double value, int precision = 17);

// `value` with `decimals` digits after the point ("0.50").
std::string FormatFixed(double value, int decimals);

// The parts with `separator` between them.
std::string StringJoin(const std::vector<std::string>& parts, std::string_view separator);

// A CSV field, quoted (quotes doubled) if it holds a comma, quote or newline.
std::string CsvField(const std::string& text);

}  // namespace anchorloc
