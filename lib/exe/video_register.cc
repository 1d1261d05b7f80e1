#include "exe/video_register.h"

#include <algorithm>
#include <deque>
#include <fstream>
#include <functional>
#include <future>
#include <map>
#include <optional>
#include <thread>
#include <unordered_set>

#include <glog/logging.h>

#include "anchors/anchor_detector.h"
#include "anchors/anchor_io.h"
#include "anchors/image_preprocessing.h"
#include "eval/trajectory_io.h"
#include "exe/anchor_register.h"
#include "exe/option_manager.h"
#include "exe/progress_line.h"
#include "exe/registration_io.h"
#include "exe/sequential_register.h"
#include "exe/video_register_internal.h"
#include "features/sift_extraction.h"
#include "features/visual_vocabulary.h"
#include "scene/reconstruction_io.h"
#include "sfm/sequential_registration.h"
#include "util/error.h"
#include "util/file.h"
#include "util/option_check.h"
#include "util/string.h"
#include "util/timer.h"
#include "video/frame_source.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

using internal::ExtractedFrame;
using internal::FrameDatabaseWriter;
using internal::ReferenceRetrieval;
using internal::VideoRegistrationOptions;

constexpr const char* kCommand = "video_register";
constexpr const char* kUsage =
    "video_register --reference_path REF --database_path REF_DB --place_image_list_path PLACE\n"
    "               (--video_path VIDEO | --image_path FRAMES)\n"
    "               (--anchor_model_path MODEL | --anchor_list_path ANCHORS)\n"
    "               --output_path OUT [--overwrite 1] [--live 1]\n"
    "               [--VideoRegistration.<option> ...]\n"
    "               [--SiftExtraction.<option> ...] [--AnchorDetector.<option> ...]\n"
    "               [--AnchorRegistration.<option> ...] [--SequentialRegistration.<option> ...]\n"
    "Localizes every frame of VIDEO (or of the images in FRAMES, by name) against the\n"
    "reference model REF built from REF_DB, in one process: SIFT as colmap extracts it,\n"
    "anchors scored by MODEL (anchor_detect train) or listed, registered against PLACE,\n"
    "then every frame in time order. Writes OUT/{cameras,images,points3D}.bin,\n"
    "trajectory.txt, registration_log.csv, anchor_log.csv, anchors.txt, frames.csv and\n"
    "database.db (REF_DB with the frames' features; REF_DB is only read).\n"
    "--live 1: frames are registered as they arrive (a video at its frame rate or\n"
    "VideoRegistration.live_fps, a folder as files appear in it), each pose appended\n"
    "to OUT/trajectory.txt at once; at the end the outputs above replace it, with\n"
    "live_trajectory.txt (the poses as first given) and latency.csv.";

// The highest-scoring frames as anchors, as anchor_detect predict keeps them.
std::vector<std::string> DetectAnchors(AnchorDetector* detector,
                                       const std::vector<ExtractedFrame>& frames,
                                       const std::vector<GreyImage>& inputs,
                                       const AnchorDetectorOptions& options) {
  const std::vector<size_t> adaptation = BatchNormAdaptationFrames(inputs.size(), options);
  if (!adaptation.empty()) {
    std::vector<GreyImage> sample;
    for (const size_t k : adaptation) sample.push_back(inputs[k]);
    detector->AdaptBatchNorm(sample, options.random_seed, options.num_threads);
  }
  const std::vector<float> scores = detector->Score(inputs, options.num_threads);
  std::vector<std::string> anchors;
  for (const size_t index :
       TopScoringIndices(scores, options.num_anchors, options.temporal_support_radius)) {
    anchors.push_back(frames[index].name);
  }
  return anchors;
}

// Decodes the source's frames on this thread while up to 2 * num_threads of
// them have their features extracted on threads of their own, and hands each
// frame with its features to `consume` in frame order.
void ExtractInOrder(FrameSource* source, const SiftExtractionOptions& sift, int num_threads,
                    const std::function<void(SourceFrame, SiftFeatures)>& consume) {
  struct InFlight {
    std::shared_ptr<SourceFrame> frame;
    std::future<SiftFeatures> features;
  };
  std::deque<InFlight> in_flight;
  bool more = true;
  while (true) {
    while (more && in_flight.size() < static_cast<size_t>(2 * num_threads)) {
      std::optional<SourceFrame> frame = source->Next();
      if (!frame) {
        more = false;
        break;
      }
      auto shared = std::make_shared<SourceFrame>(std::move(*frame));
      in_flight.push_back({shared, std::async(std::launch::async, [shared, &sift] {
                             return ExtractSift(shared->grey, sift);
                           })});
    }
    if (in_flight.empty()) return;
    InFlight next = std::move(in_flight.front());
    in_flight.pop_front();
    SiftFeatures features = next.features.get();
    consume(std::move(*next.frame), std::move(features));
  }
}

}  // namespace

int RunVideoRegister(int argc, char** argv) {
  return RunGuarded(kCommand, [&]() -> int {
    std::string reference_path, database_path, place_image_list_path, video_path, image_path,
        anchor_model_path, anchor_list_path, output_path;
    bool overwrite = false;
    bool live = false;
    VideoRegistrationOptions video;
    SiftExtractionOptions sift;
    AnchorDetectorOptions detector;
    AnchorRegistrationOptions anchor_options;
    SequentialRegistrationOptions sequential;
    internal::RegistrationCliExtras anchor_extras, sequential_extras;

    OptionManager m(kCommand, kUsage);
    m.AddRequired("reference_path", &reference_path, "reference model folder (read only)");
    m.AddRequired("database_path", &database_path,
                  "the reference's COLMAP database.db (read only; copied to OUT/database.db)");
    m.AddRequired("place_image_list_path", &place_image_list_path,
                  "reference images that see the anchors' place (the insert point)");
    m.AddRequired("output_path", &output_path, "output folder");
    m.AddDefault("video_path", &video_path, "video file to localize (mp4/H.264 and the like)");
    m.AddDefault("image_path", &image_path, "or: folder of frames, localized in name order");
    m.AddDefault("anchor_model_path", &anchor_model_path,
                 "anchor detector (anchor_detect train): the frames it scores highest are anchors");
    m.AddDefault("anchor_list_path", &anchor_list_path,
                 "or: anchor list, frame names ('frame_000123' for a video) a line");
    m.AddDefault("overwrite", &overwrite, "replace an existing --output_path");
    m.AddDefault("live", &live,
                 "register frames as they arrive, each pose appended to OUT/trajectory.txt");
    const std::string v = "VideoRegistration.";
    m.AddDefault(v + "frame_step", &video.frame_step, "every this many frames (1: all)");
    m.AddDefault(v + "start_time_s", &video.start_time_s, "video: skip frames before, seconds");
    m.AddDefault(v + "end_time_s", &video.end_time_s,
                 "video: skip frames after, seconds (negative: to the end)");
    m.AddDefault(v + "num_threads", &video.num_threads,
                 "feature extraction threads (0: every core)");
    m.AddDefault(v + "live_fps", &video.live_fps,
                 "live: frames arrive at this rate, frames/s (0: a video at its timestamps, a "
                 "folder's files as they appear)");
    m.AddDefault(v + "live_idle_timeout_s", &video.live_idle_timeout_s,
                 "live folder: the end once no new file has appeared for this long, s");
    m.AddDefault(v + "live_min_anchor_score", &video.live_min_anchor_score,
                 "live, with a detector: frames scoring at least this are tried as the anchor");
    m.AddDefault(v + "live_max_anchor_attempts", &video.live_max_anchor_attempts,
                 "live: frames tried as the anchor, at most");
    m.AddDefault(v + "live_adaptation_frames", &video.live_adaptation_frames,
                 "live, with a detector: batch-norm statistics from the first this many frames "
                 "(0: the training frames')");
    m.AddDefault(v + "retrieval", &video.retrieval,
                 "rank the reference images for every frame with a vocabulary tree of the "
                 "reference's descriptors (relocalisation matches the first "
                 "SequentialRegistration.num_retrieval_candidates)");
    m.AddDefault(v + "write_matches", &video.write_matches,
                 "store the matches computed for the frames in OUT/database.db");
    m.AddDefault(v + "vocabulary_branching", &video.vocabulary_branching,
                 "retrieval: children of each vocabulary tree node");
    m.AddDefault(v + "vocabulary_depth", &video.vocabulary_depth,
                 "retrieval: levels of the vocabulary tree");
    m.AddCheck("VideoRegistration", [&] { return video.Check(); });
    const std::string e = "SiftExtraction.";
    m.AddDefault(e + "max_image_size", &sift.max_image_size,
                 "frames with a longer side are downscaled to it first, pixels");
    m.AddDefault(e + "max_num_features", &sift.max_num_features, "features kept a frame (about)");
    m.AddDefault(e + "first_octave", &sift.first_octave, "first octave (-1: upsampled)");
    m.AddDefault(e + "num_octaves", &sift.num_octaves, "octaves");
    m.AddDefault(e + "octave_resolution", &sift.octave_resolution, "levels per octave");
    m.AddDefault(e + "peak_threshold", &sift.peak_threshold, "difference-of-Gaussians peak");
    m.AddDefault(e + "edge_threshold", &sift.edge_threshold, "edge response ratio");
    m.AddDefault(e + "max_num_orientations", &sift.max_num_orientations,
                 "orientations a keypoint, at most");
    m.AddDefault(e + "upright", &sift.upright, "one orientation, 0");
    m.AddCheck("SiftExtraction", [&] { return sift.Check(); });
    m.AddDefault("AnchorDetector.num_anchors", &detector.num_anchors,
                 "frames kept as anchors, the highest scores");
    m.AddDefault("AnchorDetector.adapt_batch_norm_frames", &detector.adapt_batch_norm_frames,
                 "re-estimate batch-norm statistics on this many evenly spaced frames (0 = off)");
    m.AddDefault("AnchorDetector.temporal_support_radius", &detector.temporal_support_radius,
                 "rank frames by their best score within this many frames, then their own");
    m.AddDefault("AnchorDetector.num_threads", &detector.num_threads,
                 "CPU threads for the network (0 = every core)");
    m.AddCheck("AnchorDetector", [&] { return detector.Check(); });
    internal::AddAnchorRegistrationOptions(&anchor_options, &anchor_extras, &m);
    // The retrieval lists serve relocalisation: as candidates of every frame
    // each would be matched in process (the stock chain imports their matches).
    sequential.use_retrieval_candidates = false;
    internal::AddSequentialRegistrationOptions(&sequential, &sequential_extras, &m);
    const ParseStatus status = m.Parse(argc, argv);
    if (status == ParseStatus::kHelpPrinted) return EXIT_SUCCESS;
    if (status == ParseStatus::kError) return EXIT_FAILURE;
    internal::ApplyExtras(anchor_extras, &anchor_options.pose, &anchor_options.bundle);
    internal::ApplyExtras(sequential_extras, &sequential.pose, &sequential.bundle);
    sequential.record_computed_matches = video.write_matches;
    if (video_path.empty() == image_path.empty()) {
      ThrowError("give one of --video_path and --image_path");
    }
    if (anchor_model_path.empty() == anchor_list_path.empty()) {
      ThrowError("give one of --anchor_model_path and --anchor_list_path");
    }

    const Timer total_timer;
    AtomicOutputDir output(output_path, overwrite);
    RequireFile(database_path, "--database_path");
    RequireDirectory(reference_path, "--reference_path");
    if (!anchor_model_path.empty()) RequireFile(anchor_model_path, "--anchor_model_path");
    Reconstruction model = ReadReconstruction(reference_path);
    const std::vector<std::string> place_names = ReadImageList(place_image_list_path);
    if (place_names.empty()) ThrowError(place_image_list_path, ": the image list is empty");
    // The anchor list is read first: a bad one fails before any frame is decoded.
    std::vector<std::string> anchor_names;
    if (!anchor_list_path.empty()) {
      for (const AnchorSpec& spec : ReadAnchorList(anchor_list_path)) {
        anchor_names.push_back(spec.name);
      }
    }
    const fs::path output_database = output.path() / "database.db";
    fs::copy_file(database_path, output_database);

    // Frames, features and (with a detector) network inputs, in order.
    std::unique_ptr<FrameSource> source;
    if (!video_path.empty()) {
      VideoReaderOptions reader;
      reader.frame_step = video.frame_step;
      reader.start_time_s = video.start_time_s;
      reader.end_time_s = video.end_time_s;
      source = OpenVideoFrames(video_path, reader);
    } else if (live) {
      FolderWatchOptions watch;
      watch.frame_step = video.frame_step;
      watch.idle_timeout_s = video.live_idle_timeout_s;
      source = WatchFolderFrames(image_path, watch);
    } else {
      source = OpenFolderFrames(image_path, video.frame_step);
    }
    const int num_threads =
        video.num_threads > 0 ? video.num_threads
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    std::vector<ExtractedFrame> frames;
    std::map<image_t, std::vector<image_t>> frame_retrieval;
    // The detector, loaded before any frame is decoded (a bad model fails at
    // once), scores the frames at its input size.
    std::optional<AnchorDetector> network;
    std::vector<GreyImage> network_inputs;
    int network_width = 0, network_height = 0;
    if (!anchor_model_path.empty()) {
      network.emplace(AnchorDetector::Load(anchor_model_path));
      network_width = network->input_width();
      network_height = network->input_height();
    }
    std::optional<ReferenceRetrieval> retrieval;
    if (video.retrieval) {
      VisualVocabularyOptions vocabulary;
      vocabulary.branching = video.vocabulary_branching;
      vocabulary.depth = video.vocabulary_depth;
      retrieval.emplace(Database::Open(database_path), model, vocabulary);
    }
    if (live) {
      internal::LiveSetup setup;
      setup.reference_path = reference_path;
      setup.database_path = database_path;
      setup.video = &video;
      setup.detector_options = &detector;
      setup.anchor_options = &anchor_options;
      setup.sequential = &sequential;
      setup.sift = &sift;
      setup.num_threads = num_threads;
      setup.model = &model;
      setup.place_names = place_names;
      setup.anchor_names = anchor_names;
      setup.network = network ? &*network : nullptr;
      setup.retrieval = retrieval ? &*retrieval : nullptr;
      setup.source = std::move(source);
      setup.output = &output;
      return internal::RunLiveVideoRegister(std::move(setup));
    }
    const Timer extraction_timer;
    {
      Database database = Database::Open(output_database, Database::Mode::kReadWrite);
      FrameDatabaseWriter writer(model, reference_path, database_path, &database);
      const auto consume = [&](SourceFrame frame, SiftFeatures extracted) {
        frames.push_back(writer.Write(frame, extracted));
        if (retrieval) {
          frame_retrieval[frames.back().image_id] = retrieval->Rank(
              extracted.descriptors, static_cast<size_t>(sequential.num_retrieval_candidates));
        }
        if (network_width > 0) {
          network_inputs.push_back(ResizeArea(ToGrey(frame.grey), network_width, network_height));
        }
      };
      DatabaseTransaction transaction(&database);
      ExtractInOrder(source.get(), sift, num_threads, consume);
      transaction.Commit();
      if (frames.empty()) ThrowError(video_path.empty() ? image_path : video_path, ": no frames");
    }
    const double extraction_s = extraction_timer.ElapsedSeconds();
    internal::WriteFrameTable(frames, output.path() / "frames.csv");
    LOG(INFO) << frames.size() << " frames decoded and extracted in " << extraction_s << " s ("
              << frames.size() / std::max(1e-9, extraction_s) << " frames/s, " << num_threads
              << " threads)";

    // Anchors.
    const Timer anchor_timer;
    if (network) {
      anchor_names = DetectAnchors(&*network, frames, network_inputs, detector);
      network_inputs.clear();
    }
    std::vector<AnchorSpec> anchors;
    {
      std::unordered_set<std::string> frame_names;
      for (const ExtractedFrame& frame : frames) frame_names.insert(frame.name);
      for (const std::string& name : anchor_names) {
        if (frame_names.count(name) == 0) {
          ThrowError(anchor_list_path, ": anchor ", name, " is not one of the frames (",
                     frames.front().name, " ... ", frames.back().name, ")");
        }
        anchors.push_back({name, {}});
      }
    }
    WriteAnchorList(anchor_names, output.path() / "anchors.txt");
    const std::vector<std::string> missing = ListPlaceImages(model, place_names, &anchors);
    if (!missing.empty()) {
      LOG(INFO) << "place images " << place_image_list_path << ": " << missing.size() << " of "
                << place_names.size() << " not in the reference (skipped, first: " << missing[0]
                << ")";
    }
    const std::vector<std::string> frame_names = [&] {
      std::vector<std::string> names;
      for (const ExtractedFrame& frame : frames) names.push_back(frame.name);
      return names;
    }();
    SequentialRegistrationSummary summary;
    double sequential_s = 0.0;
    {
      const Database database = Database::Open(output_database);
      const AnchorRegistrationSummary anchored =
          RegisterAnchors(database, anchors, anchor_options, &model);
      internal::WriteAnchorLog(anchored, output.path() / "anchor_log.csv");
      if (anchored.num_registered == 0) {
        ThrowError("none of the ", anchors.size(),
                   " anchors could be registered: ", internal::FailureReasons(anchored));
      }
      LOG(INFO) << anchored.num_registered << " of " << anchors.size() << " anchors registered in "
                << anchor_timer.ElapsedSeconds() << " s";
      const Timer sequential_timer;
      ProgressLine progress(kCommand);
      SequentialRegistrationHooks hooks;
      hooks.progress = [&](const RegistrationProgress& p) { progress.Update(p); };
      summary = RegisterSequence(database, frame_names, sequential, &model, frame_retrieval, hooks);
      sequential_s = sequential_timer.ElapsedSeconds();
    }
    if (video.write_matches) {
      const size_t num =
          internal::WriteMatchesToDatabase(output_database, summary.computed_matches);
      LOG(INFO) << num << " computed image pairs stored in " << output_database.string();
    }
    WriteRegistrationOutputs(model, summary.frames, output.path());
    output.Commit();
    const double total_s = total_timer.ElapsedSeconds();
    LOG(INFO) << summary.num_registered << " of " << frames.size() << " frames registered ("
              << 100.0 * summary.num_registered / std::max<size_t>(1, frames.size())
              << "%); extraction " << extraction_s << " s, registration " << sequential_s
              << " s, total " << total_s << " s (" << frames.size() / std::max(1e-9, total_s)
              << " frames/s); wrote " << output.final_path().string();
    return EXIT_SUCCESS;
  });
}

}  // namespace anchorloc
