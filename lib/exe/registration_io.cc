#include "exe/registration_io.h"

#include <algorithm>
#include <map>
#include <optional>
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

namespace {

// The '#' comments of trajectory.txt: frames per track and per place state,
// and each stretch of uncertain frames with its confidence and, where its
// first frame found another place, how strong and how far that place is.
std::vector<std::string> PlaceComments(const std::vector<FrameRecord>& frames,
                                       const Reconstruction& model) {
  size_t num_trusted = 0, num_unconfirmed = 0;
  std::map<PlaceState, size_t> num_per_state;
  for (const FrameRecord& frame : frames) {
    if (!frame.registered) continue;
    num_trusted += frame.confidence == TrackConfidence::kTrusted ? 1 : 0;
    num_unconfirmed += frame.confidence == TrackConfidence::kUnconfirmed ? 1 : 0;
    if (frame.state != PlaceState::kNone) ++num_per_state[frame.state];
  }
  std::vector<std::string> comments;
  if (num_trusted + num_unconfirmed == 0) return comments;
  comments.push_back(StrCat("track: ", num_trusted, " frames trusted (tracked from an anchor or ",
                            "confirmed by one), ", num_unconfirmed,
                            " unconfirmed (from a relocalised frame no anchor confirmed; maybe "
                            "on a repeated part)"));
  std::vector<std::string> counts;
  for (const auto& [state, count] : num_per_state) {
    counts.push_back(StrCat(count, " ", PlaceStateName(state)));
  }
  comments.push_back(StrCat("state: ", StringJoin(counts, ", "),
                            " (registration_log.csv: state, confidence, rival_ratio, alt_t*)"));
  // Stretches: consecutive registered uncertain frames with one alternative
  // (unregistered frames between them do not end one).
  std::vector<const FrameRecord*> stretch;
  const auto close_stretch = [&] {
    if (stretch.empty()) return;
    double low = 1.0, high = 0.0;
    std::vector<double> offsets;
    std::optional<double> ratio;
    for (const FrameRecord* frame : stretch) {
      low = std::min(low, frame->place_confidence);
      high = std::max(high, frame->place_confidence);
      if (frame->alternative_center) {
        const Eigen::Vector3d center =
            ProjectionCenter(model.GetImage(frame->image_id).cam_from_world);
        offsets.push_back((*frame->alternative_center - center).norm());
        ratio = frame->rival_ratio;
      }
    }
    const std::string names = stretch.size() == 1
                                  ? stretch.front()->name
                                  : StrCat(stretch.front()->name, " to ", stretch.back()->name);
    std::string line = StrCat("uncertain: ", names, ", confidence ", FormatFixed(low, 2));
    if (high > low) line += StrCat(" to ", FormatFixed(high, 2));
    if (ratio && !offsets.empty()) {
      std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
      line += StrCat("; another place fits with ", FormatFixed(*ratio, 2),
                     " of its support (rival_ratio): the stretch would lie ",
                     FormatFixed(offsets[offsets.size() / 2], 3),
                     " units away there (median; alt_tx, alt_ty, alt_tz)");
    }
    comments.push_back(line);
    stretch.clear();
  };
  for (const FrameRecord& frame : frames) {
    if (!frame.registered) continue;
    if (frame.state != PlaceState::kUncertain) {
      close_stretch();
      continue;
    }
    // Another alternative (another track's, or a lost trial's) starts another.
    if (!stretch.empty() && stretch.back()->rival_ratio != frame.rival_ratio) close_stretch();
    stretch.push_back(&frame);
  }
  close_stretch();
  return comments;
}

}  // namespace

void WriteRegistrationOutputs(const Reconstruction& model, const std::vector<FrameRecord>& frames,
                              const std::filesystem::path& folder) {
  WriteReconstructionBinary(model, folder);
  Trajectory trajectory;
  for (const FrameRecord& frame : frames) {
    if (frame.registered) trajectory.Add(frame.name, model.GetImage(frame.image_id).cam_from_world);
  }
  WriteTumTrajectory(trajectory, folder / "trajectory.txt", PlaceComments(frames, model));
  WriteRegistrationLog(frames, folder / "registration_log.csv");
}

}  // namespace anchorloc
