#include "exe/registration_outputs.h"

#include <algorithm>
#include <unordered_set>

#include "eval/trajectory.h"
#include "eval/trajectory_io.h"
#include "scene/reconstruction_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {

std::vector<std::string> DefaultFrameNames(const Database& database, const Reconstruction& model,
                                           const std::filesystem::path& input_path,
                                           bool require_anchor_list) {
  std::unordered_set<std::string> in_model;
  for (const image_t id : model.ImageIds()) in_model.insert(model.GetImage(id).name);
  std::vector<std::string> frames;
  for (const DatabaseImage& image : database.ReadAllImages()) {
    if (in_model.count(image.name) == 0) frames.push_back(image.name);
  }
  const std::filesystem::path anchors = input_path / "anchors.txt";
  if (!std::filesystem::exists(anchors)) {
    if (require_anchor_list) {
      ThrowError(anchors.string(),
                 " is missing, so the anchors cannot be told from the "
                 "reference; give --image_list_path (the frames in time order, anchors included)");
    }
  } else {
    for (const std::string& name : ReadImageList(anchors)) {
      if (in_model.count(name) == 0) {
        ThrowError(anchors.string(), ": anchor '", name, "' is not in the input model");
      }
      frames.push_back(name);
    }
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

std::vector<std::string> ReadFrameList(const std::filesystem::path& list_path,
                                       const Database& database) {
  std::vector<std::string> names = ReadImageList(list_path);
  if (names.empty()) ThrowError(list_path.string(), ": the image list is empty");
  std::unordered_set<std::string> in_database;
  for (const DatabaseImage& image : database.ReadAllImages()) in_database.insert(image.name);
  for (const std::string& name : names) {
    if (in_database.count(name) != 0) continue;
    // ReadImageList drops blank and comment lines; find the line again.
    const std::vector<std::string> lines = ReadLines(list_path);
    size_t line = 0;
    while (line < lines.size() && StringTrim(lines[line]) != name) ++line;
    ThrowError(list_path.string(), ": line ", line + 1, ": frame '", name, "' is not an image of ",
               database.path().string());
  }
  return names;
}

void WriteRegistrationOutputs(const Reconstruction& model, const std::vector<FrameRecord>& frames,
                              const std::filesystem::path& folder) {
  WriteReconstructionBinary(model, folder);
  Trajectory trajectory;
  for (const FrameRecord& frame : frames) {
    if (frame.registered) trajectory.Add(frame.name, model.GetImage(frame.image_id).cam_from_world);
  }
  WriteTumTrajectory(trajectory, folder / "trajectory.txt");
  WriteRegistrationLog(frames, folder / "registration_log.csv");
}

}  // namespace anchorloc
