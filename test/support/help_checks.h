// Checks of a command's options: what -h lists (every option, each with its
// default) and how a value that breaks a rule is refused.
#pragma once

#include <set>
#include <string>
#include <vector>

namespace anchorloc::test {

// The CLI names (without section) of the matching and pose options every
// registration command shares (exe/anchor_register.h: AddMatchingOptions,
// AddPoseOptions), in the order -h lists them.
extern const std::vector<std::string> kMatchingOptionNames;
extern const std::vector<std::string> kPoseOptionNames;

// `base` with "section.name" added for each of `names`.
std::set<std::string> WithSection(const std::string& section, const std::vector<std::string>& names,
                                  std::set<std::string> base);

// Expects BIN/command -h to exit 0 and list exactly `expected` ("  --name"
// lines), each with a default ("(=...)") but those in `without_default`.
void ExpectHelpLists(const std::string& command, const std::set<std::string>& without_default,
                     const std::set<std::string>& expected);

// Expects BIN/command `arguments` to fail with the one line
// "command: `message` (see -h)" among its output.
void ExpectOptionRefused(const std::string& command, const std::string& arguments,
                         const std::string& message);

}  // namespace anchorloc::test
