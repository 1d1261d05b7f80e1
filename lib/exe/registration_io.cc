#include "exe/registration_io.h"

#include <algorithm>
#include <unordered_set>

#include <glog/logging.h>

#include "eval/trajectory.h"
#include "eval/trajectory_io.h"
#include "scene/reconstruction_io.h"
#include "sfm/retrieval_candidates.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {

void AddRegistrationPathOptions(const std::string& database_help, const std::string& input_help,
                                const std::string& image_list_help, RegistrationPaths* paths,
                                OptionManager* manager) {
  manager->AddRequired("database_path", &paths->database_path, database_help);
  manager->AddRequired("input_path", &paths->input_path, input_help);
  manager->AddRequired("output_path", &paths->output_path, "output folder");
  manager->AddDefault("image_list_path", &paths->image_list_path, image_list_help);
  manager->AddDefault("retrieval_list_path", &paths->retrieval_list_path,
                      "retrieval candidates: colmap vocab_tree_retriever output or "
                      "'query reference' pairs (default: database verified partners)");
  manager->AddDefault("overwrite", &paths->overwrite, "replace an existing --output_path");
}

RegistrationInputs ReadRegistrationInputs(const RegistrationPaths& paths, const Database& database,
                                          const Reconstruction& model, bool require_anchor_list) {
  RegistrationInputs inputs;
  inputs.frames = paths.image_list_path.empty()
                      ? DefaultFrameNames(database, model, paths.input_path, require_anchor_list)
                      : ReadFrameList(paths.image_list_path, database);
  if (inputs.frames.empty()) ThrowError("no frames to register");
  if (!paths.retrieval_list_path.empty()) {
    inputs.retrieval = ReadRetrievalListIds(paths.retrieval_list_path, database);
    LOG(INFO) << paths.retrieval_list_path << ": retrieval lists of " << inputs.retrieval.size()
              << " images";
  }
  LOG(INFO) << "input " << paths.input_path << ": " << model.NumImages() << " images, "
            << model.NumPoints3D() << " points; " << inputs.frames.size() << " frames";
  return inputs;
}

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
  // The stretches of frames tracked from a relocalised frame no anchor
  // confirmed (registration_log.csv's track column), "first to last".
  size_t num_trusted = 0, num_unconfirmed = 0;
  std::vector<std::string> stretches;
  const FrameRecord* first = nullptr;
  const FrameRecord* last = nullptr;
  const auto close_stretch = [&] {
    if (first != nullptr) {
      stretches.push_back(first == last ? first->name : StrCat(first->name, " to ", last->name));
    }
    first = last = nullptr;
  };
  for (const FrameRecord& frame : frames) {
    if (!frame.registered) continue;
    trajectory.Add(frame.name, model.GetImage(frame.image_id).cam_from_world);
    num_trusted += frame.confidence == TrackConfidence::kTrusted ? 1 : 0;
    if (frame.confidence != TrackConfidence::kUnconfirmed) {
      close_stretch();
      continue;
    }
    ++num_unconfirmed;
    if (first == nullptr) first = &frame;
    last = &frame;
  }
  close_stretch();
  std::vector<std::string> comments;
  if (num_trusted + num_unconfirmed > 0) {
    comments.push_back(StrCat("track: ", num_trusted, " frames trusted (tracked from an anchor or ",
                              "confirmed by one), ", num_unconfirmed,
                              " unconfirmed (from a relocalised frame no anchor confirmed; maybe "
                              "on a repeated part)"));
    for (const std::string& stretch : stretches) comments.push_back("unconfirmed: " + stretch);
  }
  WriteTumTrajectory(trajectory, folder / "trajectory.txt", comments);
  WriteRegistrationLog(frames, folder / "registration_log.csv");
}

}  // namespace anchorloc
