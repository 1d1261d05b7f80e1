#include "sfm/anchor_registration.h"

#include <algorithm>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include <glog/logging.h>

#include "sfm/correspondences.h"
#include "sfm/motion_model.h"
#include "sfm/pair_index.h"
#include "sfm/registration_common.h"
#include "util/error.h"
#include "util/file.h"
#include "util/option_check.h"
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
      ThrowError(path.string(), ":", i + 1, ": anchor '", fields[0], "' is already listed on line ",
                 it->second);
    }
    AnchorSpec spec;
    spec.name = fields[0];
    spec.reference_names.assign(fields.begin() + 1, fields.end());
    anchors.push_back(std::move(spec));
  }
  if (anchors.empty()) ThrowError(path.string(), ": the anchor list names no image");
  return anchors;
}

std::vector<std::string> ListPlaceImages(const Reconstruction& model,
                                         const std::vector<std::string>& place_names,
                                         std::vector<AnchorSpec>* anchors) {
  if (place_names.empty()) ThrowError("the list of place images is empty");
  std::vector<std::string> present, missing;
  for (const std::string& name : place_names) {
    (model.FindImageWithName(name) != nullptr ? present : missing).push_back(name);
  }
  if (present.empty()) {
    ThrowError("none of the ", place_names.size(), " place images (first: '", place_names[0],
               "') is an image of the reference model");
  }
  for (AnchorSpec& anchor : *anchors) {
    if (anchor.reference_names.empty()) anchor.reference_names = present;
  }
  return missing;
}

bool AnchorConsistencyOptions::Check() const {
  CHECK_OPTION_GE(max_frame_gap, 1);
  CHECK_OPTION_GT(max_rotation_deg, 0.0);
  CHECK_OPTION_GT(max_distance_depth_ratio, 0.0);
  CHECK_OPTION_GE(min_support_ratio, 1.0);
  return true;
}

bool AnchorRegistrationOptions::Check() const {
  CHECK_OPTION_GE(max_num_candidates, 1);
  CHECK_OPTION_GE(max_correspondences_per_keypoint, 1);
  CHECK_OPTION_NESTED(matching);
  CHECK_OPTION_NESTED(pose);
  CHECK_OPTION_NESTED(triangulation);
  CHECK_OPTION_NESTED(bundle);
  CHECK_OPTION_GE(feature_cache_size, 1);
  CHECK_OPTION_NESTED(consistency);
  return true;
}

std::vector<bool> FindConsistentAnchors(const std::vector<AnchorPose>& anchors,
                                        const AnchorConsistencyOptions& options) {
  const size_t n = anchors.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&anchors](size_t a, size_t b) {
    return anchors[a].frame_index < anchors[b].frame_index;
  });
  const auto near = [&anchors, &options](size_t a, size_t b) {
    const size_t fa = anchors[a].frame_index, fb = anchors[b].frame_index;
    return (fa > fb ? fa - fb : fb - fa) <= static_cast<size_t>(options.max_frame_gap);
  };
  // Union-find over consistent pairs.
  std::vector<size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&parent](size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n && near(order[i], order[j]); ++j) {
      const AnchorPose& a = anchors[order[i]];
      const AnchorPose& b = anchors[order[j]];
      const double depth = 0.5 * (a.scene_depth + b.scene_depth);
      if (RotationDifferenceDeg(a.cam_from_world, b.cam_from_world) <= options.max_rotation_deg &&
          CenterDistance(a.cam_from_world, b.cam_from_world) <=
              options.max_distance_depth_ratio * depth) {
        parent[find(order[i])] = find(order[j]);
      }
    }
  }
  std::vector<size_t> group_support(n, 0);
  for (size_t i = 0; i < n; ++i) group_support[find(i)] += anchors[i].num_inliers;
  std::vector<bool> keep(n, true);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n && keep[order[i]]; ++j) {
      if (near(order[i], order[j]) &&
          static_cast<double>(group_support[find(order[j])]) >=
              options.min_support_ratio * static_cast<double>(group_support[find(order[i])]) &&
          find(order[j]) != find(order[i])) {
        keep[order[i]] = false;
      }
    }
  }
  return keep;
}

namespace {

// The anchors registered so far with the matches that registered them.
struct RegisteredAnchor {
  image_t image_id;
  std::vector<CandidateMatches> matches;
};

// An anchor whose pose was found, before the consistency check.
struct PosedAnchor {
  size_t result_index;  // into the summary's anchors
  DatabaseImage image;
  std::shared_ptr<const KeypointPositionList> keypoints;
  FramePoseEstimate estimate;
  std::vector<Correspondence2D3D> correspondences;
  std::vector<CandidateMatches> matches;
  AnchorPose pose;
};

// Computed (not database) matches of a registered pair that satisfy the
// epipolar constraint of the two poses.
std::vector<FeatureMatch> EpipolarInliers(const Reconstruction& model, FeatureCache* features,
                                          image_t image_id1, image_t image_id2,
                                          const std::vector<FeatureMatch>& matches,
                                          double max_error_px) {
  const Image& image1 = model.GetImage(image_id1);
  const Image& image2 = model.GetImage(image_id2);
  return FilterMatchesByEpipolarError(model.GetCamera(image1.camera_id), image1.cam_from_world,
                                      *features->Keypoints(image_id1),
                                      model.GetCamera(image2.camera_id), image2.cam_from_world,
                                      *features->Keypoints(image_id2), matches, max_error_px);
}

}  // namespace

AnchorRegistrationSummary RegisterAnchors(const Database& database,
                                          const std::vector<AnchorSpec>& anchors,
                                          const AnchorRegistrationOptions& options,
                                          Reconstruction* model) {
  ThrowIfInvalid(options, "AnchorRegistration options");
  ConformModelToDatabase(database, "reference model", model);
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

  // Time order of the frames: the non-reference database images by name.
  std::vector<std::string> frame_names;
  for (const auto& [name, image] : by_name) {
    if (reference_by_name.count(name) == 0) frame_names.push_back(name);
  }
  std::sort(frame_names.begin(), frame_names.end());
  const auto frame_index_of = [&frame_names](const std::string& name) {
    return static_cast<size_t>(std::lower_bound(frame_names.begin(), frame_names.end(), name) -
                               frame_names.begin());
  };

  AnchorRegistrationSummary summary;
  std::vector<PosedAnchor> posed_anchors;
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
    // Listed images the model lacks (a mapper drops images it cannot
    // register) are skipped, as place images are.
    size_t num_unlisted = 0;
    for (const std::string& name : spec.reference_names) {
      const auto ref = reference_by_name.find(name);
      if (ref == reference_by_name.end()) {
        LOG(WARNING) << "anchor " << spec.name << ": listed image " << name
                     << " is not in the reference model; skipped";
        ++num_unlisted;
        continue;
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
    const std::vector<Correspondence2D3D> correspondences =
        collector.Resolve(static_cast<size_t>(options.max_correspondences_per_keypoint));
    result.num_correspondences = correspondences.size();
    const std::shared_ptr<const KeypointPositionList> keypoints =
        features.Keypoints(anchor.image_id);
    std::vector<Eigen::Vector2d> points2D;
    std::vector<Eigen::Vector3d> points3D;
    CorrespondencePoints(*model, *keypoints, correspondences, &points2D, &points3D);
    const std::optional<FramePoseEstimate> estimate =
        candidates.empty() ? std::nullopt
                           : EstimateFramePose(camera, points2D, points3D, options.pose);
    if (candidates.empty() && num_unlisted > 0) {
      result.failure = StrCat("none of its ", num_unlisted,
                              " listed reference images is in the reference model");
    } else if (candidates.empty()) {
      result.failure = "no candidate reference image (no verified partner in the database)";
    } else if (!estimate) {
      result.failure = StrCat("no pose with >= ", options.pose.min_num_inliers, " inliers from ",
                              correspondences.size(), " 2D-3D correspondences");
    } else {
      result.num_inliers = estimate->num_inliers;
      result.mean_reproj_error_px = estimate->mean_reproj_error_px;
      PosedAnchor posed{summary.anchors.size(), anchor,      keypoints, *estimate, correspondences,
                        std::move(matches),     AnchorPose()};
      posed.pose.frame_index = frame_index_of(anchor.name);
      posed.pose.cam_from_world = estimate->cam_from_world;
      posed.pose.scene_depth = MedianInlierDepth(*model, *estimate, correspondences);
      posed.pose.num_inliers = estimate->num_inliers;
      posed_anchors.push_back(std::move(posed));
    }
    result.time_ms = timer.ElapsedMilliseconds();
    LOG(INFO) << "anchor " << spec.name << ": "
              << (estimate
                      ? StrCat("pose with ", result.num_inliers, " inliers of ",
                               result.num_correspondences, ", ", result.mean_reproj_error_px, " px")
                      : StrCat("NOT registered: ", result.failure))
              << " (" << result.num_matched_candidates << "/" << result.num_candidates
              << " candidates matched)";
    summary.anchors.push_back(std::move(result));
  }

  // A pose at a repeated part elsewhere disagrees with the anchors around it.
  std::vector<AnchorPose> poses;
  for (const PosedAnchor& posed : posed_anchors) poses.push_back(posed.pose);
  const std::vector<bool> consistent = options.reject_inconsistent
                                           ? FindConsistentAnchors(poses, options.consistency)
                                           : std::vector<bool>(poses.size(), true);
  std::vector<RegisteredAnchor> registered;
  for (size_t i = 0; i < posed_anchors.size(); ++i) {
    PosedAnchor& posed = posed_anchors[i];
    AnchorResult& result = summary.anchors[posed.result_index];
    if (!consistent[i]) {
      result.failure = "its pose disagrees with the anchors near it in time (a repeated part?)";
      LOG(WARNING) << "anchor " << result.name << " rejected: " << result.failure;
      continue;
    }
    AddRegisteredImage(posed.image, *posed.keypoints, posed.estimate.cam_from_world, model);
    LinkPoseInliers(model, posed.image.image_id, posed.correspondences, posed.estimate.inlier_mask);
    result.registered = true;
    registered.push_back({posed.image.image_id, std::move(posed.matches)});
    ++summary.num_registered;
  }
  LOG(INFO) << summary.num_registered << " of " << anchors.size() << " anchors registered ("
            << posed_anchors.size() - summary.num_registered << " rejected as inconsistent)";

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
        partner.matches =
            candidate.source == MatchSource::kDatabase
                ? candidate.matches
                : EpipolarInliers(*model, &features, anchor.image_id, candidate.image_id,
                                  candidate.matches, options.matching.guided.max_epipolar_error);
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
    summary.bundle = AdjustRegisteredFrames(model, registered_ids, is_frozen_point, options.bundle,
                                            variable_cameras, &features);
    LOG(INFO) << "anchor bundle adjustment: " << summary.bundle.solve.BriefReport() << "; "
              << summary.bundle.num_filtered_observations << " observations filtered";
    // A new point whose anchor observations the adjustment filtered is left
    // to reference images alone, and would pass for one of the reference's
    // points: sequential registration takes every point up to the largest id
    // no frame sees for the reference's.
    const std::unordered_set<image_t> anchor_ids(registered_ids.begin(), registered_ids.end());
    size_t num_orphans = 0;
    for (const point3D_t id : model->Point3DIds()) {
      if (is_frozen_point(id)) continue;
      const std::vector<TrackElement>& track = model->GetPoint3D(id).track;
      if (std::none_of(track.begin(), track.end(), [&](const TrackElement& element) {
            return anchor_ids.count(element.image_id) > 0;
          })) {
        model->DeletePoint3D(id);
        ++num_orphans;
      }
    }
    summary.bundle.num_deleted_points += num_orphans;
    VLOG_IF(1, num_orphans > 0) << num_orphans
                                << " new points no anchor sees after the adjustment deleted";
  }
  size_t num_new_points = 0;
  for (const point3D_t id : model->Point3DIds()) num_new_points += is_frozen_point(id) ? 0 : 1;
  summary.num_new_points = num_new_points;
  return summary;
}

}  // namespace anchorloc
