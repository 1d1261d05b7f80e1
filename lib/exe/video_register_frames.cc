#include <algorithm>
#include <fstream>

#include <glog/logging.h>

#include "exe/video_register_internal.h"
#include "util/error.h"
#include "util/string.h"
#include "util/timer.h"

namespace anchorloc::internal {
namespace fs = std::filesystem;
namespace {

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

}  // namespace

ExtractedFrame FrameDatabaseWriter::Write(const SourceFrame& frame, const SiftFeatures& features) {
  if (camera_id_ == kInvalidCameraId) {
    width_ = frame.grey.width;
    height_ = frame.grey.height;
    camera_id_ = AddFrameCamera(reference_, reference_path_, width_, height_, database_);
  } else if (frame.grey.width != width_ || frame.grey.height != height_) {
    ThrowError(frame.name, " is ", frame.grey.width, " x ", frame.grey.height, ", the first frame ",
               width_, " x ", height_);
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

ReferenceRetrieval::ReferenceRetrieval(const Database& database, const Reconstruction& reference,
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

std::vector<image_t> ReferenceRetrieval::Rank(const FeatureDescriptors& descriptors,
                                              size_t max_num) const {
  std::vector<image_t> ranked;
  for (const auto& [id, score] : retrieval_.Query(vocabulary_.Quantize(descriptors), max_num)) {
    ranked.push_back(id);
  }
  return ranked;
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

}  // namespace anchorloc::internal
