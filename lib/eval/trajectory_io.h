// Reading and writing trajectories as TUM text files or COLMAP model folders.
//
// TUM file (one frame a line, '#' starts a comment, blank lines ignored):
//   name tx ty tz qx qy qz qw
// `name` is the image name (or a frame index, matched as text); (tx, ty, tz) is
// the camera centre in world coordinates and (qx, qy, qz, qw) the unit
// quaternion of the world_from_cam rotation. Names cannot contain whitespace.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "eval/trajectory.h"

namespace anchorloc {

// Reads a TUM trajectory file; throws anchorloc::Error naming the file, the
// line and the problem on malformed input (wrong field count, non-numbers,
// non-finite values, zero quaternion, duplicate names).
Trajectory ReadTumTrajectory(const std::filesystem::path& path);

// Writes a TUM trajectory file with a comment header (and `comments`, each a
// '#' line after it); numbers are written with
// 17 significant digits, so reading back loses only the rounding of the
// centre/rotation conversion (relative ~1e-16).
// Throws if a name is empty or contains whitespace, or the file cannot be written.
void WriteTumTrajectory(const Trajectory& trajectory, const std::filesystem::path& path,
                        const std::vector<std::string>& comments = {});

// A TUM file written a frame at a time, as WriteTumTrajectory writes it; with
// flush_each_line every line reaches the file at once (a live run's poses).
// Throws as WriteTumTrajectory does.
class TumTrajectoryWriter {
 public:
  TumTrajectoryWriter(const std::filesystem::path& path,
                      const std::vector<std::string>& comments = {}, bool flush_each_line = false);
  void Append(const std::string& name, const Rigid3d& cam_from_world);
  void Flush();

 private:
  std::filesystem::path path_;
  std::ofstream file_;
  bool flush_each_line_;
};

// Reads a trajectory from a COLMAP model folder (binary or text; registered
// images only) or, if `path` is a regular file, from a TUM file.
Trajectory ReadTrajectory(const std::filesystem::path& path);

// Reads an image list (COLMAP's --image_list_path): one image name a line,
// surrounding whitespace trimmed, blank lines and '#' comments skipped.
// Throws naming the file and line if a name appears twice.
std::vector<std::string> ReadImageList(const std::filesystem::path& path);

}  // namespace anchorloc
