#include "sfm/anchor_registration.h"

#include <unordered_map>
#include <unordered_set>

#include <glog/logging.h>

#include "sfm/correspondences.h"
#include "sfm/pair_index.h"
#include "sfm/registration_common.h"
#include "util/error.h"
#include "util/file.h"
#include "util/string.h"
#include "util/timer.h"

namespace anchorloc {

std::vector<AnchorSpec> ReadAnchorList(const std::filesystem::path& path) {
  std::vector<AnchorSpec> anchors;
  std::unordered_map<std::string, size_t> line_of;
  RequireFile(path, "anchor list");
  const std::vector<std::string> lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    std::string line = lines[i];
    const size_t comment = line.find('#');
    if (comment != std::string::npos) line.resize(comment);
    std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.empty()) continue;
    const auto [it, inserted] = line_of.emplace(fields[0], i + 1);
    if (!inserted) {
      ThrowError(path.string(), ":", i + 1, ": anchor '", fields[0],
                 "' is already listed on line ", it->second);
    }
    AnchorSpec spec;
    spec.name = fields[0];
    spec.reference_names.assign(fields.begin() + 1, fields.end());
    anchors.push_back(std::move(spec));
  }
  if (anchors.empty()) ThrowError(path.string(), ": the anchor list names no image");
  return anchors;
}

bool AnchorRegistrationOptions::Check() const {
  return max_num_candidates >= 1 && max_correspondences_per_keypoint >= 1 && matching.Check() && pose.Check() &&
         triangulation.Check() && bundle.Check() && feature_cache_size >= 1;
}

namespace {

// The anchors registered so far with the matches that registered them.
struct RegisteredAnchor {
  image_t image_id;
  std::vector<CandidateMatches> matches;
};

// Computed (not database) matches of a registered pair that satisfy the
// epipolar constraint of the two poses.
std::vector<FeatureMatch> EpipolarInliers(const Reconstruction& model, FeatureCache* features,
                                          image_t image_id1, image_t image_id2,
                                          const std::vector<FeatureMatch>& matches,
                                          double max_error_px) {
  const Image& image1 = model.GetImage(image_id1);
  const Image& image2 = model.GetImage(image_id2);
  return FilterMatchesByEpipolarError(
      model.GetCamera(image1.camera_id), image1.cam_from_world, *features->Keypoints(image_id1),
      model.GetCamera(image2.camera_id), image2.cam_from_world, *features->Keypoints(image_id2),
      matches, max_error_px);
}

}  // namespace

AnchorRegistrationSummary RegisterAnchors(const Database& database,
                                          const std::vector<AnchorSpec>& anchors,
                                          const AnchorRegistrationOptions& options,
                                          Reconstruction* model) {
  if (!options.Check()) ThrowError("invalid AnchorRegistration options");
  CheckModelMatchesDatabase(*model, database, "reference model");
  const std::unordered_map<std::string, DatabaseImage> by_name = DatabaseImagesByName(database);
  std::unordered_map<std::string, image_t> reference_by_name;
  for (const image_t image_id : model->ImageIds()) {
    reference_by_name.emplace(model->GetImage(image_id).name, image_id);
  }
  const point3D_t max_input_point3D_id = MaxPoint3DId(*model);
  const auto is_frozen_point = [max_input_point3D_id](point3D_t id) {
    return id <= max_input_point3D_id;
  };
  const std::vector<image_t> reference_ids = model->ImageIds();
  std::unordered_set<camera_t> reference_cameras;
  for (const image_t image_id : reference_ids) {
    reference_cameras.insert(model->GetImage(image_id).camera_id);
  }
  const VerifiedPairIndex pairs(database.ReadVerifiedImagePairs());
  FeatureCache features(&database, static_cast<size_t>(options.feature_cache_size));
  CandidateMatcher matcher(&database, &features, &pairs, options.matching);

  AnchorRegistrationSummary summary;
  std::vector<RegisteredAnchor> registered;
  for (const AnchorSpec& spec : anchors) {
    Timer timer;
    AnchorResult result;
    result.name = spec.name;
    const auto it = by_name.find(spec.name);
    if (it == by_name.end()) {
      ThrowError("anchor '", spec.name, "' is not an image of ", database.path().string());
    }
    const DatabaseImage& anchor = it->second;
    result.image_id = anchor.image_id;
    if (reference_by_name.count(spec.name) > 0) {
      ThrowError("anchor '", spec.name, "' is an image of the reference model");
    }
    std::vector<FrameCandidate> candidates;
    for (const std::string& name : spec.reference_names) {
      const auto ref = reference_by_name.find(name);
      if (ref == reference_by_name.end()) {
        ThrowError("anchor '", spec.name, "': listed image '", name,
                   "' is not in the reference model");
      }
      candidates.push_back({ref->second, CandidateKind::kListed});
    }
    if (spec.reference_names.empty()) {
      for (const PairPartner& partner : pairs.Partners(anchor.image_id)) {
        if (candidates.size() >= static_cast<size_t>(options.max_num_candidates)) break;
        if (!model->ExistsImage(partner.image_id)) continue;
        if (reference_by_name.count(model->GetImage(partner.image_id).name) == 0) continue;
        candidates.push_back({partner.image_id, CandidateKind::kRetrieval});
      }
    }
    result.num_candidates = candidates.size();
    AddCameraIfMissing(database, anchor.camera_id, model,
                       options.intrinsics_from_reference ? &reference_ids : nullptr);
    const Camera& camera = model->GetCamera(anchor.camera_id);
    std::vector<CandidateMatches> matches =
        matcher.Match(*model, anchor.image_id, camera, candidates, nullptr);
    result.num_matched_candidates = matches.size();
    CorrespondenceCollector collector;
    for (const CandidateMatches& candidate : matches) {
      collector.AddMatches(*model, candidate.image_id, candidate.matches);
    }
    const std::vector<Correspondence2D3D> correspondences = collector.Resolve(
        static_cast<size_t>(options.max_correspondences_per_keypoint));
    result.num_correspondences = correspondences.size();
    const std::shared_ptr<const KeypointPositionList> keypoints =
        features.Keypoints(anchor.image_id);
    std::vector<Eigen::Vector2d> points2D;
    std::vector<Eigen::Vector3d> points3D;
    for (const Correspondence2D3D& c : correspondences) {
      points2D.push_back((*keypoints)[c.point2D_idx]);
      points3D.push_back(model->GetPoint3D(c.point3D_id).xyz);
    }
    const std::optional<FramePoseEstimate> estimate =
        candidates.empty() ? std::nullopt
                           : EstimateFramePose(camera, points2D, points3D, options.pose);
    if (candidates.empty()) {
      result.failure = "no candidate reference image (no verified partner in the database)";
    } else if (!estimate) {
      result.failure = StrCat("no pose with >= ", options.pose.min_num_inliers, " inliers from ",
                              correspondences.size(), " 2D-3D correspondences");
    } else {
      AddRegisteredImage(anchor, *keypoints, estimate->cam_from_world, model);
      LinkPoseInliers(model, anchor.image_id, correspondences, estimate->inlier_mask);
      result.registered = true;
      result.num_inliers = estimate->num_inliers;
      result.mean_reproj_error_px = estimate->mean_reproj_error_px;
      registered.push_back({anchor.image_id, std::move(matches)});
      ++summary.num_registered;
    }
    result.time_ms = timer.ElapsedMilliseconds();
    LOG(INFO) << "anchor " << spec.name << ": "
              << (result.registered ? StrCat("registered, ", result.num_inliers, " inliers of ",
                                             result.num_correspondences, ", ",
                                             result.mean_reproj_error_px, " px")
                                    : StrCat("NOT registered: ", result.failure))
              << " (" << result.num_matched_candidates << "/" << result.num_candidates
              << " candidates matched)";
    summary.anchors.push_back(std::move(result));
  }

  std::vector<image_t> registered_ids;
  for (const RegisteredAnchor& anchor : registered) registered_ids.push_back(anchor.image_id);
  if (options.triangulate) {
    std::vector<point3D_t> new_point_ids;
    for (const RegisteredAnchor& anchor : registered) {
      std::vector<TriangulationPartner> partners;
      for (const CandidateMatches& candidate : anchor.matches) {
        TriangulationPartner partner;
        partner.image_id = candidate.image_id;
        partner.may_link_existing = false;  // reference tracks stay as they were
        partner.matches = candidate.source == MatchSource::kDatabase
                              ? candidate.matches
                              : EpipolarInliers(*model, &features, anchor.image_id,
                                                candidate.image_id, candidate.matches,
                                                options.matching.guided.max_epipolar_error);
        partners.push_back(std::move(partner));
      }
      for (const image_t other : registered_ids) {
        if (other == anchor.image_id) continue;
        std::optional<std::vector<FeatureMatch>> matches =
            matcher.DatabaseMatches(anchor.image_id, other);
        if (matches) partners.push_back({other, std::move(*matches), true});
      }
      TriangulateFrame(model, anchor.image_id, partners, options.triangulation, &new_point_ids);
    }
    summary.num_new_points = new_point_ids.size();
  }
  if (options.bundle_adjust && !registered_ids.empty()) {
    std::vector<camera_t> variable_cameras;
    if (options.refine_intrinsics) {
      std::unordered_set<camera_t> seen;
      for (const image_t image_id : registered_ids) {
        const camera_t camera_id = model->GetImage(image_id).camera_id;
        if (reference_cameras.count(camera_id) == 0 && seen.insert(camera_id).second) {
          variable_cameras.push_back(camera_id);
        }
      }
    }
    summary.bundle = AdjustRegisteredFrames(model, registered_ids, is_frozen_point,
                                            options.bundle, variable_cameras);
    LOG(INFO) << "anchor bundle adjustment: " << summary.bundle.solve.BriefReport() << "; "
              << summary.bundle.num_filtered_observations << " observations filtered";
  }
  size_t num_new_points = 0;
  for (const point3D_t id : model->Point3DIds()) num_new_points += is_frozen_point(id) ? 0 : 1;
  summary.num_new_points = num_new_points;
  return summary;
}

}  // namespace anchorloc
