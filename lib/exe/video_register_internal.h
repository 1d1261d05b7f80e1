// Internal to video_register: its options, the frames' database writer and
// retrieval, which the offline run (video_register.cc) and the live one
// (video_register_live.cc) share.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "anchors/anchor_detector.h"
#include "features/sift_extraction.h"
#include "features/visual_vocabulary.h"
#include "scene/database.h"
#include "scene/reconstruction.h"
#include "sfm/anchor_registration.h"
#include "sfm/sequential_registration.h"
#include "util/file.h"
#include "util/option_check.h"
#include "video/frame_source.h"

namespace anchorloc::internal {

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

// Writes each frame with its features into the output database; the first
// frame's size picks the camera: a copy of the reference camera of that size.
class FrameDatabaseWriter {
 public:
  FrameDatabaseWriter(const Reconstruction& reference, std::filesystem::path reference_path,
                      std::filesystem::path input_database_path, Database* database)
      : reference_(reference),
        reference_path_(std::move(reference_path)),
        input_database_path_(std::move(input_database_path)),
        database_(database) {}

  // Throws if the frame's size is not the first frame's, no reference camera
  // has the first frame's size, or the database holds an image of its name.
  ExtractedFrame Write(const SourceFrame& frame, const SiftFeatures& features);

 private:
  const Reconstruction& reference_;
  const std::filesystem::path reference_path_;
  const std::filesystem::path input_database_path_;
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
                     const VisualVocabularyOptions& options);
  // The up to max_num best reference images, best first.
  std::vector<image_t> Rank(const FeatureDescriptors& descriptors, size_t max_num) const;

 private:
  VisualVocabulary vocabulary_;
  ImageRetrieval retrieval_;
};

// Writes frames.csv: name,source_index,time_s,features.
void WriteFrameTable(const std::vector<ExtractedFrame>& frames, const std::filesystem::path& path);

// What a live run works with, parsed and opened by RunVideoRegister.
struct LiveSetup {
  std::filesystem::path reference_path;
  std::filesystem::path database_path;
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

// --live 1 (video_register_live.cc): frames registered as they arrive, each
// pose appended to OUT/trajectory.txt at once; the offline outputs at the
// end, with live_trajectory.txt and latency.csv. Returns EXIT_SUCCESS or
// throws.
int RunLiveVideoRegister(LiveSetup setup);

}  // namespace anchorloc::internal
