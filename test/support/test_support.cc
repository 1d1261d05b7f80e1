#include "support/test_support.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc::test {
namespace fs = std::filesystem;

TempDir::TempDir(const std::string& name) {
  std::random_device device;
  path_ = fs::current_path() / StrCat("tmp_", name, "_", std::hex, device());
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  if (std::getenv("ANCHORLOC_KEEP_TEST_DIRS") == nullptr) {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
}

CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) {
    result.output.append(buffer, n);
  }
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

bool RunLogged(const std::string& command, std::string* log) {
  const CommandResult result = RunCommand(command);
  *log += "$ " + command + "\n" + result.output + "\n";
  return result.exit_code == 0;
}

CommandResult RunColmap(const std::string& arguments) {
  return RunCommand("QT_QPA_PLATFORM=offscreen colmap " + arguments);
}

namespace {

// The build tree (set by CTest), else the working directory.
fs::path BinaryDir() {
  const char* binary_dir = std::getenv("ANCHORLOC_BINARY_DIR");
  return binary_dir != nullptr ? fs::path(binary_dir) : fs::current_path();
}

}  // namespace

fs::path CommandPath(const std::string& name) { return BinaryDir() / "commands" / name; }

fs::path SourceRoot() { return fs::path(__FILE__).parent_path().parent_path().parent_path(); }

namespace {

// An exclusive flock on a file, released on destruction.
class FileLock {
 public:
  explicit FileLock(const fs::path& path) : fd_(::open(path.c_str(), O_RDWR | O_CREAT, 0644)) {
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0) {
      ThrowError("cannot lock ", path.string());
    }
  }
  ~FileLock() {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

// The 90th percentile of the camera-centre errors (mm) of the reference
// images the mapper registered in a built dataset, against its truth
// (evaluate_trajectory, no alignment: build_reference.sh put the reference
// in the truth's frame), and how many it registered; throws if the
// evaluation fails.
std::pair<double, size_t> ReferenceErrorP90(const fs::path& dataset) {
  const fs::path evaluation = dataset / "build_reference_work" / "reference_check";
  fs::remove_all(evaluation);
  std::vector<std::string> names;  // the reference images
  for (const char* pass : {"db1", "db2"}) {
    if (!fs::is_directory(dataset / "images" / pass)) continue;
    for (const auto& entry : fs::directory_iterator(dataset / "images" / pass)) {
      names.push_back(StrCat(pass, "/", entry.path().filename().string()));
    }
  }
  const fs::path list = dataset / "build_reference_work" / "reference_check_images.txt";
  {
    std::ofstream stream(list);
    for (const std::string& name : names) stream << name << '\n';
  }
  const CommandResult result = RunCommand(
      StrCat(ShellQuote(CommandPath("evaluate_trajectory").string()), " --ground_truth_path ",
             ShellQuote((dataset / "ground_truth").string()), " --estimate_path ",
             ShellQuote((dataset / "reference").string()), " --image_list_path ",
             ShellQuote(list.string()), " --alignment none --output_path ",
             ShellQuote(evaluation.string()), " 2>&1"));
  if (result.exit_code != 0) ThrowError("evaluating the reference failed:\n", result.output);
  // errors.csv: ...,registered,alignment_inlier,position_error_mm,...
  std::vector<double> errors;
  const std::vector<std::string> lines = ReadLines(evaluation / "errors.csv");
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::vector<std::string> fields = StringSplit(lines[k], ",");
    if (fields.size() > 6 && fields[4] == "1") errors.push_back(std::stod(fields[6]));
  }
  if (errors.empty()) return {std::numeric_limits<double>::infinity(), 0};
  std::sort(errors.begin(), errors.end());
  return {errors[errors.size() * 9 / 10], errors.size()};
}

}  // namespace

fs::path TestPresetDataset() { return RenderedDataset("test", "--Marks.num_labels 40"); }

fs::path RenderedDataset(const std::string& preset, const std::string& arguments) {
  const fs::path generator = CommandPath("synthesize_inspection");
  const fs::path script = SourceRoot() / "scripts" / "build_reference.sh";
  uint64_t version =
      HashFile(generator) ^ (HashFile(script) * 1099511628211ull) ^
      (HashFile(SourceRoot() / "scripts" / "colmap_functions.sh") * 0x9e3779b97f4a7c15ull);
  for (const char c : arguments)
    version = (version ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  const fs::path fixtures = BinaryDir() / "test" / "fixtures";
  fs::create_directories(fixtures);
  const std::string stem = preset == "test" ? "test_preset" : preset;
  const fs::path dataset = fixtures / StrCat(stem, "_", std::hex, version);
  const FileLock lock(fixtures / StrCat(stem, ".lock"));
  if (fs::exists(dataset / "COMPLETE")) return dataset;
  // colmap's mapper is not deterministic, and on these rows of identical
  // parts it now and then folds a pass of the reference onto the wrong copy
  // (seen: a test-preset build with 77 of 160 reference images 8 to 50 mm
  // off, one build in five on one machine). The tests need a sound
  // reference: a build whose registered reference images are not 90% within
  // 5 mm of the truth is made again, up to 3 times; the last one stays, and
  // e2e/registration_test's reference check reports it. (How many register
  // is the preset's: the faint dash's texture-poor stretch keeps 43% of its
  // reference out.)
  constexpr int kMaxBuilds = 3;
  for (int build_number = 1;; ++build_number) {
    fs::remove_all(dataset);
    const CommandResult render =
        RunCommand(StrCat(ShellQuote(generator.string()), " --preset ", preset, " ", arguments,
                          " --output_path ", ShellQuote(dataset.string())));
    if (render.exit_code != 0) ThrowError("synthesize_inspection failed:\n", render.output);
    const CommandResult build =
        RunCommand(StrCat("bash ", ShellQuote(script.string()), " ", ShellQuote(dataset.string())));
    if (build.exit_code != 0) ThrowError("build_reference.sh failed:\n", build.output);
    const auto [p90_mm, num_registered] = ReferenceErrorP90(dataset);
    if (p90_mm < 5.0 || build_number == kMaxBuilds) break;
    std::cerr << "fixture " << dataset.filename().string() << ": colmap's reference has "
              << num_registered << " reference images, their 90th percentile " << p90_mm
              << " mm from the truth; building it again (" << build_number << " of " << kMaxBuilds
              << ")\n";
  }
  std::ofstream(dataset / "COMPLETE") << "built\n";
  return dataset;
}

size_t WriteQueryFrameList(const fs::path& data, const fs::path& list_path) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(data / "images" / "query")) {
    names.push_back("query/" + entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  std::ofstream list(list_path);
  for (const std::string& name : names) list << name << '\n';
  list.close();
  if (!list) ThrowError("cannot write ", list_path.string());
  return names.size();
}

std::string RegistrationChainCommand(const RegistrationChainPaths& paths) {
  const auto quote = [](const fs::path& path) { return ShellQuote(path.string()); };
  return StrCat(
      quote(paths.bin / "anchor_register"), " --database_path ", quote(paths.database),
      " --reference_path ", quote(paths.reference), " --anchor_list_path ",
      quote(paths.anchor_list), " --place_image_list_path ", quote(paths.place_image_list),
      " --output_path ", quote(paths.augmented), " && ", quote(paths.bin / "sequential_register"),
      " --database_path ", quote(paths.database), " --input_path ", quote(paths.augmented),
      " --image_list_path ", quote(paths.image_list), " --output_path ", quote(paths.registered));
}

bool BuildSmallColmapReference(const fs::path& data, const fs::path& dir, int max_num_features,
                               std::string* log) {
  const auto run = [log](const std::string& command) {
    const CommandResult result = RunCommand(command);
    *log += "$ " + command + "\n" + result.output + "\n";
    return result.exit_code == 0;
  };
  // "f,cx,cy,k" of the first camera of the ground truth.
  std::string camera_params;
  for (const std::string& line : ReadLines(data / "ground_truth" / "cameras.txt")) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.size() >= 8) {
      camera_params = StrCat(fields[4], ",", fields[5], ",", fields[6], ",", fields[7]);
      break;
    }
  }
  std::ofstream reference_list(dir / "reference_images.txt");
  std::ofstream frames(dir / "frames.txt");
  for (const char* pass : {"db1", "db2", "query"}) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(data / "images" / pass)) {
      names.push_back(StrCat(pass, "/", entry.path().filename().string()));
    }
    std::sort(names.begin(), names.end());
    for (const std::string& name : names) {
      (std::string(pass) == "query" ? frames : reference_list) << name << '\n';
    }
  }
  reference_list.close();
  frames.close();
  const std::string database = ShellQuote((data / "database.db").string());
  const std::string images = ShellQuote((data / "images").string());
  const fs::path sparse = dir / "sparse";
  fs::create_directories(sparse);
  const std::string colmap = "QT_QPA_PLATFORM=offscreen colmap ";
  return run(StrCat(colmap, "feature_extractor --database_path ", database, " --image_path ",
                    images, " --ImageReader.single_camera_per_folder 1",
                    " --ImageReader.camera_model SIMPLE_RADIAL --ImageReader.camera_params ",
                    camera_params, " --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2",
                    " --SiftExtraction.max_num_features ", max_num_features,
                    " --SiftExtraction.first_octave -1")) &&
         run(StrCat(colmap, "sequential_matcher --database_path ", database,
                    " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2",
                    " --SiftMatching.max_num_trials 200 --SequentialMatching.overlap 5",
                    " --SequentialMatching.quadratic_overlap 0",
                    " --SequentialMatching.loop_detection 0")) &&
         run(StrCat(colmap, "mapper --database_path ", database, " --image_path ", images,
                    " --image_list_path ", ShellQuote((dir / "reference_images.txt").string()),
                    " --output_path ", ShellQuote(sparse.string()),
                    " --Mapper.num_threads 2 --Mapper.ba_refine_focal_length 0",
                    " --Mapper.ba_refine_extra_params 0"));
}

bool FilesIdentical(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (!fs::is_regular_file(a, ec) || !fs::is_regular_file(b, ec)) return false;
  return ReadFileContents(a) == ReadFileContents(b);
}

uint64_t HashFile(const fs::path& path) {
  const std::string contents = ReadFileContents(path);
  uint64_t hash = 1469598103934665603ull;
  for (const char c : contents) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string SmallInspectionCommand(const fs::path& data, const std::string& frame_options) {
  std::string command =
      StrCat(ShellQuote(CommandPath("synthesize_inspection").string()),
             " --preset test --output_path ", ShellQuote(data.string()), " ", frame_options);
  for (const char* pass : {"Db1", "Db2", "Query"}) {
    command += StrCat(" --", pass, ".sweep_deg 8 --", pass, ".wobble_cycles 0.175 --", pass,
                      ".num_pauses 0");
  }
  return command;
}

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

}  // namespace anchorloc::test
