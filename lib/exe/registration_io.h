// What sequential_register and single_image_register share: their path
// options, the frames and retrieval lists they read, and the files every
// registration writes.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "exe/option_manager.h"
#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/registration_log.h"

namespace anchorloc {

struct RegistrationPaths {
  std::string database_path;
  std::string input_path;
  std::string output_path;
  std::string image_list_path;      // empty: DefaultFrameNames
  std::string retrieval_list_path;  // empty: the database's verified partners
  bool overwrite = false;
};

// Adds --database_path, --input_path, --output_path (required),
// --image_list_path, --retrieval_list_path and --overwrite; the help of the
// database, the input and the frame list is the command's own.
void AddRegistrationPathOptions(const std::string& database_help, const std::string& input_help,
                                const std::string& image_list_help, RegistrationPaths* paths,
                                OptionManager* manager);

// The frames to register, in time order, and the retrieval lists replacing
// the database ranking (empty without --retrieval_list_path).
struct RegistrationInputs {
  std::vector<std::string> frames;
  std::map<image_t, std::vector<image_t>> retrieval;
};

// Reads the frame list (or DefaultFrameNames) and the retrieval lists, and
// logs what the input holds; throws if there is no frame to register.
RegistrationInputs ReadRegistrationInputs(const RegistrationPaths& paths, const Database& database,
                                          const Reconstruction& model, bool require_anchor_list);

// The frames without --image_list_path, by name: the database images outside
// `model`, plus the anchors anchor_register listed in INPUT/anchors.txt (in
// the model). Throws if an anchor listed there is not in the model, or if the
// list is missing and `require_anchor_list` (the anchors could not be told
// from the reference).
std::vector<std::string> DefaultFrameNames(const Database& database, const Reconstruction& model,
                                           const std::filesystem::path& input_path,
                                           bool require_anchor_list);

// Reads --image_list_path and throws, naming the list, its line and the
// database, at the first frame the database lacks.
std::vector<std::string> ReadFrameList(const std::filesystem::path& list_path,
                                       const Database& database);

// Writes the model (COLMAP binary), trajectory.txt (TUM, registered frames in
// frame order) and registration_log.csv into `folder`.
void WriteRegistrationOutputs(const Reconstruction& model, const std::vector<FrameRecord>& frames,
                              const std::filesystem::path& folder);

}  // namespace anchorloc
