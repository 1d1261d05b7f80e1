#include "sfm/frame_triangulation.h"

#include <algorithm>
#include <limits>
#include <unordered_map>

#include "estimators/track_builder.h"
#include "util/error.h"
#include "util/option_check.h"

namespace anchorloc {
namespace {

void CheckMatchRange(const Image& frame, const Image& partner,
                     const std::vector<FeatureMatch>& matches) {
  for (const FeatureMatch& match : matches) {
    if (match.point2D_idx1 >= frame.points2D.size() ||
        match.point2D_idx2 >= partner.points2D.size()) {
      ThrowError("matches of images ", frame.image_id, " (", frame.name, ") and ", partner.image_id,
                 " (", partner.name, ") refer to keypoints ", match.point2D_idx1, "/",
                 match.point2D_idx2, " beyond their ", frame.points2D.size(), "/",
                 partner.points2D.size(), " points2D");
    }
  }
}

double ObservationError(const Reconstruction& reconstruction, image_t image_id,
                        point2D_t point2D_idx, const Eigen::Vector3d& xyz) {
  const Image& image = reconstruction.GetImage(image_id);
  return CalculateReprojectionError(image.cam_from_world, reconstruction.GetCamera(image.camera_id),
                                    image.points2D[point2D_idx].xy, xyz);
}

}  // namespace

bool FrameTriangulationOptions::Check() const {
  CHECK_OPTION_NESTED(triangulation);
  CHECK_OPTION_GT(max_link_error_px, 0);
  return true;
}

bool TrackHasImage(const Point3D& point3D, image_t image_id) {
  for (const TrackElement& element : point3D.track) {
    if (element.image_id == image_id) return true;
  }
  return false;
}

double MeanReprojectionError(const Reconstruction& reconstruction, const Point3D& point3D) {
  if (point3D.track.empty()) return 0.0;
  double sum = 0.0;
  for (const TrackElement& element : point3D.track) {
    sum += ObservationError(reconstruction, element.image_id, element.point2D_idx, point3D.xyz);
  }
  return sum / static_cast<double>(point3D.track.size());
}

FrameTriangulationSummary TriangulateFrame(Reconstruction* reconstruction, image_t frame_id,
                                           const std::vector<TriangulationPartner>& partners,
                                           const FrameTriangulationOptions& options,
                                           std::vector<point3D_t>* new_point_ids) {
  ThrowIfInvalid(options, "FrameTriangulationOptions");
  FrameTriangulationSummary summary;
  const Image& frame = reconstruction->GetImage(frame_id);
  for (const TriangulationPartner& partner : partners) {
    CheckMatchRange(frame, reconstruction->GetImage(partner.image_id), partner.matches);
  }

  // 1. Unmatched frame keypoints seen as existing points by a partner: keep,
  //    per keypoint, the proposed point with the smallest reprojection error.
  struct Link {
    point3D_t point3D_id;
    double error;
  };
  std::unordered_map<point2D_t, Link> frame_links;
  for (const TriangulationPartner& partner : partners) {
    const Image& other = reconstruction->GetImage(partner.image_id);
    for (const FeatureMatch& match : partner.matches) {
      if (frame.points2D[match.point2D_idx1].HasPoint3D()) continue;
      const point3D_t point3D_id = other.points2D[match.point2D_idx2].point3D_id;
      if (point3D_id == kInvalidPoint3DId) continue;
      const Point3D& point3D = reconstruction->GetPoint3D(point3D_id);
      const double error =
          ObservationError(*reconstruction, frame_id, match.point2D_idx1, point3D.xyz);
      if (error > options.max_link_error_px) continue;
      const auto it = frame_links.find(match.point2D_idx1);
      if (it == frame_links.end() || error < it->second.error) {
        frame_links[match.point2D_idx1] = {point3D_id, error};
      }
    }
  }
  // A point takes at most one keypoint of the frame: the best one.
  std::vector<std::pair<point2D_t, Link>> ordered(frame_links.begin(), frame_links.end());
  std::sort(ordered.begin(), ordered.end(), [](const auto& a, const auto& b) {
    return a.second.error != b.second.error ? a.second.error < b.second.error : a.first < b.first;
  });
  for (const auto& [point2D_idx, link] : ordered) {
    if (TrackHasImage(reconstruction->GetPoint3D(link.point3D_id), frame_id)) continue;
    reconstruction->AddObservation(link.point3D_id, {frame_id, point2D_idx});
    ++summary.num_frame_links;
  }

  // 2. Partner keypoints without a point matched to frame keypoints with one.
  if (options.link_partner_keypoints) {
    for (const TriangulationPartner& partner : partners) {
      if (!partner.may_link_existing) continue;
      for (const FeatureMatch& match : partner.matches) {
        const point3D_t point3D_id = frame.points2D[match.point2D_idx1].point3D_id;
        if (point3D_id == kInvalidPoint3DId) continue;
        const Image& other = reconstruction->GetImage(partner.image_id);
        if (other.points2D[match.point2D_idx2].HasPoint3D()) continue;
        const Point3D& point3D = reconstruction->GetPoint3D(point3D_id);
        if (TrackHasImage(point3D, partner.image_id)) continue;
        if (ObservationError(*reconstruction, partner.image_id, match.point2D_idx2, point3D.xyz) >
            options.max_link_error_px) {
          continue;
        }
        reconstruction->AddObservation(point3D_id, {partner.image_id, match.point2D_idx2});
        ++summary.num_partner_links;
      }
    }
  }

  // 3. New tracks among keypoints that still have no point.
  TrackBuilder builder;
  for (const TriangulationPartner& partner : partners) {
    const Image& other = reconstruction->GetImage(partner.image_id);
    for (const FeatureMatch& match : partner.matches) {
      if (frame.points2D[match.point2D_idx1].HasPoint3D() ||
          other.points2D[match.point2D_idx2].HasPoint3D()) {
        continue;
      }
      builder.AddCorrespondence(frame_id, match.point2D_idx1, partner.image_id, match.point2D_idx2);
    }
  }
  TrackBuilderOptions track_options;
  track_options.trim_inconsistent_tracks = true;
  const std::vector<std::vector<TrackElement>> tracks = builder.Build(track_options);
  summary.num_tracks = tracks.size();
  for (const std::vector<TrackElement>& track : tracks) {
    const std::optional<Eigen::Vector3d> xyz =
        TriangulateTrack(*reconstruction, track, options.triangulation);
    if (!xyz) continue;
    const point3D_t point3D_id = reconstruction->AddPoint3D(*xyz, track);
    Point3D& point3D = reconstruction->GetPoint3D(point3D_id);
    point3D.error = MeanReprojectionError(*reconstruction, point3D);
    if (new_point_ids != nullptr) new_point_ids->push_back(point3D_id);
    ++summary.num_new_points;
  }
  return summary;
}

}  // namespace anchorloc
