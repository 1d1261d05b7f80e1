// Command-line options in COLMAP's style: `--Section.field value` and plain
// path options; `-h` lists every option with its default.
// Boost.ProgramOptions stays inside option_manager.cc.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace anchorloc {

// Outcome of parsing a command line.
enum class ParseStatus {
  kOk,           // options parsed; run the command
  kHelpPrinted,  // -h/--help was given; exit 0
  kError,        // a message was printed; exit non-zero
};

// Registers options bound to variables, then parses argv into them.
class OptionManager {
 public:
  // `usage` is the one-line synopsis printed by -h.
  OptionManager(std::string command_name, std::string usage);
  ~OptionManager();

  // An option that must be given.
  void AddRequired(const std::string& name, std::string* value, const std::string& help);
  void AddRequired(const std::string& name, int* value, const std::string& help);

  // Options whose current value is the default.
  void AddDefault(const std::string& name, std::string* value, const std::string& help);
  void AddDefault(const std::string& name, int* value, const std::string& help);
  void AddDefault(const std::string& name, double* value, const std::string& help);
  void AddDefault(const std::string& name, bool* value, const std::string& help);
  void AddDefault(const std::string& name, uint64_t* value, const std::string& help);
  // A repeatable option (`--estimate_path A --estimate_path B`).
  void AddRepeated(const std::string& name, std::vector<std::string>* values,
                   const std::string& help);

  // A check run after parsing (e.g. `options.Check()`); its error names the
  // broken rule by the option's key ("--Section.field must be >= 1, got 0"),
  // or by `what` (the section) and the field for a field with no key.
  void AddCheck(const std::string& what, std::function<bool()> check);
  // Runs `check` now, for options completed after Parse; throws
  // anchorloc::Error with the same message if it fails.
  void ThrowIfInvalid(const std::string& what, const std::function<bool()>& check) const;

  // Parses the arguments; on error prints one line naming the option.
  ParseStatus Parse(int argc, const char* const* argv);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Runs a command body: initializes logging, catches every exception, logs
// one clear line and returns non-zero on failure. Each Run* calls this.
int RunGuarded(const std::string& command_name, const std::function<int()>& body);

}  // namespace anchorloc
