#include "exe/option_manager.h"

#include <cmath>
#include <iostream>
#include <sstream>
#include <unordered_map>

#include <glog/logging.h>
#include <boost/program_options.hpp>

#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace po = boost::program_options;

namespace {

// The shortest decimal text that reads back as `value` (0.9999, not
// 0.99990000000000001), so -h shows defaults as they were written.
std::string ShortestText(double value) {
  // Plain decimals where they are exact enough ("50", "0.004"), as a user
  // would type them; exponents only for the very small or large.
  const double magnitude = std::abs(value);
  if (value == 0.0 || (magnitude >= 1e-4 && magnitude < 1e15)) {
    for (int decimals = 0; decimals < 17; ++decimals) {
      std::ostringstream text;
      text << std::fixed;
      text.precision(decimals);
      text << value;
      if (std::stod(text.str()) == value) return text.str();
    }
  }
  for (int precision = 1; precision < 17; ++precision) {
    std::ostringstream text;
    text.precision(precision);
    text << value;
    if (std::stod(text.str()) == value) return text.str();
  }
  std::ostringstream text;
  text.precision(17);
  text << value;
  return text.str();
}

}  // namespace

struct OptionManager::Impl {
  std::string command_name;
  std::string usage;
  po::options_description description{"Options"};
  std::vector<std::pair<std::string, std::function<bool()>>> checks;
  // The key of every bound variable, by its address.
  std::unordered_map<const void*, std::string> keys;

  // Registers `name` for `value` and returns it for Boost's description.
  const char* Bind(const std::string& name, const void* value) {
    keys[value] = name;
    return name.c_str();
  }

  // "--Section.key must ..." for a bound field, else "invalid WHAT options:
  // field must ...".
  std::string ViolationText(const std::string& what, const OptionViolation& violation) const {
    const auto it = keys.find(violation.field);
    if (violation.field != nullptr && it != keys.end()) {
      return "--" + it->second + " " + violation.rule;
    }
    return "invalid " + what + " options: " + violation.Message();
  }
};

OptionManager::OptionManager(std::string command_name, std::string usage)
    : impl_(std::make_unique<Impl>()) {
  impl_->command_name = std::move(command_name);
  impl_->usage = std::move(usage);
  impl_->description.add_options()("help,h", "print the options with their defaults");
}

OptionManager::~OptionManager() = default;

void OptionManager::AddRequired(const std::string& name, std::string* value,
                                const std::string& help) {
  impl_->description.add_options()(impl_->Bind(name, value),
                                   po::value<std::string>(value)->required(), help.c_str());
}

void OptionManager::AddRequired(const std::string& name, int* value, const std::string& help) {
  impl_->description.add_options()(impl_->Bind(name, value), po::value<int>(value)->required(),
                                   help.c_str());
}

void OptionManager::AddDefault(const std::string& name, std::string* value,
                               const std::string& help) {
  impl_->description.add_options()(
      impl_->Bind(name, value), po::value<std::string>(value)->default_value(*value), help.c_str());
}

void OptionManager::AddDefault(const std::string& name, int* value, const std::string& help) {
  impl_->description.add_options()(impl_->Bind(name, value),
                                   po::value<int>(value)->default_value(*value), help.c_str());
}

void OptionManager::AddDefault(const std::string& name, double* value, const std::string& help) {
  impl_->description.add_options()(
      impl_->Bind(name, value),
      po::value<double>(value)->default_value(*value, ShortestText(*value)), help.c_str());
}

void OptionManager::AddDefault(const std::string& name, bool* value, const std::string& help) {
  // COLMAP's convention: booleans take a value, `--flag 1` or `--flag 0`.
  impl_->description.add_options()(
      impl_->Bind(name, value), po::value<bool>(value)->default_value(*value, *value ? "1" : "0"),
      help.c_str());
}

void OptionManager::AddDefault(const std::string& name, uint64_t* value, const std::string& help) {
  impl_->description.add_options()(impl_->Bind(name, value),
                                   po::value<uint64_t>(value)->default_value(*value), help.c_str());
}

void OptionManager::AddRepeated(const std::string& name, std::vector<std::string>* values,
                                const std::string& help) {
  impl_->description.add_options()(impl_->Bind(name, values),
                                   po::value<std::vector<std::string>>(values)->composing(),
                                   help.c_str());
}

void OptionManager::AddCheck(const std::string& what, std::function<bool()> check) {
  impl_->checks.emplace_back(what, std::move(check));
}

ParseStatus OptionManager::Parse(int argc, const char* const* argv) {
  po::variables_map variables;
  try {
    const po::parsed_options parsed =
        po::command_line_parser(argc, argv).options(impl_->description).run();
    // boost keeps a word that follows no option as a positional one, which
    // store() then drops: "--output_path out extra" would pass unnoticed.
    for (const po::option& option : parsed.options) {
      if (option.position_key < 0) continue;
      std::cerr << impl_->command_name << ": unexpected argument '"
                << (option.original_tokens.empty() ? "" : option.original_tokens.front())
                << "': every option is --name value (see -h)" << std::endl;
      return ParseStatus::kError;
    }
    po::store(parsed, variables);
    if (variables.count("help") > 0) {
      std::cout << impl_->usage << "\n\n" << impl_->description << std::endl;
      return ParseStatus::kHelpPrinted;
    }
    po::notify(variables);
  } catch (const po::error& error) {
    std::cerr << impl_->command_name << ": " << error.what() << " (see -h)" << std::endl;
    return ParseStatus::kError;
  }
  for (const auto& [what, check] : impl_->checks) {
    if (const std::optional<OptionViolation> violation = FindOptionViolation(check)) {
      std::cerr << impl_->command_name << ": " << impl_->ViolationText(what, *violation)
                << " (see -h)" << std::endl;
      return ParseStatus::kError;
    }
  }
  return ParseStatus::kOk;
}

void OptionManager::ThrowIfInvalid(const std::string& what,
                                   const std::function<bool()>& check) const {
  if (const std::optional<OptionViolation> violation = FindOptionViolation(check)) {
    ThrowError(impl_->ViolationText(what, *violation));
  }
}

int RunGuarded(const std::string& command_name, const std::function<int()>& body) {
  if (!google::IsGoogleLoggingInitialized()) {
    google::InitGoogleLogging(command_name.c_str());
    FLAGS_logtostderr = true;
  }
  try {
    return body();
  } catch (const Error& error) {
    LOG(ERROR) << command_name << ": " << error.what();
  } catch (const std::exception& error) {
    LOG(ERROR) << command_name << ": unexpected error: " << error.what();
  }
  return EXIT_FAILURE;
}

}  // namespace anchorloc
