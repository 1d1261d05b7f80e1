#include "exe/anchor_detect.h"

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <unordered_map>
#include <unordered_set>

#include <glog/logging.h>

#include "anchors/anchor_detector.h"
#include "anchors/anchor_io.h"
#include "anchors/image_preprocessing.h"
#include "eval/trajectory_io.h"
#include "exe/option_manager.h"
#include "image/png_io.h"
#include "util/error.h"
#include "util/file.h"
#include "util/timer.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

constexpr const char* kCommand = "anchor_detect";
constexpr const char* kUsage =
    "anchor_detect train   --image_path IMAGES --annotation_path LABELS --output_path MODEL\n"
    "                      [--unlabelled_image_list_path FRAMES]\n"
    "                      [--AnchorDetector.epochs 20] [--AnchorDetector.image_size 128] ...\n"
    "anchor_detect predict --image_path IMAGES --model_path MODEL --image_list_path FRAMES\n"
    "                      --output_path ANCHORS_DIR [--AnchorDetector.num_anchors 32]\n"
    "                      [--annotation_path LABELS]\n"
    "The CNN anchor detector of Taira et al.: a ResNet18 cut after conv3_x scoring whether a\n"
    "frame sees the insert point. train fits it on the frames listed in LABELS ('name 0|1');\n"
    "predict scores every frame of FRAMES and writes ANCHORS_DIR/scores.csv and\n"
    "ANCHORS_DIR/anchors.txt (the num_anchors best, the anchor_register input).";
// Frames decoded and scored at a time by predict (bounds the memory; two
// chunks are held while the next one is decoded).
constexpr size_t kPredictChunk = 128;

// A one-line progress bar on stderr, redrawn in place; silent unless stderr
// is a terminal, so logs and pipes stay clean.
class ProgressBar {
 public:
  ProgressBar() : enabled_(::isatty(STDERR_FILENO) == 1) {}
  ~ProgressBar() { Finish(); }
  void Update(const std::string& prefix, size_t done, size_t total, const std::string& suffix) {
    if (!enabled_ || total == 0) return;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * done / total);
    std::fprintf(stderr, "\r%s [%s%s] %zu/%zu %s\033[K", prefix.c_str(),
                 std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(), done,
                 total, suffix.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void Finish() {
    if (drawn_) std::fprintf(stderr, "\r\033[K");
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
};

std::string FormatFraction(double value) {
  if (std::isnan(value)) return "  -  ";
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "%.3f", value);
  return buffer;
}

void AddCommonOptions(OptionManager* manager, AnchorDetectorOptions* options) {
  manager->AddDefault("AnchorDetector.num_threads", &options->num_threads,
                      "CPU threads for the network and image decoding (0 = every core)");
}

int RunTrain(int argc, char** argv) {
  std::string image_path, annotation_path, output_path, unlabelled_image_list_path;
  bool overwrite = false;
  AnchorDetectorOptions options;
  OptionManager manager("anchor_detect train", kUsage);
  manager.AddRequired("image_path", &image_path, "root folder of the images");
  manager.AddRequired("annotation_path", &annotation_path,
                      "labels: 'image_name 0|1' lines; only these frames are used");
  manager.AddRequired("output_path", &output_path, "model file to write");
  manager.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
  manager.AddDefault("AnchorDetector.image_size", &options.image_size,
                     "longer side of the network input, pixels (aspect ratio kept)");
  manager.AddDefault("AnchorDetector.epochs", &options.epochs, "passes over the training frames");
  manager.AddDefault("AnchorDetector.batch_size", &options.batch_size,
                     "frames per batch, half anchors and half others");
  manager.AddDefault("AnchorDetector.learning_rate", &options.learning_rate,
                     "Adam step size at the first epoch (cosine decay)");
  manager.AddDefault("AnchorDetector.average_fraction", &options.average_fraction,
                     "final fraction of the epochs whose weights are averaged (SWA); "
                     "0 = keep the best epoch");
  manager.AddDefault("AnchorDetector.averaging_learning_rate", &options.averaging_learning_rate,
                     "constant Adam step while averaging");
  manager.AddDefault("AnchorDetector.weight_decay", &options.weight_decay, "Adam L2 weight decay");
  manager.AddDefault("AnchorDetector.margin", &options.margin,
                     "hinge margin m of max(0, m - y * score)");
  manager.AddDefault("AnchorDetector.validation_fraction", &options.validation_fraction,
                     "fraction of each class held out for validation, in [0, 1)");
  manager.AddDefault("AnchorDetector.max_brightness", &options.max_brightness,
                     "augmentation: brightness offset up to +-this (grey levels in [0, 1])");
  manager.AddDefault("AnchorDetector.max_contrast", &options.max_contrast,
                     "augmentation: contrast factor in [1 - c, 1 + c]");
  manager.AddDefault("AnchorDetector.max_shift_fraction", &options.max_shift_fraction,
                     "augmentation: shift up to +-this fraction of each side");
  manager.AddDefault("AnchorDetector.random_flips", &options.random_flips,
                     "augmentation: mirror left-right and top-bottom, each with probability 0.5");
  manager.AddDefault("AnchorDetector.max_zoom", &options.max_zoom,
                     "augmentation: magnification in [1, 1 + z] about the centre (0 = none)");
  manager.AddDefault("AnchorDetector.max_rotation_deg", &options.max_rotation_deg,
                     "augmentation: rotation up to +-this, degrees (0 = none)");
  manager.AddDefault("AnchorDetector.zoom_others_anywhere", &options.zoom_others_anywhere,
                     "augmentation: magnify frames that are not anchors about a random point");
  manager.AddDefault("unlabelled_image_list_path", &unlabelled_image_list_path,
                     "optional frames without labels, e.g. the video to localize, for "
                     "positive-unlabelled training (one image name a line)");
  manager.AddDefault("AnchorDetector.unlabelled_per_batch", &options.unlabelled_per_batch,
                     "with --unlabelled_image_list_path: unlabelled frames in every batch");
  manager.AddDefault("AnchorDetector.unlabelled_prior", &options.unlabelled_prior,
                     "share of the unlabelled frames that see the insert point (fraction)");
  manager.AddDefault("AnchorDetector.random_seed", &options.random_seed,
                     "seeds weights, split, batches and augmentation");
  AddCommonOptions(&manager, &options);
  manager.AddCheck("AnchorDetector", [&] { return options.Check(); });
  const ParseStatus status = manager.Parse(argc, argv);
  if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
  if (status == ParseStatus::kError) return EXIT_FAILURE;

  RequireDirectory(image_path, "image folder");
  std::error_code ec;
  if (fs::exists(output_path, ec) && !overwrite) {
    ThrowError("output path ", output_path, " exists; remove it or pass --overwrite 1");
  }
  const fs::path parent = fs::path(output_path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    ThrowError("output path ", output_path, ": parent folder ", parent.string(), " does not exist");
  }
  const std::vector<AnchorLabel> labels = ReadAnchorLabels(annotation_path);
  std::vector<std::string> names;
  std::vector<bool> is_anchor;
  for (const AnchorLabel& label : labels) {
    names.push_back(label.name);
    is_anchor.push_back(label.is_anchor);
  }
  if (names.empty()) ThrowError(annotation_path, ": no labelled frames");
  const Bitmap first = ReadPng(fs::path(image_path) / names[0]);
  int width = 0, height = 0;
  NetworkInputSize(first.width, first.height, options.image_size, &width, &height);
  const size_t num_anchors = std::count(is_anchor.begin(), is_anchor.end(), true);
  LOG(INFO) << "training on " << names.size() << " labelled frames (" << num_anchors
            << " see the insert point) at " << width << "x" << height << " from " << first.width
            << "x" << first.height;

  const Timer timer;
  ProgressBar bar;
  const std::vector<GreyImage> images =
      LoadNetworkInputs(image_path, names, width, height, options.num_threads,
                        [&](size_t done) { bar.Update("loading", done, names.size(), ""); });
  bar.Finish();
  LOG(INFO) << "loaded " << images.size() << " frames in " << timer.ElapsedSeconds() << " s";
  std::vector<GreyImage> unlabelled;
  if (!unlabelled_image_list_path.empty()) {
    const std::vector<std::string> unlabelled_names = ReadImageList(unlabelled_image_list_path);
    if (unlabelled_names.empty()) {
      ThrowError(unlabelled_image_list_path, ": the unlabelled image list is empty");
    }
    unlabelled = LoadNetworkInputs(
        image_path, unlabelled_names, width, height, options.num_threads,
        [&](size_t done) { bar.Update("loading unlabelled", done, unlabelled_names.size(), ""); });
    bar.Finish();
    LOG(INFO) << "positive-unlabelled training with " << unlabelled.size() << " frames of "
              << unlabelled_image_list_path << ", " << options.unlabelled_per_batch
              << " a batch, prior " << options.unlabelled_prior;
  }

  AnchorDetector detector(width, height, options.random_seed);
  const auto on_batch = [&](int epoch, int batch, int num_batches, double loss) {
    bar.Update("epoch " + std::to_string(epoch) + "/" + std::to_string(options.epochs), batch,
               num_batches, "loss " + FormatFraction(loss));
  };
  const auto format_epoch = [&](const std::string& what, const AnchorEpochReport& epoch) {
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%s  loss %.4f  val loss %.4f  precision %s  recall %s  precision@k %s  %.1f s",
                  what.c_str(), epoch.train_loss, epoch.validation_loss,
                  FormatFraction(epoch.validation_precision).c_str(),
                  FormatFraction(epoch.validation_recall).c_str(),
                  FormatFraction(epoch.validation_precision_at_k).c_str(), epoch.seconds);
    return std::string(line);
  };
  const auto on_epoch = [&](const AnchorEpochReport& epoch) {
    bar.Finish();
    char what[32];
    std::snprintf(what, sizeof(what), "epoch %2d/%d", epoch.epoch, options.epochs);
    std::cout << format_epoch(what, epoch) << std::endl;
  };
  const AnchorTrainingReport report =
      detector.Train(images, is_anchor, unlabelled, options, on_batch, on_epoch);
  std::string kept = "kept epoch " + std::to_string(report.best_epoch);
  if (report.num_averaged_epochs > 0) {
    std::cout << format_epoch("averaged   ", report.averaged) << std::endl;
    kept = "kept the weights averaged over the last " + std::to_string(report.num_averaged_epochs) +
           " epochs";
  }
  detector.Save(output_path);
  std::cout << "trained on " << report.num_train_anchors << " anchor + " << report.num_train_others
            << " other frames, validated on " << report.num_validation_anchors << " + "
            << report.num_validation_others << "; " << kept << "; training "
            << FormatFraction(report.seconds) << " s, total "
            << FormatFraction(timer.ElapsedSeconds()) << " s" << std::endl;
  LOG(INFO) << "wrote " << output_path;
  return EXIT_SUCCESS;
}

int RunPredict(int argc, char** argv) {
  std::string image_path, model_path, image_list_path, output_path, annotation_path;
  bool overwrite = false;
  AnchorDetectorOptions options;
  OptionManager manager("anchor_detect predict", kUsage);
  manager.AddRequired("image_path", &image_path, "root folder of the images");
  manager.AddRequired("model_path", &model_path, "model file written by anchor_detect train");
  manager.AddRequired("image_list_path", &image_list_path,
                      "frames to score, one image name a line");
  manager.AddRequired("output_path", &output_path,
                      "folder to write: anchors.txt (best first) and scores.csv (list order)");
  manager.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
  manager.AddDefault("annotation_path", &annotation_path,
                     "optional labels ('name 0|1'): report the precision of the anchors");
  manager.AddDefault("AnchorDetector.num_anchors", &options.num_anchors,
                     "frames kept as anchors, the highest scores");
  manager.AddDefault("AnchorDetector.adapt_batch_norm_frames", &options.adapt_batch_norm_frames,
                     "re-estimate batch-norm statistics on this many evenly spaced frames of the "
                     "list before scoring (0 = off)");
  manager.AddDefault("AnchorDetector.temporal_support_radius", &options.temporal_support_radius,
                     "rank frames by their best score within this many frames in list (time) "
                     "order, then by their own (0 = own score only)");
  AddCommonOptions(&manager, &options);
  manager.AddCheck("AnchorDetector", [&] { return options.Check(); });
  const ParseStatus status = manager.Parse(argc, argv);
  if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
  if (status == ParseStatus::kError) return EXIT_FAILURE;

  RequireDirectory(image_path, "image folder");
  AnchorDetector detector = AnchorDetector::Load(model_path);
  const std::vector<std::string> names = ReadImageList(image_list_path);
  if (names.empty()) ThrowError(image_list_path, ": the image list is empty");
  const std::vector<size_t> adaptation = BatchNormAdaptationFrames(names.size(), options);
  if (options.adapt_batch_norm_frames > 0 && adaptation.empty()) {
    LOG(WARNING) << "only " << names.size() << " frames: the batch-norm statistics of training "
                 << "are kept (adaptation needs " << kMinBatchNormAdaptationFrames << ")";
  } else if (!adaptation.empty()) {
    std::vector<std::string> sample;
    for (const size_t k : adaptation) sample.push_back(names[k]);
    const Timer adapt_timer;
    detector.AdaptBatchNorm(LoadNetworkInputs(image_path, sample, detector.input_width(),
                                              detector.input_height(), options.num_threads),
                            options.random_seed, options.num_threads);
    LOG(INFO) << "batch-norm statistics re-estimated on " << sample.size() << " frames in "
              << adapt_timer.ElapsedSeconds() << " s";
  }
  std::vector<AnchorLabel> labels;
  if (!annotation_path.empty()) labels = ReadAnchorLabels(annotation_path);
  AtomicOutputDir output(output_path, overwrite);
  LOG(INFO) << "scoring " << names.size() << " frames at " << detector.input_width() << "x"
            << detector.input_height();

  const Timer timer;
  // Decoding the next chunk overlaps with scoring the current one; load_seconds
  // is the time scoring waited for decoded frames.
  const auto load_chunk = [&](size_t begin) {
    const std::vector<std::string> chunk(
        names.begin() + begin, names.begin() + std::min(names.size(), begin + kPredictChunk));
    return LoadNetworkInputs(image_path, chunk, detector.input_width(), detector.input_height(),
                             options.num_threads);
  };
  double load_seconds = 0.0;
  ProgressBar bar;
  std::vector<float> scores;
  std::future<std::vector<GreyImage>> next = std::async(std::launch::async, load_chunk, 0);
  for (size_t begin = 0; begin < names.size(); begin += kPredictChunk) {
    const Timer load_timer;
    const std::vector<GreyImage> images = next.get();
    load_seconds += load_timer.ElapsedSeconds();
    if (begin + kPredictChunk < names.size()) {
      next = std::async(std::launch::async, load_chunk, begin + kPredictChunk);
    }
    const std::vector<float> chunk_scores = detector.Score(images, options.num_threads);
    scores.insert(scores.end(), chunk_scores.begin(), chunk_scores.end());
    bar.Update("scoring", scores.size(), names.size(), "");
  }
  bar.Finish();
  const double seconds = timer.ElapsedSeconds();

  const std::vector<size_t> top =
      TopScoringIndices(scores, options.num_anchors, options.temporal_support_radius);
  if (static_cast<int>(top.size()) < options.num_anchors) {
    LOG(WARNING) << "only " << top.size() << " frames to choose " << options.num_anchors
                 << " anchors from: all are anchors";
  }
  std::vector<std::string> anchors;
  for (const size_t index : top) anchors.push_back(names[index]);
  WriteAnchorScores(names, scores, output.path() / "scores.csv");
  WriteAnchorList(anchors, output.path() / "anchors.txt");
  output.Commit();
  size_t num_positive = 0;
  for (const float score : scores) num_positive += score > 0.0f ? 1 : 0;
  const auto [lowest, highest] = std::minmax_element(
      top.begin(), top.end(), [&](size_t a, size_t b) { return scores[a] < scores[b]; });
  char line[256];
  std::snprintf(line, sizeof(line),
                "scored %zu frames in %.2f s (%.1f frames/s; waiting for decoding %.2f s); "
                "%zu score > 0; kept %zu anchors, scores %.3f .. %.3f",
                names.size(), seconds, names.size() / seconds, load_seconds, num_positive,
                top.size(), scores[*highest], scores[*lowest]);
  std::cout << line << std::endl;
  if (options.temporal_support_radius > 0) {
    const std::vector<size_t> by_score = TopScoringIndices(scores, options.num_anchors);
    const std::unordered_set<size_t> kept(top.begin(), top.end());
    size_t moved = 0;
    for (const size_t index : by_score) moved += kept.count(index) == 0 ? 1 : 0;
    std::cout << "temporal support (radius " << options.temporal_support_radius
              << " frames): " << moved << " of the anchors are not among the " << by_score.size()
              << " best scores" << std::endl;
  }

  if (!labels.empty()) {
    std::unordered_map<std::string, bool> label_of;
    for (const AnchorLabel& label : labels) label_of[label.name] = label.is_anchor;
    size_t labelled = 0, correct = 0;
    for (const std::string& name : anchors) {
      const auto it = label_of.find(name);
      if (it == label_of.end()) continue;
      ++labelled;
      correct += it->second ? 1 : 0;
    }
    std::snprintf(line, sizeof(line), "anchor precision %zu/%zu = %.3f (%zu anchors unlabelled)",
                  correct, labelled, labelled > 0 ? static_cast<double>(correct) / labelled : 0.0,
                  anchors.size() - labelled);
    std::cout << line << std::endl;
  }
  LOG(INFO) << "wrote " << output.final_path().string();
  return EXIT_SUCCESS;
}

}  // namespace

int RunAnchorDetect(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    const std::string mode = argc >= 2 ? argv[1] : "";
    if (mode == "train") return RunTrain(argc - 1, argv + 1);
    if (mode == "predict") return RunPredict(argc - 1, argv + 1);
    if (mode == "-h" || mode == "--help") {
      std::cout << kUsage
                << "\nRun 'anchor_detect train -h' or 'anchor_detect predict -h' for "
                   "every option.\n";
      return EXIT_SUCCESS;
    }
    ThrowError(mode.empty() ? "no mode given" : "unknown mode '" + mode + "'",
               "; expected 'anchor_detect train ...' or 'anchor_detect predict ...' (-h: usage)");
  });
}

}  // namespace anchorloc
