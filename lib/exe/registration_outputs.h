// What sequential_register and single_image_register share: the default
// frame list and the files every registration writes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/sequential_registration.h"

namespace anchorloc {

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
