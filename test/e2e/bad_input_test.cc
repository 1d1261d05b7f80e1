// Bad input for every command: real inputs (a rendered inspection,
// colmap feature_extractor + sequential_matcher + mapper, anchor_register)
// are built once; each test derives one broken copy and runs one command on
// it. Every refusal must exit non-zero (not by a signal), print the expected
// line naming the file and the problem, leave no output (neither OUT nor
// OUT.tmp-*) and leave every input byte-identical. docs/errors.md lists the
// cases and the messages these runs print.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "anchors/anchor_io.h"
#include "e2e/labelled_anchors.h"
#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "support/shared_inputs.h"
#include "support/test_support.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace {
namespace fs = std::filesystem;
using test::CommandPath;
using test::HashFile;
using test::Quote;
using test::ShellQuote;

// How a command ended: its exit code or the signal that killed it, and its stderr.
struct Outcome {
  int exit_code = -1;
  int signal = 0;
  std::string stderr_text;
};

// Runs `command_line` (exec'd by /bin/sh, so a signal reaches the wait
// status), stdout discarded, stderr captured.
Outcome RunQuiet(const std::string& command_line, const fs::path& stderr_path) {
  const std::string shell = StrCat("exec ", command_line, " >/dev/null 2>", Quote(stderr_path));
  const int status = std::system(shell.c_str());
  Outcome outcome;
  if (WIFSIGNALED(status)) {
    outcome.signal = WTERMSIG(status);
  } else if (WIFEXITED(status)) {
    outcome.exit_code = WEXITSTATUS(status);
  }
  outcome.stderr_text = ReadFileContents(stderr_path);
  return outcome;
}

// Hashes of every regular file under `path` (or of `path` itself).
std::map<std::string, uint64_t> HashTree(const fs::path& path) {
  std::map<std::string, uint64_t> hashes;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    hashes[path.string()] = HashFile(path);
  } else if (fs::is_directory(path, ec)) {
    for (const auto& entry : fs::recursive_directory_iterator(path)) {
      if (entry.is_regular_file()) hashes[entry.path().string()] = HashFile(entry.path());
    }
  }
  return hashes;
}

// Siblings of `out` named OUT.tmp-*.
std::vector<std::string> TempSiblings(const fs::path& out) {
  std::vector<std::string> found;
  const std::string prefix = out.filename().string() + ".tmp-";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(out.parent_path(), ec)) {
    if (StringStartsWith(entry.path().filename().string(), prefix)) {
      found.push_back(entry.path().string());
    }
  }
  return found;
}

// The line of `text` holding `needle` (for the report), or "".
std::string LineWith(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  if (at == std::string::npos) return "";
  const size_t begin = text.rfind('\n', at);
  const size_t end = text.find('\n', at);
  return text.substr(begin == std::string::npos ? 0 : begin + 1,
                     end == std::string::npos ? std::string::npos
                                              : end - (begin == std::string::npos ? 0 : begin + 1));
}

class BadInput : public test::SharedInputsTest<BadInput> {
 public:
  static constexpr const char* kDirName = "bad_input";

  static bool BuildInputs() {
    const fs::path data = Data();
    // A small inspection: 14 frames a pass.
    if (!Run(test::SmallInspectionCommand(data, "--num_frames 14"))) return false;
    if (!test::BuildSmallColmapReference(data, Dir(), 1024, Log())) return false;
    fs::rename(Dir() / "sparse" / "0", Dir() / "reference");
    // Anchors: the first 3 labelled query frames that see the insert point,
    // matched with the reference frames labelled so.
    test::WriteLabelledAnchors(data / "anchor_labels.txt", 3, Dir());
    if (!Run(StrCat(Quote(CommandPath("anchor_register")), " --database_path ",
                    Quote(DatabasePath()), " --reference_path ", Quote(Dir() / "reference"),
                    " --anchor_list_path ", Quote(Dir() / "anchors.txt"),
                    " --place_image_list_path ", Quote(Dir() / "place_images.txt"),
                    " --output_path ", Quote(Dir() / "augmented")))) {
      return false;
    }
    fs::create_directories(Dir() / "reference_txt");
    if (!Run(StrCat("QT_QPA_PLATFORM=offscreen colmap model_converter --input_path ",
                    Quote(Dir() / "reference"), " --output_path ", Quote(Dir() / "reference_txt"),
                    " --output_type TXT"))) {
      return false;
    }
    {
      const Database db = Database::Open(data / "database.db");
      for (const DatabaseImage& image : db.ReadAllImages()) {
        // By name: feature_extractor's ids follow the order its reader
        // threads finish, which varies from run to run.
        if (image.name == "query/000000.png") {
          query_image_id_ = image.image_id;
          break;
        }
      }
    }
    const Reconstruction reference = ReadReconstruction(Dir() / "reference");
    reference_image_id_ = reference.ImageIds().front();
    if (query_image_id_ == 0) {
      *Log() += "the database has no image query/000000.png\n";
      return false;
    }
    return true;
  }

  void SetUp() override {
    SharedInputsTest::SetUp();
    if (HasFatalFailure()) return;
    case_dir_ = Dir() / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(case_dir_);
  }

  static fs::path Data() { return Dir() / "data"; }
  static fs::path DatabasePath() { return Data() / "database.db"; }

  // A copy of a model folder or file in this case's folder.
  fs::path CopyOf(const fs::path& source, const std::string& name) const {
    const fs::path target = case_dir_ / name;
    fs::copy(source, target, fs::copy_options::recursive);
    return target;
  }

  // A copy of the database changed by the SQL `sql` (sqlite3 CLI).
  fs::path DatabaseWith(const std::string& sql) const {
    const fs::path copy = CopyOf(DatabasePath(), "database.db");
    const test::CommandResult result =
        test::RunCommand(StrCat("sqlite3 ", Quote(copy), " ", ShellQuote(sql)));
    EXPECT_EQ(result.exit_code, 0) << sql << "\n" << result.output;
    return copy;
  }

  static void WriteText(const fs::path& path, const std::string& text) {
    std::ofstream stream(path, std::ios::binary);
    stream << text;
  }

  // Overwrites bytes of a file at `offset`.
  static void PatchBytes(const fs::path& path, size_t offset, const void* bytes, size_t size) {
    std::string contents = ReadFileContents(path);
    ASSERT_LE(offset + size, contents.size()) << path;
    std::memcpy(&contents[offset], bytes, size);
    WriteText(path, contents);
  }

  static void Truncate(const fs::path& path, size_t size) {
    std::string contents = ReadFileContents(path);
    ASSERT_LT(size, contents.size()) << path;
    WriteText(path, contents.substr(0, size));
  }

  // Runs `command` with `arguments`; requires a refusal: a non-zero exit
  // that is no signal, `expected` on stderr, no OUT nor OUT.tmp-* (an OUT
  // that existed before must be unchanged) and `inputs` byte-identical.
  void ExpectRefused(const std::string& command, const std::string& arguments,
                     const std::string& expected, const fs::path& out,
                     std::vector<fs::path> inputs) {
    inputs.push_back(out);
    std::vector<std::map<std::string, uint64_t>> before;
    for (const fs::path& input : inputs) before.push_back(HashTree(input));
    const bool out_existed = fs::exists(out);
    const std::string command_line = StrCat(Quote(CommandPath(command)), " ", arguments);
    const Outcome outcome = RunQuiet(command_line, case_dir_ / "stderr.txt");
    EXPECT_EQ(outcome.signal, 0) << "killed by signal " << outcome.signal << ":\n"
                                 << outcome.stderr_text;
    EXPECT_NE(outcome.exit_code, 0) << outcome.stderr_text;
    EXPECT_GT(outcome.exit_code, 0);
    EXPECT_LT(outcome.exit_code, 128);
    EXPECT_NE(outcome.stderr_text.find(expected), std::string::npos)
        << "expected '" << expected << "' on stderr:\n"
        << outcome.stderr_text;
    EXPECT_EQ(fs::exists(out), out_existed) << out;
    EXPECT_TRUE(TempSiblings(out).empty()) << TempSiblings(out).front();
    for (size_t i = 0; i < inputs.size(); ++i) {
      EXPECT_EQ(HashTree(inputs[i]), before[i]) << inputs[i] << " changed";
    }
    // For docs/errors.md: the command and the line it printed.
    std::string line = LineWith(outcome.stderr_text, expected);
    const size_t bracket = line.find("] ");
    if (bracket != std::string::npos && !line.empty() && (line[0] == 'E' || line[0] == 'F')) {
      line = line.substr(bracket + 2);  // drop glog's "E1212 hh:mm:ss pid file:line] "
    }
    const std::string root = Dir().string() + "/";
    for (size_t at; (at = line.find(root)) != std::string::npos;) line.erase(at, root.size());
    const std::string case_name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    for (size_t at; (at = line.find(case_name + "/")) != std::string::npos;) {
      line.erase(at, case_name.size() + 1);
    }
    std::cout << "[errors.md] " << command << " | " << case_name << " | " << line << "\n";
    ExpectDocumented(command, case_name, line);
  }

  // docs/errors.md quotes each case's message: its row (`case_name` in the
  // case column) quotes the message `line` printed, up to the numbers
  // (counts, ids, offsets and values vary with the model colmap's mapper builds).
  static void ExpectDocumented(const std::string& command, const std::string& case_name,
                               const std::string& line) {
    // Numbers (with sign, decimals, exponent) become one '#', and spaces go
    // (the values are printed padded to a width).
    const auto mask_numbers = [](const std::string& text) {
      static const std::regex kNumber(R"([-+]?(\d+\.?\d*|\.\d+)(e[-+]?\d+)?)");
      std::string masked = std::regex_replace(text, kNumber, "#");
      masked.erase(std::remove(masked.begin(), masked.end(), ' '), masked.end());
      return masked;
    };
    static const std::vector<std::string> rows =
        ReadLines(test::SourceRoot() / "docs" / "errors.md");
    for (const std::string& row : rows) {
      if (row.find(StrCat(": `", case_name, "` |")) == std::string::npos) continue;
      // The message is the last cell's quoted text (a remark may follow it).
      const size_t open = row.rfind("| `");
      ASSERT_NE(open, std::string::npos) << row;
      const size_t close = row.find('`', open + 3);
      ASSERT_NE(close, std::string::npos) << row;
      const std::string message = row.substr(open + 3, close - open - 3);
      EXPECT_EQ(mask_numbers(message), mask_numbers(line))
          << "docs/errors.md row of " << case_name << " (" << command << "):\n"
          << row << "\nthe command printed:\n"
          << line;
      return;
    }
    ADD_FAILURE() << "docs/errors.md has no row for " << case_name << ": add | " << command
                  << " | ... `" << case_name << "` | ... | `" << line << "` |";
  }

  // anchor_register on the given inputs (defaults: the good ones).
  void ExpectAnchorRegisterRefused(const std::string& expected, const fs::path& database,
                                   const fs::path& reference, const fs::path& anchors,
                                   const std::string& extra = "") {
    const fs::path out = case_dir_ / "out";
    ExpectRefused(
        "anchor_register",
        StrCat("--database_path ", Quote(database), " --reference_path ", Quote(reference),
               " --anchor_list_path ", Quote(anchors), " --output_path ", Quote(out), extra),
        expected, out, {database, reference, anchors});
  }
  void ExpectReferenceRefused(const std::string& expected, const fs::path& reference) {
    ExpectAnchorRegisterRefused(expected, DatabasePath(), reference, Dir() / "anchors.txt");
  }
  void ExpectDatabaseRefused(const std::string& expected, const fs::path& database) {
    ExpectAnchorRegisterRefused(expected, database, Dir() / "reference", Dir() / "anchors.txt");
  }

  // sequential_register on the given inputs.
  void ExpectSequentialRegisterRefused(const std::string& expected, const fs::path& database,
                                       const fs::path& input, const fs::path& frames,
                                       const std::string& extra = "") {
    const fs::path out = case_dir_ / "out";
    ExpectRefused(
        "sequential_register",
        StrCat("--database_path ", Quote(database), " --input_path ", Quote(input),
               " --image_list_path ", Quote(frames), " --output_path ", Quote(out), extra),
        expected, out, {database, input, frames});
  }

  static image_t query_image_id_;
  static image_t reference_image_id_;
  fs::path case_dir_;
};

image_t BadInput::query_image_id_ = 0;
image_t BadInput::reference_image_id_ = 0;

// ---- paths --------------------------------------------------------------

TEST_F(BadInput, MissingDatabase) {
  ExpectDatabaseRefused("--database_path " + (case_dir_ / "none.db").string() + " does not exist",
                        case_dir_ / "none.db");
}

TEST_F(BadInput, MissingReferenceFolder) {
  ExpectReferenceRefused("--reference_path " + (case_dir_ / "none").string() + " does not exist",
                         case_dir_ / "none");
}

TEST_F(BadInput, ReferenceFolderWithoutImagesBin) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  fs::remove(reference / "images.bin");
  ExpectReferenceRefused(reference.string() + ": images.bin is missing", reference);
}

TEST_F(BadInput, UnreadableAnchorList) {
  // A folder where the list should be (permissions do not stop root).
  const fs::path anchors = case_dir_ / "anchors.txt";
  fs::create_directories(anchors);
  ExpectAnchorRegisterRefused("anchor list " + anchors.string() + " is not a regular file",
                              DatabasePath(), Dir() / "reference", anchors);
}

TEST_F(BadInput, AnchorRegisterOutputExists) {
  const fs::path out = case_dir_ / "out";
  fs::create_directories(out);
  WriteText(out / "keep.txt", "an earlier result\n");
  ExpectAnchorRegisterRefused("output path " + out.string() +
                                  " exists; remove it or pass "
                                  "--overwrite 1",
                              DatabasePath(), Dir() / "reference", Dir() / "anchors.txt");
  EXPECT_EQ(ReadFileContents(out / "keep.txt"), "an earlier result\n");
}

TEST_F(BadInput, SequentialRegisterOutputExists) {
  const fs::path out = case_dir_ / "out";
  fs::create_directories(out);
  ExpectSequentialRegisterRefused("output path " + out.string() + " exists", DatabasePath(),
                                  Dir() / "augmented", Dir() / "frames.txt");
}

TEST_F(BadInput, SequentialRegisterMissingInputModel) {
  ExpectSequentialRegisterRefused(
      "--input_path " + (case_dir_ / "none").string() + " does not exist", DatabasePath(),
      case_dir_ / "none", Dir() / "frames.txt");
}

// ---- binary model files ---------------------------------------------------

TEST_F(BadInput, TruncatedCamerasBin) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  Truncate(reference / "cameras.bin", 20);
  ExpectReferenceRefused((reference / "cameras.bin").string() + ": number of cameras is",
                         reference);
}

TEST_F(BadInput, TruncatedImagesBin) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  Truncate(reference / "images.bin", fs::file_size(reference / "images.bin") / 2);
  ExpectReferenceRefused((reference / "images.bin").string() + ": image", reference);
}

TEST_F(BadInput, GarbagePoints3DBin) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  WriteText(reference / "points3D.bin", std::string(4096, '\xA7'));
  ExpectReferenceRefused((reference / "points3D.bin").string() + ": number of points3D", reference);
}

TEST_F(BadInput, TrailingBytesInPoints3DBin) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  WriteText(reference / "points3D.bin",
            ReadFileContents(reference / "points3D.bin") + std::string(5, '\0'));
  ExpectReferenceRefused(
      (reference / "points3D.bin").string() + ": 5 unexpected bytes after the last record",
      reference);
}

TEST_F(BadInput, UnsupportedCameraModelId) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  const int32_t model_id = 99;
  PatchBytes(reference / "cameras.bin", 8 + 4, &model_id, sizeof(model_id));
  ExpectReferenceRefused((reference / "cameras.bin").string() + ": camera", reference);
}

TEST_F(BadInput, NanQuaternionInImagesBin) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PatchBytes(reference / "images.bin", 8 + 4, &nan, sizeof(nan));
  ExpectReferenceRefused("is not finite", reference);
}

TEST_F(BadInput, NonUnitQuaternionInImagesBin) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  const std::string contents = ReadFileContents(reference / "images.bin");
  double q[4];
  std::memcpy(q, contents.data() + 12, sizeof(q));
  for (double& value : q) value *= 1.5;
  PatchBytes(reference / "images.bin", 12, q, sizeof(q));
  ExpectReferenceRefused("is not a unit quaternion", reference);
}

TEST_F(BadInput, ImageNamesMissingCamera) {
  const fs::path reference = CopyOf(Dir() / "reference", "reference");
  // images.bin, first record: id (4), qvec (32), tvec (24), then camera_id.
  const uint32_t camera_id = 77;
  PatchBytes(reference / "images.bin", 8 + 4 + 56, &camera_id, sizeof(camera_id));
  ExpectReferenceRefused(
      "refers to camera 77, which " + (reference / "cameras.bin").string() + " lacks", reference);
}

TEST_F(BadInput, ImageNamesMissingPoint3D) {
  Reconstruction model = ReadReconstruction(Dir() / "reference");
  Image& image = model.GetImage(reference_image_id_);
  for (Point2D& point2D : image.points2D) {
    if (point2D.point3D_id != kInvalidPoint3DId) {
      point2D.point3D_id = 987654321;
      break;
    }
  }
  const fs::path reference = case_dir_ / "reference";
  fs::create_directories(reference);
  WriteReconstructionBinary(model, reference);
  ExpectReferenceRefused("refers to point3D 987654321, which does not exist in " +
                             (reference / "points3D.bin").string(),
                         reference);
}

// ---- text model files -----------------------------------------------------

TEST_F(BadInput, GarbageCamerasTxt) {
  const fs::path reference = CopyOf(Dir() / "reference_txt", "reference");
  WriteText(reference / "cameras.txt", "# cameras\n1 SIMPLE_RADIAL 320 240 abc 160 120 0\n");
  ExpectReferenceRefused(
      (reference / "cameras.txt").string() + ":2: camera 1: PARAMS 'abc' is not a number",
      reference);
}

TEST_F(BadInput, TruncatedImagesTxt) {
  const fs::path reference = CopyOf(Dir() / "reference_txt", "reference");
  std::string text = ReadFileContents(reference / "images.txt");
  // Cut the last image's points2D line after its first point's X and Y.
  const size_t last_line = text.rfind('\n', text.size() - 2) + 1;
  text.resize(text.find(' ', text.find(' ', last_line) + 1));
  WriteText(reference / "images.txt", text);
  // The cut line is the file's last; the line before it is its image's header.
  const std::vector<std::string> lines = ReadLines(reference / "images.txt");
  ASSERT_GE(lines.size(), 2u);
  const std::string image_id = lines[lines.size() - 2].substr(0, lines[lines.size() - 2].find(' '));
  ExpectReferenceRefused(
      StrCat((reference / "images.txt").string(), ":", lines.size(), ": image ", image_id,
             " points2D: expected triples X Y POINT3D_ID, got 2 fields"),
      reference);
}

TEST_F(BadInput, CorruptedPoints3DTxt) {
  const fs::path reference = CopyOf(Dir() / "reference_txt", "reference");
  std::vector<std::string> lines = ReadLines(reference / "points3D.txt");
  std::string text;
  for (size_t i = 0; i < lines.size(); ++i) {
    text += (i == 5 ? "5 1.0 nonsense 2.0 10 20 30 0.5 1 2\n" : lines[i] + "\n");
  }
  WriteText(reference / "points3D.txt", text);
  ExpectReferenceRefused(
      (reference / "points3D.txt").string() + ":6: point3D 5: Y 'nonsense' is not a number",
      reference);
}

// ---- databases ------------------------------------------------------------

TEST_F(BadInput, DatabaseIsNotSqlite) {
  const fs::path database = case_dir_ / "database.db";
  WriteText(database, "this is a text file, not a database\n" + std::string(1000, 'x'));
  ExpectDatabaseRefused(database.string() + ": not an SQLite database", database);
}

TEST_F(BadInput, DatabaseLacksTable) {
  ExpectDatabaseRefused("table 'two_view_geometries' is missing",
                        DatabaseWith("DROP TABLE two_view_geometries;"));
}

TEST_F(BadInput, DatabaseLacksColumn) {
  ExpectDatabaseRefused("table 'keypoints' lacks column 'cols'",
                        DatabaseWith("ALTER TABLE keypoints DROP COLUMN cols;"));
}

TEST_F(BadInput, KeypointBlobOfWrongSize) {
  // The anchors' keypoints are read (the reference's come from the model).
  ExpectDatabaseRefused("blob has 10 bytes, expected rows*cols*4",
                        DatabaseWith("UPDATE keypoints SET data = substr(data, 1, 10) WHERE "
                                     "image_id IN (SELECT image_id FROM images WHERE name LIKE "
                                     "'query/%');"));
}

TEST_F(BadInput, DescriptorBlobOfWrongSize) {
  // The frames' descriptors are read when sequential_register computes matches.
  const fs::path database = DatabaseWith(
      "UPDATE descriptors SET data = substr(data, 1, 100) "
      "WHERE image_id IN (SELECT image_id FROM images WHERE "
      "name LIKE 'query/%');");
  ExpectSequentialRegisterRefused("blob has 100 bytes, expected rows*cols*1", database,
                                  Dir() / "augmented", Dir() / "frames.txt");
}

TEST_F(BadInput, ReferenceImageTheDatabaseLacks) {
  const fs::path database =
      DatabaseWith(StrCat("DELETE FROM images WHERE image_id = ", reference_image_id_, ";"));
  ExpectDatabaseRefused(
      StrCat(") is not in ", database.string(), "; was the model built from this database?"),
      database);
}

TEST_F(BadInput, ReferenceImageRenamedInTheDatabase) {
  ExpectDatabaseRefused(
      StrCat("names image ", reference_image_id_,
             " 'renamed.png'; was the model built from this database?"),
      DatabaseWith(StrCat(
          "UPDATE images SET name = 'renamed.png' WHERE image_id = ", reference_image_id_, ";")));
}

TEST_F(BadInput, KeypointCountsDisagree) {
  const size_t num_points2D =
      ReadReconstruction(Dir() / "reference").GetImage(reference_image_id_).points2D.size();
  const fs::path database =
      DatabaseWith(StrCat("UPDATE keypoints SET rows = rows - 1, data = substr(data, 1, "
                          "length(data) - cols * 4) WHERE image_id = ",
                          reference_image_id_, ";"));
  ExpectDatabaseRefused(StrCat("has ", num_points2D, " points2D but ", database.string(), " has ",
                               num_points2D - 1, " keypoints for it"),
                        database);
}

TEST_F(BadInput, AnchorTheDatabaseLacks) {
  const fs::path anchors = case_dir_ / "anchors.txt";
  WriteText(anchors, "query/no_such_frame.png\n");
  ExpectAnchorRegisterRefused(
      "anchor 'query/no_such_frame.png' is not an image of " + DatabasePath().string(),
      DatabasePath(), Dir() / "reference", anchors);
}

TEST_F(BadInput, FrameTheDatabaseLacks) {
  const fs::path frames = case_dir_ / "frames.txt";
  const std::string listed = ReadFileContents(Dir() / "frames.txt");
  WriteText(frames, listed + "query/no_such_frame.png\n");
  const size_t line = std::count(listed.begin(), listed.end(), '\n') + 1;
  ExpectSequentialRegisterRefused(frames.string() + ": line " + std::to_string(line) +
                                      ": frame 'query/no_such_frame.png' is not an image of " +
                                      DatabasePath().string(),
                                  DatabasePath(), Dir() / "augmented", frames);
}

TEST_F(BadInput, AnchorsWithZeroFeatures) {
  const fs::path database = DatabaseWith(
      "UPDATE keypoints SET rows = 0, data = x'' WHERE image_id IN (SELECT image_id FROM "
      "images WHERE name LIKE 'query/%'); UPDATE descriptors SET rows = 0, data = x'' WHERE "
      "image_id IN (SELECT image_id FROM images WHERE name LIKE 'query/%');");
  ExpectDatabaseRefused(StrCat("image ", query_image_id_,
                               " (query/000000.png) has no keypoints "
                               "(run colmap feature_extractor on it)"),
                        database);
}

TEST_F(BadInput, AnchorsWithZeroMatches) {
  // No verified pairs and no computing of the missing ones.
  const fs::path database = DatabaseWith("DELETE FROM two_view_geometries; DELETE FROM matches;");
  // The message says why, for each anchor.
  const std::string first = ReadLines(Dir() / "anchors.txt").at(0);
  ExpectAnchorRegisterRefused(
      StrCat("none of the 3 anchors could be registered: ", first,
             ": no candidate reference image (no verified partner in the database); "),
      database, Dir() / "reference", Dir() / "anchors.txt",
      " --AnchorRegistration.compute_missing_matches 0");
}

// ---- frame and anchor lists -----------------------------------------------

TEST_F(BadInput, PlaceImagesOutsideTheReference) {
  // Query frames are in the database but not in the reference model.
  const fs::path place = case_dir_ / "place_images.txt";
  WriteText(place, "query/000001.png\nquery/000002.png\n");
  ExpectAnchorRegisterRefused(
      "none of the 2 place images (first: 'query/000001.png') is an "
      "image of the reference model",
      DatabasePath(), Dir() / "reference", Dir() / "anchors.txt",
      " --place_image_list_path " + Quote(place));
}

TEST_F(BadInput, EmptyFrameList) {
  const fs::path frames = case_dir_ / "frames.txt";
  WriteText(frames, "");
  ExpectSequentialRegisterRefused(frames.string() + ": the image list is empty", DatabasePath(),
                                  Dir() / "augmented", frames);
}

TEST_F(BadInput, EmptyAnchorList) {
  const fs::path anchors = case_dir_ / "anchors.txt";
  WriteText(anchors, "\n");
  ExpectAnchorRegisterRefused(anchors.string() + ": the anchor list names no image", DatabasePath(),
                              Dir() / "reference", anchors);
}

TEST_F(BadInput, FramesWithoutAnchors) {
  const fs::path frames = case_dir_ / "frames.txt";
  const Reconstruction augmented = ReadReconstruction(Dir() / "augmented");
  std::string text;
  for (const std::string& name : ReadLines(Dir() / "frames.txt")) {
    if (augmented.FindImageWithName(name) == nullptr) text += name + "\n";
  }
  WriteText(frames, text);
  ExpectSequentialRegisterRefused("no frame of the list is registered in the input model",
                                  DatabasePath(), Dir() / "augmented", frames);
}

TEST_F(BadInput, CorruptCheckpoint) {
  const fs::path checkpoint = CopyOf(Dir() / "augmented", "out.checkpoint");
  WriteText(checkpoint / "state.txt", "# anchorloc sequential registration state v5\nstage 7\n");
  ExpectSequentialRegisterRefused((checkpoint / "state.txt").string() + ":2: stage must be 0..3",
                                  DatabasePath(), Dir() / "augmented", Dir() / "frames.txt",
                                  " --resume 1");
  EXPECT_TRUE(fs::exists(checkpoint / "state.txt"));
}

// ---- evaluate_trajectory, synthesize_inspection, anchor_detect -------------

TEST_F(BadInput, EvaluateMissingGroundTruth) {
  const fs::path out = case_dir_ / "report";
  const fs::path truth = case_dir_ / "none";
  ExpectRefused("evaluate_trajectory",
                StrCat("--ground_truth_path ", Quote(truth), " --estimate_path ",
                       Quote(Dir() / "augmented"), " --output_path ", Quote(out)),
                "trajectory " + truth.string() +
                    " does not exist (expected a COLMAP model folder or a TUM file)",
                out, {Dir() / "augmented"});
}

TEST_F(BadInput, EvaluateGarbageTumEstimate) {
  const fs::path out = case_dir_ / "report";
  const fs::path estimate = case_dir_ / "trajectory.txt";
  WriteText(estimate, "# TUM\nquery/000000.png 1 2 3 0 0 0 1\nquery/000001.png 1 2 x 0 0 0 1\n");
  ExpectRefused("evaluate_trajectory",
                StrCat("--ground_truth_path ", Quote(Data() / "ground_truth"), " --estimate_path ",
                       Quote(estimate), " --output_path ", Quote(out)),
                estimate.string() + ": line 3: tz 'x' is not a number", out,
                {Data() / "ground_truth", estimate});
}

TEST_F(BadInput, EvaluateEmptyImageList) {
  const fs::path out = case_dir_ / "report";
  const fs::path list = case_dir_ / "frames.txt";
  WriteText(list, "");
  ExpectRefused("evaluate_trajectory",
                StrCat("--ground_truth_path ", Quote(Data() / "ground_truth"), " --estimate_path ",
                       Quote(Dir() / "augmented"), " --image_list_path ", Quote(list),
                       " --output_path ", Quote(out)),
                list.string() + ": the image list is empty", out,
                {Data() / "ground_truth", Dir() / "augmented", list});
}

TEST_F(BadInput, EvaluateOutputExists) {
  const fs::path out = case_dir_ / "report";
  fs::create_directories(out);
  ExpectRefused("evaluate_trajectory",
                StrCat("--ground_truth_path ", Quote(Data() / "ground_truth"), " --estimate_path ",
                       Quote(Dir() / "augmented"), " --output_path ", Quote(out)),
                "output path " + out.string() + " exists", out,
                {Data() / "ground_truth", Dir() / "augmented"});
}

TEST_F(BadInput, SynthesizeOutputExists) {
  const fs::path out = case_dir_ / "dataset";
  fs::create_directories(out);
  ExpectRefused("synthesize_inspection",
                StrCat("--preset test --num_frames 2 --output_path ", Quote(out)),
                "output path " + out.string() + " exists", out, {});
}

TEST_F(BadInput, SynthesizeGarbageSceneFile) {
  const fs::path out = case_dir_ / "dataset";
  const fs::path scene = case_dir_ / "scene.txt";
  WriteText(scene, "preset = test\nCamera.width = wide\n");
  ExpectRefused(
      "synthesize_inspection", StrCat("--scene_path ", Quote(scene), " --output_path ", Quote(out)),
      scene.string() + " line 2: 'wide' is not a valid value for Camera.width", out, {scene});
}

TEST_F(BadInput, AnchorDetectCorruptModel) {
  const fs::path out = case_dir_ / "scores";
  const fs::path model = case_dir_ / "anchor_model.pt";
  WriteText(model, std::string(2048, '\x5A'));
  ExpectRefused(
      "anchor_detect",
      StrCat("predict --image_path ", Quote(Data() / "images"), " --model_path ", Quote(model),
             " --image_list_path ", Quote(Dir() / "frames.txt"), " --output_path ", Quote(out)),
      "anchor model " + model.string() + ": cannot read", out, {model, Dir() / "frames.txt"});
}

TEST_F(BadInput, AnchorDetectMissingAnnotations) {
  const fs::path out = case_dir_ / "anchor_model.pt";
  const fs::path labels = case_dir_ / "none.txt";
  ExpectRefused("anchor_detect",
                StrCat("train --image_path ", Quote(Data() / "images"), " --annotation_path ",
                       Quote(labels), " --output_path ", Quote(out)),
                "anchor labels " + labels.string() + " does not exist", out, {});
}

}  // namespace
}  // namespace anchorloc
