// Every parameter of an inspection dataset by name ("Combustor.num_swirlers",
// "Query.speed_variation", ...): the command-line knobs and the lines of
// scene.txt, which records a run so that it can be repeated byte for byte.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

#include "synthetic/inspection_dataset.h"

namespace anchorloc {

// One parameter bound to a field of InspectionDatasetOptions.
struct InspectionParameter {
  std::string name;
  std::variant<int*, double*, uint64_t*> value;
  std::string help;  // with the unit
};

// The parameters of `options`, bound to its fields (valid while it lives).
// Sections: seed, Camera, Render, Combustor, Db1, Db2, Query.
std::vector<InspectionParameter> InspectionParameters(InspectionDatasetOptions* options);

// scene.txt: a comment header, "preset = <name>", then "<name> = <value>"
// for every parameter (doubles with 17 significant digits: exact).
std::string FormatSceneFile(const InspectionDatasetOptions& options, const std::string& preset);

// Reads scene.txt: starts from the preset it names, then sets every
// parameter line. Sets *preset if given. Throws anchorloc::Error naming the
// file and line for an unknown name, a bad value or a malformed line.
InspectionDatasetOptions ReadSceneFile(const std::filesystem::path& path,
                                       std::string* preset = nullptr);

}  // namespace anchorloc
