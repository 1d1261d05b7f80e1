#include "exe/synthesize_inspection.h"

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <glog/logging.h>

#include "exe/option_manager.h"
#include "synthetic/inspection_dataset.h"
#include "synthetic/inspection_marks.h"
#include "synthetic/inspection_parameters.h"
#include "util/error.h"
#include "util/file.h"
#include "util/timer.h"

namespace anchorloc {
namespace {

constexpr const char* kCommand = "synthesize_inspection";
constexpr const char* kUsage =
    "synthesize_inspection --output_path OUT [--preset P] [--scene_path SCENE]\n"
    "                      [--num_frames N] [--Section.field value ...]\n"
    "Renders a borescope inspection of an annular combustion chamber: reference passes\n"
    "db1, db2 and the query pass, with the ground truth (COLMAP text model, mm), the\n"
    "insert-point labels and scene.txt; with --Marks.num_labels, defect marks with their\n"
    "true 3D spots. Same parameters and seed: byte-identical output.\n"
    "The defaults below are those of the chosen preset (or scene file).";

// The value of `--name value` or `--name=value` in argv, or "" if absent:
// the preset decides the other options' defaults, so it is read first.
std::string FindArgument(int argc, char** argv, const std::string& name) {
  const std::string flag = "--" + name;
  std::string value;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == flag && i + 1 < argc) {
      value = argv[i + 1];
    } else if (argument.rfind(flag + "=", 0) == 0) {
      value = argument.substr(flag.size() + 1);
    }
  }
  return value;
}

}  // namespace

int RunSynthesizeInspection(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    std::string preset = FindArgument(argc, argv, "preset");
    std::string scene_path = FindArgument(argc, argv, "scene_path");
    InspectionDatasetOptions options;
    if (!scene_path.empty()) {
      std::string scene_preset;
      options = ReadSceneFile(scene_path, &scene_preset);
      if (preset.empty()) preset = scene_preset;
    } else {
      if (preset.empty()) preset = "default";
      options = InspectionPreset(preset);
    }

    std::string output_path;
    bool overwrite = false;
    int num_frames = 0;
    int num_threads = 0;
    InspectionMarkOptions marks;
    OptionManager manager(kCommand, kUsage);
    manager.AddRequired("output_path", &output_path, "dataset folder to write");
    manager.AddDefault("preset", &preset,
                       "default | test | test_dash | test_faint_dash | test_blurred_dash (the "
                       "test preset with issue #16's dash stresses): the base of every other "
                       "option");
    manager.AddDefault("scene_path", &scene_path,
                       "scene.txt of an earlier run: its parameters are the base instead");
    manager.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
    manager.AddDefault("num_frames", &num_frames,
                       "frames in every pass (0: each pass's own Db1/Db2/Query.num_frames)");
    manager.AddDefault("num_threads", &num_threads,
                       "render threads (0: all cores); no effect on the output");
    manager.AddDefault("Marks.num_labels", &marks.num_labels,
                       "spots to mark for locate_points (OUT/marks.txt, the truth in "
                       "OUT/ground_truth/marks.txt); 0: none");
    manager.AddDefault("Marks.views_per_label", &marks.views_per_label,
                       "query frames marking each spot, at most");
    manager.AddDefault("Marks.border_fraction", &marks.border_fraction,
                       "marks keep this fraction of the width and height off the border");
    manager.AddDefault("Marks.view_border_fraction", &marks.view_border_fraction,
                       "the best reference view shows the spot this share of its size inside");
    manager.AddDefault("Marks.min_frame_gap", &marks.min_frame_gap,
                       "frames marking one spot lie at least this many frames apart");
    manager.AddDefault("Marks.max_incidence_deg", &marks.max_incidence_deg,
                       "marking frames see the spot at most this far off its normal (deg)");
    manager.AddDefault("Marks.max_distance_mm", &marks.max_distance_mm,
                       "and at most this far from it (mm)");
    manager.AddDefault("Marks.seed", &marks.seed, "seeds the spots and frames");
    for (const InspectionParameter& parameter : InspectionParameters(&options)) {
      std::visit([&](auto* value) { manager.AddDefault(parameter.name, value, parameter.help); },
                 parameter.value);
    }
    manager.AddCheck("scene", [&] { return num_frames >= 0 && num_threads >= 0; });
    const ParseStatus status = manager.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;
    if (num_frames > 0) {
      options.db1.num_frames = options.db2.num_frames = options.query.num_frames = num_frames;
    }
    options.render.num_threads = num_threads;
    manager.ThrowIfInvalid("scene", [&] { return options.Check(); });
    manager.ThrowIfInvalid("Marks", [&] { return marks.Check(); });

    AtomicOutputDir output(output_path, overwrite);
    Timer timer;
    const InspectionDataset dataset = WriteInspectionDataset(options, preset, output.path());
    if (marks.num_labels > 0) {
      const std::vector<InspectionMark> written = MakeInspectionMarks(dataset, marks);
      WriteInspectionMarks(written, output.path());
      LOG(INFO) << "marked " << written.size() << " views of the spots";
    }
    output.Commit();
    size_t num_anchors = 0;
    for (const auto& label : dataset.anchor_labels) num_anchors += label.second ? 1 : 0;
    LOG(INFO) << "wrote " << dataset.ground_truth.NumImages() << " frames (" << num_anchors
              << " see the insert point) to " << output.final_path().string() << " in "
              << timer.ElapsedSeconds() << " s";
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
