#include "sfm/registration_checkpoint.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "scene/reconstruction_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr const char* kHeaderPrefix = "# anchorloc sequential registration state ";
constexpr const char* kHeader = "# anchorloc sequential registration state v5";

template <typename T>
void WriteList(std::ostream& stream, const char* key, const std::vector<T>& values) {
  stream << key << ' ' << values.size();
  for (const T& value : values) stream << ' ' << value;
  stream << '\n';
}

// Reads "key value..." lines in a fixed order, naming file and line on errors.
class StateReader {
 public:
  explicit StateReader(const fs::path& path) : path_(path), lines_(ReadLines(path)) {
    if (!lines_.empty() && lines_[0] != kHeader && StringStartsWith(lines_[0], kHeaderPrefix)) {
      Fail(1, StrCat("a registration state of another version (",
                     lines_[0].substr(std::string(kHeaderPrefix).size()), "; this build reads ",
                     std::string(kHeader).substr(std::string(kHeaderPrefix).size()),
                     "): run again without --resume"));
    }
    if (lines_.empty() || lines_[0] != kHeader) Fail(1, "not a registration state (header)");
    line_ = 1;
  }
  std::istringstream Next(const std::string& key) {
    while (line_ < lines_.size() && StringTrim(lines_[line_]).empty()) ++line_;
    if (line_ >= lines_.size()) Fail(line_, StrCat("'", key, "' expected, file ends"));
    std::istringstream stream(lines_[line_++]);
    std::string found;
    stream >> found;
    if (found != key) Fail(line_, StrCat("'", key, "' expected, found '", found, "'"));
    return stream;
  }
  template <typename T>
  T Value(const std::string& key) {
    std::istringstream stream = Next(key);
    T value{};
    if (!(stream >> value)) Fail(line_, StrCat("bad value of '", key, "'"));
    return value;
  }
  template <typename T>
  std::vector<T> List(const std::string& key) {
    std::istringstream stream = Next(key);
    size_t size = 0;
    if (!(stream >> size)) Fail(line_, StrCat("bad size of '", key, "'"));
    // Grown value by value: the size is the file's word, and a wrong one
    // must not allocate.
    std::vector<T> values;
    T value{};
    while (values.size() < size && stream >> value) values.push_back(value);
    if (values.size() < size) Fail(line_, StrCat("'", key, "' has fewer than ", size, " values"));
    std::string rest;
    if (stream >> rest) Fail(line_, StrCat("'", key, "' has more than ", size, " values"));
    return values;
  }
  [[noreturn]] void Fail(size_t line, const std::string& what) const {
    ThrowError(path_.string(), ":", line, ": ", what);
  }
  size_t line() const { return line_; }

 private:
  fs::path path_;
  std::vector<std::string> lines_;
  size_t line_ = 0;
};

void WriteOptional(std::ostream& stream, const std::optional<double>& value) {
  if (value) {
    stream << ' ' << *value;
  } else {
    stream << " -";
  }
}

std::optional<double> ParseOptional(const std::string& text) {
  if (text == "-") return std::nullopt;
  return std::stod(text);
}

}  // namespace

const char* StageName(RegistrationState::Stage stage) {
  switch (stage) {
    case RegistrationState::Stage::kForward: return "forward";
    case RegistrationState::Stage::kBackward: return "backward";
    case RegistrationState::Stage::kRetries: return "retries";
    case RegistrationState::Stage::kDone: return "done";
  }
  return "unknown";
}

void WriteRegistrationState(const RegistrationState& state, const fs::path& path) {
  std::ofstream stream(path);
  if (!stream) ThrowError(path.string(), ": cannot open for writing");
  stream << kHeader << '\n' << std::setprecision(17);
  stream << "stage " << static_cast<int>(state.stage) << '\n'
         << "next_index " << state.next_index << '\n'
         << "consecutive_failures " << state.consecutive_failures << '\n'
         << "max_input_point3D_id " << state.max_input_point3D_id << '\n'
         << "max_reference_point3D_id " << state.max_reference_point3D_id << '\n'
         << "num_since_local_ba " << state.num_since_local_ba << '\n'
         << "num_done " << state.num_done << '\n'
         << "num_registered " << state.num_registered << '\n'
         << "num_local_bundle_adjustments " << state.num_local_bundle_adjustments << '\n'
         << "elapsed_s " << state.elapsed_s << '\n';
  WriteList(stream, "registration_order", state.registration_order);
  WriteList(stream, "pending_retries", state.pending_retries);
  stream << "frames " << state.frames.size() << '\n';
  for (const FrameState& frame : state.frames) {
    const FrameRecord& r = frame.record;
    if (r.name.empty() || r.name.find_first_of(" \t\n") != std::string::npos) {
      ThrowError(path.string(), ": frame name '", r.name, "' is empty or contains whitespace");
    }
    stream << "frame " << r.name << ' ' << r.image_id << ' ' << frame.anchor << ' '
           << frame.registered << ' ' << frame.retried << ' ' << frame.scene_depth << ' '
           << r.registered << ' ' << static_cast<int>(r.method) << ' ' << r.num_spatial << ' '
           << r.num_retrieval << ' ' << r.num_temporal << ' ' << r.num_correspondences << ' '
           << r.num_inliers << ' ' << r.mean_reproj_error_px << ' ' << r.time_ms << ' '
           << r.prior_gated;
    WriteOptional(stream, r.anchor_jump);
    WriteOptional(stream, r.anchor_jump_deg);
    stream << ' ' << static_cast<int>(r.anchor_check) << ' ' << frame.track_root << ' '
           << frame.confirmed << ' ' << frame.held << ' ' << frame.rival_ratio;
    if (frame.rival_ratio > 0.0) {
      const Rigid3d& rival = frame.rival_from_world;
      stream << ' ' << rival.rotation.w() << ' ' << rival.rotation.x() << ' ' << rival.rotation.y()
             << ' ' << rival.rotation.z() << ' ' << rival.translation.x() << ' '
             << rival.translation.y() << ' ' << rival.translation.z();
    }
    stream << '\n';
  }
  stream.close();
  if (!stream) ThrowError(path.string(), ": write failed");
}

RegistrationState ReadRegistrationState(const fs::path& path) {
  StateReader reader(path);
  RegistrationState state;
  const int stage = reader.Value<int>("stage");
  if (stage < 0 || stage > 3) reader.Fail(reader.line(), "stage must be 0..3");
  state.stage = static_cast<RegistrationState::Stage>(stage);
  state.next_index = reader.Value<long>("next_index");
  state.consecutive_failures = reader.Value<int>("consecutive_failures");
  state.max_input_point3D_id = reader.Value<point3D_t>("max_input_point3D_id");
  state.max_reference_point3D_id = reader.Value<point3D_t>("max_reference_point3D_id");
  state.num_since_local_ba = reader.Value<int>("num_since_local_ba");
  state.num_done = reader.Value<size_t>("num_done");
  state.num_registered = reader.Value<size_t>("num_registered");
  state.num_local_bundle_adjustments = reader.Value<size_t>("num_local_bundle_adjustments");
  state.elapsed_s = reader.Value<double>("elapsed_s");
  state.registration_order = reader.List<size_t>("registration_order");
  state.pending_retries = reader.List<size_t>("pending_retries");
  const size_t num_frames = reader.Value<size_t>("frames");
  for (size_t i = 0; i < num_frames; ++i) {
    std::istringstream stream = reader.Next("frame");
    FrameState frame;
    FrameRecord& r = frame.record;
    int method = 0;
    int anchor_check = 0;
    std::string jump, jump_deg;
    if (!(stream >> r.name >> r.image_id >> frame.anchor >> frame.registered >> frame.retried >>
          frame.scene_depth >> r.registered >> method >> r.num_spatial >> r.num_retrieval >>
          r.num_temporal >> r.num_correspondences >> r.num_inliers >> r.mean_reproj_error_px >>
          r.time_ms >> r.prior_gated >> jump >> jump_deg >> anchor_check >> frame.track_root >>
          frame.confirmed >> frame.held) ||
        method < 0 || method > static_cast<int>(RegistrationMethod::kBridged) || anchor_check < 0 ||
        anchor_check > static_cast<int>(AnchorCheck::kDropped)) {
      reader.Fail(reader.line(), "malformed frame line");
    }
    if (!(stream >> frame.rival_ratio) || frame.rival_ratio < 0.0) {
      reader.Fail(reader.line(), "malformed rival ratio");
    }
    if (frame.rival_ratio > 0.0) {
      Eigen::Quaterniond& q = frame.rival_from_world.rotation;
      Eigen::Vector3d& t = frame.rival_from_world.translation;
      if (!(stream >> q.w() >> q.x() >> q.y() >> q.z() >> t.x() >> t.y() >> t.z()) ||
          std::abs(q.norm() - 1.0) > 1e-6) {
        reader.Fail(reader.line(), "malformed rival pose");
      }
    }
    r.method = static_cast<RegistrationMethod>(method);
    r.anchor_check = static_cast<AnchorCheck>(anchor_check);
    try {
      r.anchor_jump = ParseOptional(jump);
      r.anchor_jump_deg = ParseOptional(jump_deg);
    } catch (const std::exception&) {
      reader.Fail(reader.line(), "malformed anchor jump");
    }
    state.frames.push_back(std::move(frame));
  }
  for (const FrameState& frame : state.frames) {
    if (frame.track_root < -1 || frame.track_root >= static_cast<long>(num_frames)) {
      reader.Fail(reader.line(), "a track root beyond the frames");
    }
  }
  for (const size_t index : state.registration_order) {
    if (index >= num_frames) reader.Fail(reader.line(), "registration_order beyond the frames");
  }
  for (const size_t index : state.pending_retries) {
    if (index >= num_frames) reader.Fail(reader.line(), "pending_retries beyond the frames");
  }
  return state;
}

void WriteCheckpoint(const Reconstruction& model, const RegistrationState& state,
                     const fs::path& folder) {
  AtomicOutputDir output(folder, /*overwrite=*/true);
  WriteReconstructionBinary(model, output.path());
  WriteRegistrationState(state, output.path() / "state.txt");
  output.Commit();
}

RegistrationState ReadCheckpoint(const fs::path& folder, Reconstruction* model) {
  RequireDirectory(folder, "checkpoint");
  RegistrationState state = ReadRegistrationState(folder / "state.txt");
  *model = ReadReconstructionBinary(folder);
  return state;
}

}  // namespace anchorloc
