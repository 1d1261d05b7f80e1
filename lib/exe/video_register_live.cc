// video_register --live 1 (RunLiveVideoRegister).
#include <algorithm>
#include <cmath>
#include <deque>
#include <fstream>
#include <future>
#include <limits>
#include <map>
#include <optional>
#include <unordered_set>

#include <glog/logging.h>

#include "anchors/anchor_io.h"
#include "anchors/image_preprocessing.h"
#include "eval/trajectory_io.h"
#include "exe/anchor_register.h"
#include "exe/registration_io.h"
#include "exe/sequential_register.h"
#include "exe/video_register_internal.h"
#include "util/error.h"
#include "video/live_feed.h"

namespace anchorloc::internal {
namespace fs = std::filesystem;
namespace {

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

}  // namespace

int RunLiveVideoRegister(LiveSetup setup) {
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

}  // namespace anchorloc::internal
