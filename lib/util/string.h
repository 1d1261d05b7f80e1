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

}  // namespace anchorloc
