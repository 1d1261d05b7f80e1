#include "sfm/single_image_registration.h"

#include <unordered_map>
#include <unordered_set>

#include <glog/logging.h>

#include "sfm/correspondences.h"
#include "sfm/feature_cache.h"
#include "sfm/pair_index.h"
#include "sfm/registration_common.h"
#include "sfm/retrieval_candidates.h"
#include "util/error.h"
#include "util/option_check.h"
#include "util/timer.h"

namespace anchorloc {

bool SingleImageRegistrationOptions::Check() const {
  CHECK_OPTION_GE(num_retrieval_candidates, 1);
  CHECK_OPTION_NESTED(matching);
  CHECK_OPTION_GE(max_correspondences_per_keypoint, 1);
  CHECK_OPTION_NESTED(pose);
  CHECK_OPTION_GE(feature_cache_size, 1);
  return true;
}

SingleImageRegistrationSummary RegisterImagesIndependently(
    const Database& database, const std::vector<std::string>& frame_names,
    const SingleImageRegistrationOptions& options, Reconstruction* model,
    const std::map<image_t, std::vector<image_t>>& retrieval,
    const std::function<void(const RegistrationProgress&)>& progress) {
  ThrowIfInvalid(options, "SingleImageRegistration options");
  ConformModelToDatabase(database, "input model", model);
  const std::unordered_map<std::string, DatabaseImage> by_name = DatabaseImagesByName(database);
  std::vector<const DatabaseImage*> frames;
  std::unordered_set<image_t> frame_ids;
  for (const std::string& name : frame_names) {
    const auto it = by_name.find(name);
    if (it == by_name.end()) {
      ThrowError("frame '", name, "' is not an image of ", database.path().string());
    }
    if (!frame_ids.insert(it->second.image_id).second) {
      ThrowError("frame '", name, "' is listed twice");
    }
    frames.push_back(&it->second);
  }
  // The reference is fixed before any frame enters the model, so that a
  // registered frame can never become another frame's candidate.
  std::vector<image_t> reference_list;
  for (const image_t image_id : model->ImageIds()) {
    if (frame_ids.count(image_id) == 0) reference_list.push_back(image_id);
  }
  const std::unordered_set<image_t> reference_ids(reference_list.begin(), reference_list.end());
  const VerifiedPairIndex pairs(database.ReadVerifiedImagePairs());
  FeatureCache features(&database, static_cast<size_t>(options.feature_cache_size));
  CandidateMatcher matcher(&database, &features, &pairs, options.matching);
  LOG(INFO) << frames.size() << " frames, " << reference_list.size() << " reference images, "
            << model->NumPoints3D() << " points, " << pairs.NumPairs()
            << " verified pairs in the database";

  SingleImageRegistrationSummary summary;
  const Timer timer;
  RegistrationProgress report;
  report.num_frames = frames.size();
  for (const DatabaseImage* frame : frames) {
    const Timer frame_timer;
    FrameRecord record;
    record.name = frame->name;
    record.image_id = frame->image_id;
    if (model->ExistsImage(frame->image_id)) {
      record.registered = true;
      record.method = RegistrationMethod::kAnchor;
    } else {
      std::vector<FrameCandidate> candidates;
      for (const image_t other :
           RetrievalCandidates(frame->image_id, pairs, retrieval, reference_ids,
                               static_cast<size_t>(options.num_retrieval_candidates))) {
        candidates.push_back({other, CandidateKind::kRetrieval});
      }
      AddCameraIfMissing(database, frame->camera_id, model,
                         options.intrinsics_from_reference ? &reference_list : nullptr);
      const Camera& camera = model->GetCamera(frame->camera_id);
      const std::vector<CandidateMatches> matches =
          matcher.Match(*model, frame->image_id, camera, candidates, /*prior=*/nullptr);
      CorrespondenceCollector collector;
      for (const CandidateMatches& candidate : matches) {
        collector.AddMatches(*model, candidate.image_id, candidate.matches);
      }
      record.num_retrieval = matches.size();
      const std::vector<Correspondence2D3D> correspondences =
          collector.Resolve(static_cast<size_t>(options.max_correspondences_per_keypoint));
      record.num_correspondences = correspondences.size();
      const std::shared_ptr<const KeypointPositionList> keypoints =
          features.Keypoints(frame->image_id);
      std::vector<Eigen::Vector2d> points2D;
      std::vector<Eigen::Vector3d> points3D;
      CorrespondencePoints(*model, *keypoints, correspondences, &points2D, &points3D);
      const std::optional<FramePoseEstimate> estimate =
          EstimateFramePose(camera, points2D, points3D, options.pose);
      if (estimate) {
        AddRegisteredImage(*frame, *keypoints, estimate->cam_from_world, model);
        LinkPoseInliers(model, frame->image_id, correspondences, estimate->inlier_mask);
        record.registered = true;
        record.method = RegistrationMethod::kSingleImage;
        record.num_inliers = estimate->num_inliers;
        record.mean_reproj_error_px = estimate->mean_reproj_error_px;
      }
    }
    record.time_ms = frame_timer.ElapsedMilliseconds();
    summary.num_registered += record.registered ? 1 : 0;
    summary.frames.push_back(std::move(record));
    ++report.num_done;
    report.num_registered = summary.num_registered;
    report.elapsed_s = timer.ElapsedSeconds();
    if (progress) progress(report);
  }
  summary.registration_time_s = timer.ElapsedSeconds();
  return summary;
}

}  // namespace anchorloc
