#include "exe/evaluate_trajectory.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <unordered_set>

#include <glog/logging.h>

#include "eval/evaluation_outputs.h"
#include "eval/trajectory_io.h"
#include "eval/truth_check.h"
#include "exe/option_manager.h"
#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr const char* kCommand = "evaluate_trajectory";
constexpr const char* kUsage =
    "evaluate_trajectory --ground_truth_path GT --estimate_path E1 [--estimate_path E2 ...]\n"
    "                    [--label NAME ...] [--image_list_path FRAMES] [--reference_path REF]\n"
    "                    [--alignment none|se3|sim3] [--name_match full|basename]\n"
    "                    [--output_path REPORT_DIR] [--Evaluation.thresholds 1,2,5]\n"
    "                    [--Evaluation.mm_per_unit 1] [--database_path DB]\n"
    "Models are COLMAP folders (binary or text) or TUM files; frames pair by image name.\n"
    "Errors are in mm, taking one model unit as --Evaluation.mm_per_unit mm (1000 for\n"
    "models in metres). A model of its own world frame (colmap mapper) needs --alignment.\n"
    "With --database_path, the truth is checked against the verified matches of its images.";

// "1,2,5" -> {1, 2, 5}; throws naming the option on anything else.
std::vector<double> ParseThresholds(const std::string& text) {
  std::vector<double> thresholds;
  for (const std::string& field : StringSplit(text, ",")) {
    const std::string trimmed = StringTrim(field);
    size_t consumed = 0;
    double value = 0;
    try {
      value = std::stod(trimmed, &consumed);
    } catch (const std::exception&) {
      consumed = 0;
    }
    if (trimmed.empty() || consumed != trimmed.size()) {
      ThrowError("--Evaluation.thresholds '", text, "': '", trimmed, "' is not a number");
    }
    thresholds.push_back(value);
  }
  return thresholds;
}

// The model of a COLMAP model folder, read once (its poses and cameras); none
// for a TUM file.
std::optional<Reconstruction> ReadModelIfFolder(const std::string& path) {
  std::error_code error;
  if (!fs::is_directory(path, error)) return std::nullopt;
  return ReadReconstruction(path);
}

// The poses at `path`: those of `model` if it was read from it, else the TUM
// file's.
Trajectory PosesOf(const std::optional<Reconstruction>& model, const std::string& path) {
  return model ? TrajectoryFromReconstruction(*model, path) : ReadTrajectory(path);
}

// Sets each image's camera in `model` into `cameras`, by the image's name
// (its base name with by_base_name).
void SetCamerasByName(const Reconstruction& model, bool by_base_name,
                      std::unordered_map<std::string, Camera>* cameras) {
  for (const image_t image_id : model.ImageIds()) {
    const Image& image = model.GetImage(image_id);
    (*cameras)[by_base_name ? BaseName(image.name) : image.name] = model.GetCamera(image.camera_id);
  }
}

// The default label of an estimate: its folder or file name (a trailing
// numeric model folder such as sparse/0 takes its parent's name too).
std::string DefaultLabel(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  std::string label = fs::is_regular_file(p) ? p.stem().string() : p.filename().string();
  const bool numeric = !label.empty() && label.find_first_not_of("0123456789") == std::string::npos;
  if (numeric && !p.parent_path().filename().empty()) {
    label = p.parent_path().filename().string() + "/" + label;
  }
  return label.empty() ? path : label;
}

std::vector<std::string> MakeLabels(const std::vector<std::string>& paths,
                                    const std::vector<std::string>& given) {
  if (!given.empty()) {
    if (given.size() != paths.size()) {
      ThrowError("--label given ", given.size(), " times for ", paths.size(),
                 " --estimate_path; give one label per estimate or none");
    }
    return given;
  }
  std::vector<std::string> labels;
  std::unordered_set<std::string> seen;
  bool unique = true;
  for (const std::string& path : paths) {
    labels.push_back(DefaultLabel(path));
    unique = seen.insert(labels.back()).second && unique;
  }
  return unique ? labels : paths;
}

}  // namespace

int RunEvaluateTrajectory(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    std::string ground_truth_path;
    std::vector<std::string> estimate_paths;
    std::vector<std::string> labels_given;
    std::string image_list_path;
    std::string reference_path;
    std::string alignment = "none";
    std::string name_match = "full";
    std::string output_path;
    bool overwrite = false;
    std::string thresholds = "1,2,5";
    std::string database_path;
    EvaluationOptions options;
    TruthCheckOptions truth_check_options;
    PlotOptions plot_options;

    OptionManager manager(kCommand, kUsage);
    manager.AddRequired("ground_truth_path", &ground_truth_path,
                        "truth: COLMAP model folder or TUM file");
    manager.AddRepeated("estimate_path", &estimate_paths,
                        "estimate to evaluate (repeatable): COLMAP model folder or TUM file");
    manager.AddRepeated("label", &labels_given,
                        "name of each estimate in the table, in --estimate_path order "
                        "(default: folder or file name)");
    manager.AddDefault("image_list_path", &image_list_path,
                       "frames to evaluate (the query frames), one image name a line; a frame "
                       "no estimate holds counts as not registered (default: every truth "
                       "frame not in --reference_path)");
    manager.AddDefault("reference_path", &reference_path,
                       "reference model whose images are excluded from the evaluation (images "
                       "a mapper left out of it are not: give --image_list_path instead); its "
                       "cameras calibrate the truth check of a TUM truth");
    manager.AddDefault("alignment", &alignment,
                       "none | se3 | sim3: how each estimate is aligned to the truth");
    manager.AddDefault("name_match", &name_match,
                       "full | basename: pair frames by their whole image names, or by the "
                       "names without folders (a truth named 000017.png for query/000017.png)");
    manager.AddDefault("output_path", &output_path,
                       "report folder (metrics.json, errors.csv, report.md, PNG plots)");
    manager.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
    manager.AddDefault("Evaluation.thresholds", &thresholds,
                       "position-error thresholds in mm, ascending, comma separated");
    manager.AddDefault("Evaluation.mm_per_unit", &options.mm_per_unit,
                       "millimetres per model unit (1000 for models in metres)");
    manager.AddDefault("Evaluation.alignment_max_error_mm", &options.alignment_max_error_mm,
                       "se3/sim3: RANSAC inlier threshold on camera centres, mm");
    manager.AddDefault("Evaluation.alignment_min_num_frames", &options.alignment_min_num_frames,
                       "se3/sim3: fewest common frames to align (>= 3)");
    manager.AddDefault("Evaluation.alignment_max_num_trials", &options.alignment_max_num_trials,
                       "se3/sim3: RANSAC trial bound");
    manager.AddDefault("Evaluation.alignment_confidence", &options.alignment_confidence,
                       "se3/sim3: RANSAC confidence, in (0, 1)");
    manager.AddDefault("Evaluation.random_seed", &options.random_seed,
                       "se3/sim3: RANSAC sampler seed");
    manager.AddDefault("database_path", &database_path,
                       "COLMAP database of the truth's images: each true pose is checked "
                       "against the verified matches of its image (report section \"Ground "
                       "truth against the matches\", a warning per frame that disagrees), "
                       "with a truth model's cameras, else the database's");
    manager.AddDefault("TruthCheck.max_error_px", &truth_check_options.max_error_px,
                       "a frame disagrees with its images if even its best verified pair has a "
                       "median Sampson error above this, px");
    manager.AddDefault("TruthCheck.min_num_matches", &truth_check_options.min_num_matches,
                       "pairs with fewer verified inlier matches are left out of the check");
    manager.AddCheck("TruthCheck", [&] { return truth_check_options.Check(); });
    manager.AddDefault("Plot.top_view", &plot_options.top_view,
                       "plane of the top-view plot: pca | xy | xz | yz");
    manager.AddDefault("Plot.panel_size_px", &plot_options.panel_size_px,
                       "longer side of each top-view panel, pixels");
    manager.AddCheck("Plot", [&] { return plot_options.Check(); });
    const ParseStatus status = manager.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;

    if (estimate_paths.empty()) ThrowError("give at least one --estimate_path");
    options.alignment = ParseAlignmentType(alignment);
    if (name_match != "full" && name_match != "basename") {
      ThrowError("--name_match '", name_match, "': expected full or basename");
    }
    const bool by_base_name = name_match == "basename";
    options.thresholds_mm = ParseThresholds(thresholds);
    manager.ThrowIfInvalid("Evaluation", [&] { return options.Check(); });
    const std::vector<std::string> labels = MakeLabels(estimate_paths, labels_given);

    // Claim the output first so that a refused folder fails before the work.
    std::unique_ptr<AtomicOutputDir> output;
    if (!output_path.empty()) output = std::make_unique<AtomicOutputDir>(output_path, overwrite);

    // A truth model folder is read once: its poses, and its calibrated cameras
    // for the truth check.
    const std::optional<Reconstruction> truth_model = ReadModelIfFolder(ground_truth_path);
    Trajectory truth = PosesOf(truth_model, ground_truth_path);
    if (by_base_name) truth = WithBaseNames(truth, ground_truth_path);
    LOG(INFO) << "ground truth " << ground_truth_path << ": " << truth.Size()
              << " frames; errors in mm, one model unit taken as " << options.mm_per_unit
              << " mm (--Evaluation.mm_per_unit)";
    EvaluationInputs inputs;
    // A reference model folder is read once: its images are excluded, and
    // its cameras calibrate the truth check where the truth has none.
    const std::optional<Reconstruction> reference_model = ReadModelIfFolder(reference_path);
    // The database's verified matches between truth frames, read once for
    // the truth's check and each estimate's.
    std::optional<TruthFrameMatches> truth_matches;
    // The cameras of the truth check, by the truth's names: a truth model's
    // calibrated cameras; for a TUM truth the reference model's (by the
    // database's camera ids: the query shares them), else the database's.
    std::unordered_map<std::string, Camera> truth_cameras;
    if (!database_path.empty()) {
      inputs.database_path = database_path;
      truth_matches = ReadTruthFrameMatches(Database::Open(database_path), truth, by_base_name);
      if (truth_model) {
        SetCamerasByName(*truth_model, by_base_name, &truth_cameras);
      } else if (reference_model) {
        for (const auto& [image_id, image] : truth_matches->images) {
          if (reference_model->ExistsCamera(image.camera.camera_id)) {
            truth_cameras[image.frame_name] = reference_model->GetCamera(image.camera.camera_id);
          }
        }
      }
      inputs.truth_check =
          CheckTruthAgainstMatches(*truth_matches, truth, truth_check_options, &truth_cameras);
      const std::vector<const FrameTruthCheck*> disagreeing = inputs.truth_check->Disagreeing();
      LOG(INFO) << "ground truth against " << database_path << ": "
                << inputs.truth_check->frames.size() << " frames in "
                << inputs.truth_check->num_pairs << " verified pairs, median best-pair Sampson "
                << "error " << inputs.truth_check->MedianBestPairErrorPx() << " px; "
                << disagreeing.size() << " frames disagree with their images";
      for (const FrameTruthCheck* frame : disagreeing) {
        LOG(WARNING) << "the truth of " << frame->name << " disagrees with its images: even "
                     << "its best pair (with " << frame->best_partner << ") has a median "
                     << "Sampson error of " << frame->best_pair_error_px << " px (at most "
                     << truth_check_options.max_error_px << "); errors against it are not the "
                     << "estimates' own";
      }
    }
    std::unordered_set<std::string> excluded;
    if (!reference_path.empty()) {
      const Trajectory reference = PosesOf(reference_model, reference_path);
      for (const std::string& name : reference.Names()) {
        excluded.insert(by_base_name ? BaseName(name) : name);
      }
    }
    std::vector<std::string> image_list;
    if (!image_list_path.empty()) {
      image_list = ReadImageList(image_list_path);
      if (image_list.empty()) ThrowError(image_list_path, ": the image list is empty");
      if (by_base_name) {
        for (std::string& name : image_list) name = BaseName(name);
      }
    }
    const std::vector<std::string> frames = SelectEvaluationFrames(truth, image_list, excluded);
    const size_t num_candidates = image_list.empty() ? truth.Size() : image_list.size();
    inputs.num_excluded_reference_frames = num_candidates - frames.size();
    if (frames.empty()) {
      ThrowError("no frames to evaluate (", num_candidates, " candidates, ",
                 inputs.num_excluded_reference_frames, " of them reference images)");
    }
    LOG(INFO) << "evaluating " << frames.size() << " frames"
              << (excluded.empty() ? ""
                                   : StrCat(" (", inputs.num_excluded_reference_frames,
                                            " reference images excluded)"));

    std::vector<EstimateEvaluation> evaluations;
    for (size_t e = 0; e < estimate_paths.size(); ++e) {
      // A model folder is read once: its poses, and its cameras, with which
      // its poses are checked against the matches (the truth's elsewhere).
      const std::optional<Reconstruction> estimate_model = ReadModelIfFolder(estimate_paths[e]);
      Trajectory estimate = PosesOf(estimate_model, estimate_paths[e]);
      if (by_base_name) estimate = WithBaseNames(estimate, estimate_paths[e]);
      evaluations.push_back(EvaluateEstimate(truth, estimate, frames, options, labels[e]));
      const EstimateEvaluation& evaluation = evaluations.back();
      if (evaluation.summary.num_registered == 0) {
        LOG(WARNING) << labels[e] << ": none of its " << estimate.Size()
                     << " images is an evaluated frame; do the image names match the "
                        "truth's (e.g. a folder prefix: --name_match basename)?";
      }
      const std::string hint = FrameMismatchHint(truth, estimate, frames, options, evaluation);
      if (!hint.empty()) LOG(WARNING) << labels[e] << ": " << hint;
      if (inputs.truth_check) {
        std::unordered_map<std::string, Camera> estimate_cameras = truth_cameras;
        if (estimate_model) SetCamerasByName(*estimate_model, by_base_name, &estimate_cameras);
        inputs.estimate_match_checks.push_back(
            CheckEstimateAgainstMatches(*truth_matches, truth, *inputs.truth_check, estimate,
                                        evaluation, truth_check_options, &estimate_cameras));
        const EstimateMatchCheck& match = inputs.estimate_match_checks.back();
        LOG(INFO) << labels[e] << " against the matches: median pair Sampson error "
                  << match.median_error_px << " px at its poses, " << match.truth_median_error_px
                  << " px at the true poses of the same " << match.num_frames
                  << " frames; lower on " << match.num_below_truth;
      }
      const AlignmentResult& alignment_result = evaluation.alignment;
      std::string alignment_text = "no alignment";
      if (alignment_result.type != AlignmentType::kNone) {
        alignment_text = StrCat(AlignmentTypeName(alignment_result.type), " alignment ",
                                alignment_result.success ? "on " : "FAILED on ",
                                alignment_result.num_common_frames, " common frames, ",
                                alignment_result.num_inliers, " inliers, scale ",
                                alignment_result.truth_from_estimate_world.scale);
      }
      LOG(INFO) << labels[e] << " (" << estimate_paths[e]
                << "): " << evaluation.summary.num_registered << " of " << frames.size()
                << " frames registered; " << alignment_text;
    }

    std::cout << FormatResultsTable(evaluations, options) << std::flush;

    if (output) {
      inputs.ground_truth_path = ground_truth_path;
      inputs.estimate_paths = estimate_paths;
      inputs.image_list_path = image_list_path;
      inputs.reference_path = reference_path;
      inputs.num_truth_frames = truth.Size();
      inputs.paired_comparison = ComparePairedOverCommonFrames(evaluations);
      WriteEvaluationOutputs(output->path(), truth, evaluations, options, plot_options, inputs);
      output->Commit();
      LOG(INFO) << "wrote " << output->final_path().string();
    }
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
