// Helpers shared by the test suites: temporary folders, running programs
// (the real colmap binary among them) and comparing files.
#pragma once

#include <filesystem>
#include <string>

namespace anchorloc::test {

// A fresh folder under the test's working directory, removed on destruction
// unless the environment variable ANCHORLOC_KEEP_TEST_DIRS is set.
class TempDir {
 public:
  explicit TempDir(const std::string& name);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& child) const { return path_ / child; }

 private:
  std::filesystem::path path_;
};

// Result of running a shell command.
struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr, interleaved.
};

// Runs `command` through /bin/sh, capturing its output.
CommandResult RunCommand(const std::string& command);

// Runs `command` (RunCommand), appends "$ command", its output and a blank
// line to `log`; true if it exited 0.
bool RunLogged(const std::string& command, std::string* log);

// Runs `colmap <arguments>` headless (QT_QPA_PLATFORM=offscreen); on failure
// the returned output holds colmap's log.
CommandResult RunColmap(const std::string& arguments);

// Path of one of our command executables in the build tree.
std::filesystem::path CommandPath(const std::string& name);

// True if both files exist and have identical bytes.
bool FilesIdentical(const std::filesystem::path& a, const std::filesystem::path& b);

// FNV-1a 64-bit hash of a file's bytes (to check inputs are left unchanged).
uint64_t HashFile(const std::filesystem::path& path);

// The source tree (scripts/ lives there).
std::filesystem::path SourceRoot();

// The --preset test inspection dataset with its reference:
// synthesize_inspection --preset test (with 40 marked spots, marks.txt and
// ground_truth/marks.txt), then scripts/build_reference.sh (stock
// colmap). Built once per build tree and per version of the generator binary
// and the script, then shared by the end-to-end tests, which must only read
// it (they hash it to prove that). Concurrent callers wait on a file lock
// for one build. Throws anchorloc::Error with the build log on failure.
std::filesystem::path TestPresetDataset();

// The same for any preset of synthesize_inspection and extra generator
// `arguments` (fixtures/<preset>_<version>; "test" is TestPresetDataset's).
std::filesystem::path RenderedDataset(const std::string& preset, const std::string& arguments);

// Writes LIST_PATH: the query frames of a rendered dataset DATA
// (images/query/*, as "query/NAME"), sorted by name, one a line. Returns
// their number; throws anchorloc::Error if the file cannot be written.
size_t WriteQueryFrameList(const std::filesystem::path& data,
                           const std::filesystem::path& list_path);

// A small colmap reference of a rendered inspection DATA: writes
// DIR/reference_images.txt (db1, db2) and DIR/frames.txt (query), by name,
// then runs colmap feature_extractor (one camera per pass at the true
// intrinsics, `max_num_features`), sequential_matcher (overlap 5) and mapper
// on the reference frames into DIR/sparse. Commands and output go to *log;
// false if one fails.
bool BuildSmallColmapReference(const std::filesystem::path& data, const std::filesystem::path& dir,
                               int max_num_features, std::string* log);

// Inputs and outputs of our registration chain on a dataset.
struct RegistrationChainPaths {
  std::filesystem::path bin;  // folder of the commands
  std::filesystem::path database;
  std::filesystem::path reference;
  std::filesystem::path anchor_list;
  std::filesystem::path place_image_list;
  std::filesystem::path image_list;  // the frames to register
  std::filesystem::path augmented;   // anchor_register's output
  std::filesystem::path registered;  // sequential_register's output
};

// BIN/synthesize_inspection --preset test into `data` with `frame_options`
// (e.g. "--num_frames 14"), each pass 8 degrees out and back with no pause:
// the test preset's motion per frame at 14 frames a pass (its wobble cycles
// scaled to 14 of 80 frames).
std::string SmallInspectionCommand(const std::filesystem::path& data,
                                   const std::string& frame_options);

// One shell command: BIN/anchor_register, then (if it succeeds)
// BIN/sequential_register on its output.
std::string RegistrationChainCommand(const RegistrationChainPaths& paths);

// Quotes a path for /bin/sh.
std::string ShellQuote(const std::string& text);
inline std::string Quote(const std::filesystem::path& path) { return ShellQuote(path.string()); }

}  // namespace anchorloc::test
