#include "exe/video_register.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <fstream>
#include <functional>
#include <future>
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
#include "video/live_feed.h"

namespace anchorloc {
namespace fs = std::filesystem;
namespace {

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

struct VideoRegistrationOptions {
  // Every frame_step-th frame of the video or folder (1: all).
  int frame_step = 1;
  // A video's frames outside [start_time_s, end_time_s] (s; end < 0: to the
  // end) are skipped.
  double start_time_s = 0.0;
  double end_time_s = -1.0;
  // Threads extracting features (0: every core); decoding runs beside them.
  int num_threads = 0;
  // Live: frames arrive at this rate (frames/s; 0: a video at its own
  // timestamps, a folder's files as they appear).
  double live_fps = 0.0;
  // Live folder: the end, once no new file has appeared for this long (s).
  double live_idle_timeout_s = 5.0;
  // Live, with a detector: a frame scoring at least this is tried as the
  // anchor (the hinge loss puts anchors above 0); at most
  // live_max_anchor_attempts frames are tried.
  double live_min_anchor_score = 0.0;
  int live_max_anchor_attempts = 32;
  // Live, with a detector: batch-norm statistics re-estimated once on the
  // first this many frames, which wait to be scored (0: the training
  // frames' statistics; else at least kMinBatchNormAdaptationFrames).
  int live_adaptation_frames = kMinBatchNormAdaptationFrames;
  // Retrieval in process: a vocabulary tree of the reference's descriptors
  // (branching^depth words at most) ranks the reference images for every
  // frame, the lists relocalisation matches against.
  bool retrieval = true;
  // OUT/database.db gets the matches computed for the frames (the pairs it
  // lacks), as sequential_register --write_matches_to_database writes them.
  bool write_matches = true;
  int vocabulary_branching = 10;
  int vocabulary_depth = 4;
  bool Check() const {
    CHECK_OPTION_GE(frame_step, 1);
    CHECK_OPTION_GE(start_time_s, 0.0);
    CHECK_OPTION_GE(num_threads, 0);
    CHECK_OPTION_GE(live_fps, 0.0);
    CHECK_OPTION_GT(live_idle_timeout_s, 0.0);
    CHECK_OPTION_GE(live_max_anchor_attempts, 1);
    CHECK_OPTION_GE(vocabulary_branching, 2);
    CHECK_OPTION_GE(vocabulary_depth, 1);
    CHECK_OPTION_LE(vocabulary_depth, 7);
    if (live_adaptation_frames != 0) {
      CHECK_OPTION_GE(live_adaptation_frames, kMinBatchNormAdaptationFrames);
    }
    return true;
  }
};

// A frame whose features are in the output database.
struct ExtractedFrame {
  image_t image_id = kInvalidImageId;
  std::string name;
  int64_t index = 0;
  double time_s = -1.0;
  size_t num_features = 0;
};

// The reference camera the frames take: the first of the frames' size
// (a copy, new in the database). Throws if none has it.
camera_t AddFrameCamera(const Reconstruction& reference, const fs::path& reference_path, int width,
                        int height, Database* database) {
  std::string sizes;
  for (const camera_t camera_id : reference.CameraIds()) {
    const Camera& camera = reference.GetCamera(camera_id);
    if (static_cast<int>(camera.width) == width && static_cast<int>(camera.height) == height) {
      Camera frame_camera = camera;
      frame_camera.has_prior_focal_length = true;
      return database->WriteCamera(frame_camera);
    }
    sizes += StrCat(sizes.empty() ? "" : ", ", camera.width, " x ", camera.height);
  }
  ThrowError("the frames are ", width, " x ", height, " pixels, but no camera of the reference ",
             reference_path.string(), " has that size (", sizes,
             "); localize frames of the reference's camera");
}

// Writes each frame with its features into the output database; the first
// frame's size picks the camera (AddFrameCamera).
class FrameDatabaseWriter {
 public:
  FrameDatabaseWriter(const Reconstruction& reference, fs::path reference_path,
                      fs::path input_database_path, Database* database)
      : reference_(reference),
        reference_path_(std::move(reference_path)),
        input_database_path_(std::move(input_database_path)),
        database_(database) {}

  // Throws if the frame's size is not the first frame's or the database
  // holds an image of its name.
  ExtractedFrame Write(const SourceFrame& frame, const SiftFeatures& features) {
    if (camera_id_ == kInvalidCameraId) {
      width_ = frame.grey.width;
      height_ = frame.grey.height;
      camera_id_ = AddFrameCamera(reference_, reference_path_, width_, height_, database_);
    } else if (frame.grey.width != width_ || frame.grey.height != height_) {
      ThrowError(frame.name, " is ", frame.grey.width, " x ", frame.grey.height,
                 ", the first frame ", width_, " x ", height_);
    }
    if (database_->ReadImageWithName(frame.name)) {
      ThrowError(frame.name, ": the reference database ", input_database_path_.string(),
                 " already holds an image of that name");
    }
    DatabaseImage image;
    image.name = frame.name;
    image.camera_id = camera_id_;
    const image_t image_id = database_->WriteImage(image);
    database_->WriteKeypoints(image_id, features.keypoints);
    database_->WriteDescriptors(image_id, features.descriptors);
    return {image_id, frame.name, frame.index, frame.time_s, features.keypoints.size()};
  }

 private:
  const Reconstruction& reference_;
  const fs::path reference_path_;
  const fs::path input_database_path_;
  Database* database_;
  camera_t camera_id_ = kInvalidCameraId;
  int width_ = 0;
  int height_ = 0;
};

// The reference images ranked for a frame by a vocabulary tree of the
// reference's own descriptors (features/visual_vocabulary.h), trained when
// made.
class ReferenceRetrieval {
 public:
  ReferenceRetrieval(const Database& database, const Reconstruction& reference,
                     const VisualVocabularyOptions& options) {
    const Timer timer;
    std::vector<image_t> ids = reference.ImageIds();
    std::sort(ids.begin(), ids.end());
    std::vector<FeatureDescriptors> descriptors;
    for (const image_t id : ids) descriptors.push_back(database.ReadDescriptors(id));
    std::vector<const FeatureDescriptors*> pointers;
    for (const FeatureDescriptors& d : descriptors) pointers.push_back(&d);
    vocabulary_ = VisualVocabulary::Train(pointers, options);
    for (size_t i = 0; i < ids.size(); ++i) {
      retrieval_.Add(ids[i], vocabulary_.Quantize(descriptors[i]));
    }
    retrieval_.Finalize();
    LOG(INFO) << "retrieval: " << vocabulary_.num_words() << " words from the " << ids.size()
              << " reference images' descriptors in " << timer.ElapsedSeconds() << " s";
  }

  std::vector<image_t> Rank(const FeatureDescriptors& descriptors, size_t max_num) const {
    std::vector<image_t> ranked;
    for (const auto& [id, score] : retrieval_.Query(vocabulary_.Quantize(descriptors), max_num)) {
      ranked.push_back(id);
    }
    return ranked;
  }

 private:
  VisualVocabulary vocabulary_;
  ImageRetrieval retrieval_;
};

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

void WriteFrameTable(const std::vector<ExtractedFrame>& frames, const fs::path& path) {
  std::ofstream stream = OpenCsv(path, "name,source_index,time_s,features");
  for (const ExtractedFrame& frame : frames) {
    stream << frame.name << ',' << frame.index << ',';
    if (frame.time_s >= 0.0) stream << frame.time_s;
    stream << ',' << frame.num_features << '\n';
  }
  CloseCsv(&stream, path);
}

// What a live run works with, parsed and opened by RunVideoRegister.
struct LiveSetup {
  fs::path reference_path;
  fs::path database_path;
  const VideoRegistrationOptions* video = nullptr;
  const AnchorDetectorOptions* detector_options = nullptr;
  const AnchorRegistrationOptions* anchor_options = nullptr;
  const SequentialRegistrationOptions* sequential = nullptr;
  const SiftExtractionOptions* sift = nullptr;
  int num_threads = 1;
  Reconstruction* model = nullptr;
  std::vector<std::string> place_names;
  std::vector<std::string> anchor_names;          // listed; empty with a network
  AnchorDetector* network = nullptr;              // or null
  const ReferenceRetrieval* retrieval = nullptr;  // or null
  std::unique_ptr<FrameSource> source;
  AtomicOutputDir* output = nullptr;
};

// The value at `fraction` (0..1) of the sorted values (nearest rank).
double Quantile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t k = std::min(values.size() - 1,
                            static_cast<size_t>(fraction * static_cast<double>(values.size())));
  return values[k];
}

// Per frame: arrival and pose times (s since the feed started; pose NaN if
// never registered) and the latency between them, ms.
void WriteLatencyTable(const std::vector<ExtractedFrame>& frames,
                       const std::vector<double>& arrival_s, const std::vector<double>& pose_s,
                       const fs::path& path) {
  std::ofstream stream = OpenCsv(path, "name,arrival_s,pose_s,latency_ms");
  for (size_t k = 0; k < frames.size(); ++k) {
    stream << frames[k].name << ',' << arrival_s[k] << ',';
    if (!std::isnan(pose_s[k]))
      stream << pose_s[k] << ',' << 1e3 * (pose_s[k] - arrival_s[k]);
    else
      stream << ',';
    stream << '\n';
  }
  CloseCsv(&stream, path);
}

// --live 1: frames are registered as they arrive (see kUsage).
int RunLive(LiveSetup setup) {
  const VideoRegistrationOptions& video = *setup.video;
  AtomicOutputDir& output = *setup.output;
  const fs::path out = output.final_path();
  // OUT itself holds the poses while the run goes on; the final outputs,
  // written beside it, replace it at the end. (--overwrite was given if it
  // exists: the constructor of `output` checked.)
  if (fs::exists(out)) fs::remove_all(out);
  fs::create_directory(out);
  output.ReplaceOnCommit();
  bool committed = false;
  struct RemoveLiveFolder {
    const fs::path& folder;
    const bool& committed;
    ~RemoveLiveFolder() {
      std::error_code error;
      if (!committed) fs::remove_all(folder, error);
    }
  } remove_live_folder{out, committed};
  const fs::path stream_path = out / "trajectory.txt";
  TumTrajectoryWriter stream(stream_path, {"live: each pose as first given, in that order"},
                             /*flush_each_line=*/true);

  // Closed (live and the transaction first) before the outputs are committed.
  std::optional<Database> open_database =
      Database::Open(output.path() / "database.db", Database::Mode::kReadWrite);
  Database& database = *open_database;
  FrameDatabaseWriter writer(*setup.model, setup.reference_path, setup.database_path, &database);
  std::optional<DatabaseTransaction> transaction(&database);
  LiveFeed feed(std::move(setup.source), video.live_fps);

  std::vector<ExtractedFrame> frames;
  std::vector<double> arrival_s, pose_s;
  std::optional<LiveSequenceRegistration> live;
  const std::unordered_set<std::string> listed(setup.anchor_names.begin(),
                                               setup.anchor_names.end());
  AnchorRegistrationSummary anchor_log;
  std::vector<std::string> anchors;  // registered
  // The frames' retrieval lists until the registration starts.
  std::map<image_t, std::vector<image_t>> retrieval_so_far;
  std::deque<size_t> candidates;
  int num_attempts = 0;
  // With a network: frames waiting for the batch-norm adaptation.
  const AnchorDetectorOptions& detector = *setup.detector_options;
  bool adapted = setup.network == nullptr || video.live_adaptation_frames == 0;
  std::vector<GreyImage> waiting_inputs;
  std::vector<size_t> waiting_frames;

  const auto stream_new = [&] {
    for (const size_t k : live->TakeNewlyRegistered()) {
      stream.Append(frames[k].name, live->CamFromWorld(k));
      pose_s[k] = feed.Now();
    }
  };
  const auto score = [&](const std::vector<size_t>& indices, const std::vector<GreyImage>& inputs) {
    const std::vector<float> scores = setup.network->Score(inputs, detector.num_threads);
    for (size_t i = 0; i < indices.size(); ++i) {
      if (scores[i] >= video.live_min_anchor_score) candidates.push_back(indices[i]);
    }
  };
  const auto adapt_and_score = [&] {
    if (waiting_inputs.size() >= static_cast<size_t>(kMinBatchNormAdaptationFrames)) {
      setup.network->AdaptBatchNorm(waiting_inputs, detector.random_seed, detector.num_threads);
    }
    adapted = true;
    if (!waiting_inputs.empty()) score(waiting_frames, waiting_inputs);
    waiting_inputs.clear();
    waiting_frames.clear();
  };
  // Registers frame k against PLACE into the model, as anchor_register
  // does; true if it registered.
  const auto register_anchor = [&](size_t k) {
    ++num_attempts;
    std::vector<AnchorSpec> spec = {{frames[k].name, {}}};
    ListPlaceImages(*setup.model, setup.place_names, &spec);
    const AnchorRegistrationSummary result =
        RegisterAnchors(database, spec, *setup.anchor_options, setup.model);
    anchor_log.anchors.insert(anchor_log.anchors.end(), result.anchors.begin(),
                              result.anchors.end());
    anchor_log.num_registered += result.num_registered;
    if (result.num_registered > 0) anchors.push_back(frames[k].name);
    return result.num_registered > 0;
  };
  // Before the registration starts: tries the candidates in arrival order
  // until one registers; then the frames so far are registered from it.
  const auto try_candidates = [&] {
    while (!live && !candidates.empty() && num_attempts < video.live_max_anchor_attempts) {
      const size_t k = candidates.front();
      candidates.pop_front();
      if (!register_anchor(k)) continue;
      std::vector<std::string> names;
      for (const ExtractedFrame& frame : frames) names.push_back(frame.name);
      live.emplace(database, names, *setup.sequential, setup.model, retrieval_so_far);
      live->Start();
      stream_new();
      LOG(INFO) << "anchor " << frames[k].name << " registered at " << feed.Now() << " s; "
                << names.size() << " frames so far";
    }
  };
  const auto consume = [&](const ArrivedFrame& arrived, const SiftFeatures& features) {
    const size_t k = frames.size();
    frames.push_back(writer.Write(arrived.frame, features));
    arrival_s.push_back(arrived.arrival_s);
    pose_s.push_back(std::numeric_limits<double>::quiet_NaN());
    std::vector<image_t> ranked;
    if (setup.retrieval != nullptr) {
      ranked = setup.retrieval->Rank(
          features.descriptors, static_cast<size_t>(setup.sequential->num_retrieval_candidates));
    }
    if (live) {
      // Later anchors are not tried live: one registered alone, with no other
      // anchor to agree with, may sit on a repeated part and then has the
      // unconfirmed tracking redone from it (seen on the default preset:
      // frame 574, 80 mm off, took every frame along).
      live->Add(arrived.frame.name, ranked);
      stream_new();
      return;
    }
    // Candidates: listed, or scored (once the statistics are adapted).
    if (setup.network == nullptr) {
      if (listed.count(arrived.frame.name) > 0) candidates.push_back(k);
    } else {
      GreyImage input = ResizeArea(ToGrey(arrived.frame.grey), setup.network->input_width(),
                                   setup.network->input_height());
      if (adapted) {
        score({k}, {input});
      } else {
        waiting_inputs.push_back(std::move(input));
        waiting_frames.push_back(k);
        if (waiting_inputs.size() >= static_cast<size_t>(video.live_adaptation_frames)) {
          adapt_and_score();
        }
      }
    }
    if (!ranked.empty()) retrieval_so_far[frames.back().image_id] = std::move(ranked);
    try_candidates();
  };

  // Each arrived frame has its features extracted on a thread of its own (up
  // to 2 * num_threads at once) while the earlier ones are registered here.
  struct InFlight {
    std::shared_ptr<ArrivedFrame> frame;
    std::future<SiftFeatures> features;
  };
  std::deque<InFlight> in_flight;
  const SiftExtractionOptions& sift = *setup.sift;
  while (true) {
    while (in_flight.size() < static_cast<size_t>(2 * setup.num_threads)) {
      std::optional<ArrivedFrame> arrived = feed.Next(/*wait=*/in_flight.empty());
      if (!arrived) break;
      auto shared = std::make_shared<ArrivedFrame>(std::move(*arrived));
      in_flight.push_back({shared, std::async(std::launch::async, [shared, &sift] {
                             return ExtractSift(shared->frame.grey, sift);
                           })});
    }
    if (in_flight.empty()) break;
    InFlight next = std::move(in_flight.front());
    in_flight.pop_front();
    consume(*next.frame, next.features.get());
  }
  if (frames.empty()) ThrowError("the live source ended before its first frame");
  if (!adapted) {
    adapt_and_score();
    try_candidates();
  }
  if (!live) {
    ThrowError("no anchor was registered among the ", frames.size(), " frames (", num_attempts,
               " tried",
               anchor_log.anchors.empty() ? "" : ": " + internal::FailureReasons(anchor_log), ")");
  }
  const double feed_end_s = feed.Now();
  const SequentialRegistrationSummary summary = live->Finish();
  stream_new();  // frames the last retries registered
  transaction->Commit();
  transaction.reset();
  live.reset();
  open_database.reset();
  if (video.write_matches) {
    const size_t num =
        internal::WriteMatchesToDatabase(output.path() / "database.db", summary.computed_matches);
    LOG(INFO) << num << " computed image pairs stored in the output database";
  }

  WriteRegistrationOutputs(*setup.model, summary.frames, output.path());
  WriteFrameTable(frames, output.path() / "frames.csv");
  internal::WriteAnchorLog(anchor_log, output.path() / "anchor_log.csv");
  WriteAnchorList(anchors, output.path() / "anchors.txt");
  WriteLatencyTable(frames, arrival_s, pose_s, output.path() / "latency.csv");
  stream.Flush();
  fs::rename(stream_path, output.path() / "live_trajectory.txt");
  output.Commit();
  committed = true;

  // Latency of the poses given while frames arrived, and the share of all
  // frames whose pose was out before the next frame arrived.
  std::vector<double> latencies, gaps;
  size_t num_in_time = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (k > 0) gaps.push_back(arrival_s[k] - arrival_s[k - 1]);
    if (std::isnan(pose_s[k]) || pose_s[k] > feed_end_s) continue;
    latencies.push_back(pose_s[k] - arrival_s[k]);
  }
  const double interval_s = video.live_fps > 0.0 ? 1.0 / video.live_fps : Quantile(gaps, 0.5);
  for (const double latency : latencies) num_in_time += latency <= interval_s ? 1 : 0;
  LOG(INFO) << "live: " << summary.num_registered << " of " << frames.size()
            << " frames registered; latency p50 " << 1e3 * Quantile(latencies, 0.5) << " ms, p95 "
            << 1e3 * Quantile(latencies, 0.95) << " ms over the " << latencies.size()
            << " poses given live; " << num_in_time << " of " << frames.size() << " ("
            << 100.0 * num_in_time / frames.size() << "%) out before the next frame (every "
            << 1e3 * interval_s << " ms); wrote " << out.string();
  return EXIT_SUCCESS;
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
      LiveSetup setup;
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
      return RunLive(std::move(setup));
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
    WriteFrameTable(frames, output.path() / "frames.csv");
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
