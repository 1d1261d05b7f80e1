#include "util/file.h"

#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>

#include "util/error.h"

namespace anchorloc {
namespace fs = std::filesystem;

void RequireFile(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowError(what, " ", path.string(), " does not exist");
  if (!fs::is_regular_file(path, ec)) {
    ThrowError(what, " ", path.string(), " is not a regular file");
  }
}

void RequireDirectory(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) ThrowError(what, " ", path.string(), " does not exist");
  if (!fs::is_directory(path, ec)) {
    ThrowError(what, " ", path.string(), " is not a directory");
  }
}

std::string ReadFileContents(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) ThrowError(path.string(), ": cannot open for reading");
  std::ostringstream contents;
  contents << file.rdbuf();
  if (file.bad()) ThrowError(path.string(), ": read error");
  return contents.str();
}

std::vector<std::string> ReadLines(const fs::path& path) {
  std::ifstream file(path);
  if (!file) ThrowError(path.string(), ": cannot open for reading");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(file, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
  }
  if (file.bad()) ThrowError(path.string(), ": read error");
  return lines;
}

std::ofstream OpenCsv(const std::filesystem::path& path, const std::string& header) {
  std::ofstream file(path);
  if (!file) ThrowError(path.string(), ": cannot open for writing");
  file << header << '\n' << std::setprecision(10);
  return file;
}

void CloseCsv(std::ofstream* file, const std::filesystem::path& path) {
  file->close();
  if (!*file) ThrowError(path.string(), ": write failed");
}

void RemoveStaleTempSiblings(const fs::path& final_path) {
  const std::string prefix = final_path.filename().string() + ".tmp-";
  fs::path parent = final_path.parent_path();
  if (parent.empty()) parent = ".";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const size_t dash = name.find('-', prefix.size());
    if (dash == std::string::npos || dash == prefix.size()) continue;
    const std::string pid_text = name.substr(prefix.size(), dash - prefix.size());
    if (pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(pid_text);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code remove_ec;
    fs::remove_all(entry.path(), remove_ec);
  }
}

AtomicOutputDir::AtomicOutputDir(const fs::path& final_path, bool overwrite)
    : final_path_(final_path), overwrite_(overwrite) {
  std::error_code ec;
  if (final_path_.empty()) ThrowError("output path is empty");
  if (fs::exists(final_path_, ec) && !overwrite_) {
    ThrowError("output path ", final_path_.string(), " exists; remove it or pass --overwrite 1");
  }
  fs::path parent = final_path_.parent_path();
  if (parent.empty()) parent = ".";
  if (!fs::is_directory(parent, ec)) {
    ThrowError("output path ", final_path_.string(), ": parent folder ", parent.string(),
               " does not exist");
  }
  RemoveStaleTempSiblings(final_path_);
  std::random_device device;
  std::ostringstream suffix;
  suffix << ".tmp-" << ::getpid() << "-" << std::hex << device();
  temp_path_ = final_path_;
  temp_path_ += suffix.str();
  if (!fs::create_directory(temp_path_, ec)) {
    ThrowError("output path ", final_path_.string(), ": cannot create temporary folder ",
               temp_path_.string(), ": ", ec.message());
  }
}

AtomicOutputDir::~AtomicOutputDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(temp_path_, ec);
  }
}

void AtomicOutputDir::Commit() {
  std::error_code ec;
  if (fs::exists(final_path_, ec)) {
    if (!overwrite_) {
      ThrowError("output path ", final_path_.string(), " appeared while writing; not replaced");
    }
    // Swap old and new in one step, so that a kill at any moment leaves one
    // of them at the final path (the old one, now at the temporary name, is
    // removed here or, after a kill, by the next run as a dead process's).
    if (::renameat2(AT_FDCWD, temp_path_.c_str(), AT_FDCWD, final_path_.c_str(), RENAME_EXCHANGE) ==
        0) {
      committed_ = true;
      fs::remove_all(temp_path_, ec);
      return;
    }
    // Not supported by this file system: remove, then rename.
    fs::remove_all(final_path_, ec);
    if (ec) {
      ThrowError("output path ", final_path_.string(),
                 ": cannot remove old output: ", ec.message());
    }
  }
  fs::rename(temp_path_, final_path_, ec);
  if (ec) {
    ThrowError("output path ", final_path_.string(), ": cannot rename ", temp_path_.string(),
               " into place: ", ec.message());
  }
  committed_ = true;
}

}  // namespace anchorloc
