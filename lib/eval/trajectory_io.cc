#include "eval/trajectory_io.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <unordered_map>

#include "scene/reconstruction_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr int kNumTumFields = 8;
// Largest camera centre coordinate a TUM file may hold (file units).
constexpr double kMaxCoordinate = 1e300;

// Parses a whole field as a finite double; throws naming the location otherwise.
double ParseFiniteDouble(const std::string& field, const std::string& location, const char* what) {
  size_t consumed = 0;
  double value = 0;
  try {
    value = std::stod(field, &consumed);
  } catch (const std::exception&) {
    consumed = 0;
  }
  if (consumed == 0 || consumed != field.size()) {
    ThrowError(location, ": ", what, " '", field, "' is not a number");
  }
  if (!std::isfinite(value)) {
    ThrowError(location, ": ", what, " '", field, "' is not finite");
  }
  return value;
}

bool HasWhitespace(const std::string& text) {
  for (const char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) return true;
  }
  return false;
}

}  // namespace

Trajectory ReadTumTrajectory(const fs::path& path) {
  RequireFile(path, "TUM trajectory");
  const std::vector<std::string> lines = ReadLines(path);
  Trajectory trajectory;
  static const char* const kFieldNames[kNumTumFields] = {"name", "tx", "ty", "tz",
                                                         "qx",   "qy", "qz", "qw"};
  for (size_t line_index = 0; line_index < lines.size(); ++line_index) {
    const std::string line = StringTrim(lines[line_index]);
    if (line.empty() || line[0] == '#') continue;
    const std::string location = StrCat(path.string(), ": line ", line_index + 1);
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.size() != kNumTumFields) {
      ThrowError(location, ": expected ", kNumTumFields,
                 " fields 'name tx ty tz qx qy qz qw', found ", fields.size());
    }
    double values[kNumTumFields] = {};
    for (int i = 1; i < kNumTumFields; ++i) {
      values[i] = ParseFiniteDouble(fields[i], location, kFieldNames[i]);
    }
    for (int i = 1; i <= 3; ++i) {
      // Beyond this the rotated centre, a sum of three products, can overflow.
      if (std::abs(values[i]) > kMaxCoordinate) {
        ThrowError(location, ": ", kFieldNames[i], " '", fields[i], "' exceeds ", kMaxCoordinate,
                   " in magnitude");
      }
    }
    const Eigen::Vector3d world_center(values[1], values[2], values[3]);
    // Eigen's constructor takes (w, x, y, z); the file stores x y z w.
    Eigen::Quaterniond world_from_cam(values[7], values[4], values[5], values[6]);
    // Scaled by its largest coefficient first: the squared norm of finite
    // coefficients near 1e308 overflows, and dividing by that infinite norm
    // gave a zero quaternion.
    const double largest = world_from_cam.coeffs().cwiseAbs().maxCoeff();
    if (largest < 1e-12) ThrowError(location, ": quaternion has zero norm");
    world_from_cam.coeffs() /= largest;
    world_from_cam.normalize();
    const Rigid3d cam_from_world = Rigid3d(world_from_cam, world_center).Inverse();
    trajectory.Add(fields[0], cam_from_world, location);
  }
  return trajectory;
}

TumTrajectoryWriter::TumTrajectoryWriter(const fs::path& path,
                                         const std::vector<std::string>& comments,
                                         bool flush_each_line)
    : path_(path), file_(path), flush_each_line_(flush_each_line) {
  if (!file_) ThrowError(path.string(), ": cannot open for writing");
  file_ << "# TUM trajectory written by anchorloc\n"
        << "# name tx ty tz qx qy qz qw (camera centre in world, world_from_cam rotation)\n";
  for (const std::string& comment : comments) {
    if (comment.find('\n') != std::string::npos) {
      ThrowError(path.string(), ": a comment line holds a line break");
    }
    file_ << "# " << comment << '\n';
  }
  file_ << std::setprecision(std::numeric_limits<double>::max_digits10);
  if (flush_each_line_) Flush();
}

void TumTrajectoryWriter::Append(const std::string& name, const Rigid3d& cam_from_world) {
  if (name.empty() || HasWhitespace(name) || name[0] == '#') {
    ThrowError(path_.string(), ": frame name '", name,
               "' is empty, starts with '#' or contains whitespace; TUM cannot store it");
  }
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3d& center = world_from_cam.translation;
  const Eigen::Quaterniond& q = world_from_cam.rotation;
  file_ << name << ' ' << center.x() << ' ' << center.y() << ' ' << center.z() << ' ' << q.x()
        << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  if (flush_each_line_) Flush();
}

void TumTrajectoryWriter::Flush() {
  file_.flush();
  if (!file_) ThrowError(path_.string(), ": write error");
}

void WriteTumTrajectory(const Trajectory& trajectory, const fs::path& path,
                        const std::vector<std::string>& comments) {
  TumTrajectoryWriter writer(path, comments);
  for (const std::string& name : trajectory.Names()) writer.Append(name, *trajectory.Find(name));
  writer.Flush();
}

std::vector<std::string> ReadImageList(const fs::path& path) {
  RequireFile(path, "image list");
  const std::vector<std::string> lines = ReadLines(path);
  std::vector<std::string> names;
  std::unordered_map<std::string, size_t> first_line;
  for (size_t line_index = 0; line_index < lines.size(); ++line_index) {
    std::string name = StringTrim(lines[line_index]);
    if (name.empty() || name[0] == '#') continue;
    const auto [it, inserted] = first_line.emplace(name, line_index + 1);
    if (!inserted) {
      ThrowError(path.string(), ": line ", line_index + 1, ": image '", name,
                 "' already listed on line ", it->second);
    }
    names.push_back(std::move(name));
  }
  return names;
}

Trajectory ReadTrajectory(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    return TrajectoryFromReconstruction(ReadReconstruction(path), path.string());
  }
  if (!fs::exists(path, ec)) {
    ThrowError("trajectory ", path.string(),
               " does not exist (expected a COLMAP model folder or a TUM file)");
  }
  return ReadTumTrajectory(path);
}

}  // namespace anchorloc
