// File-system helpers: checked existence, line reading, atomic output folders.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace anchorloc {

// Throws anchorloc::Error naming `what` and the path unless it is a regular file.
void RequireFile(const std::filesystem::path& path, const std::string& what);

// Throws anchorloc::Error naming `what` and the path unless it is a directory.
void RequireDirectory(const std::filesystem::path& path, const std::string& what);

// Reads a whole file into memory; throws naming the file if it cannot.
std::string ReadFileContents(const std::filesystem::path& path);

// Reads the lines of a text file (without line ends); throws if unreadable.
std::vector<std::string> ReadLines(const std::filesystem::path& path);

// A CSV file opened for writing with its header line written and 10
// significant digits set; throws anchorloc::Error naming it if it cannot be
// opened. CloseCsv closes it and throws naming it if a write failed.
std::ofstream OpenCsv(const std::filesystem::path& path, const std::string& header);
void CloseCsv(std::ofstream* file, const std::filesystem::path& path);

// Removes FINAL.tmp-<pid>-<hex> folders beside `final_path` whose process no
// longer exists (left by a killed run); folders of live processes stay.
void RemoveStaleTempSiblings(const std::filesystem::path& final_path);

// A folder written under a temporary name beside its final path and renamed
// into place by Commit(), so readers never see a half-written output.
// Without Commit() the temporary folder is removed on destruction; temporary
// folders of dead processes (a killed earlier run) are removed on construction.
class AtomicOutputDir {
 public:
  // Throws if `final_path` exists and `overwrite` is false, or if the parent
  // folder cannot be written.
  AtomicOutputDir(const std::filesystem::path& final_path, bool overwrite);
  ~AtomicOutputDir();
  AtomicOutputDir(const AtomicOutputDir&) = delete;
  AtomicOutputDir& operator=(const AtomicOutputDir&) = delete;

  // The temporary folder to write into.
  const std::filesystem::path& path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }

  // Renames the temporary folder to the final path (replacing an existing
  // one only if overwrite was given).
  void Commit();
  // Commit replaces what is at the final path: a folder this run made there
  // (a live run's poses, streamed while it ran).
  void ReplaceOnCommit() { overwrite_ = true; }

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool overwrite_ = false;
  bool committed_ = false;
};

}  // namespace anchorloc
