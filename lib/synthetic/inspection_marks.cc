#include "synthetic/inspection_marks.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>

#include "geometry/rigid3.h"
#include "synthetic/random.h"
#include "util/error.h"
#include "util/option_check.h"
#include "util/string.h"

namespace anchorloc {
namespace fs = std::filesystem;

bool InspectionMarkOptions::Check() const {
  CHECK_OPTION_GE(num_labels, 0);
  CHECK_OPTION_GE(views_per_label, 1);
  CHECK_OPTION_GE(border_fraction, 0.0);
  CHECK_OPTION_LT(border_fraction, 0.5);
  CHECK_OPTION_GE(view_border_fraction, 0.0);
  CHECK_OPTION_LT(view_border_fraction, 0.5);
  CHECK_OPTION_GE(min_frame_gap, 1);
  CHECK_OPTION_GT(max_incidence_deg, 0.0);
  CHECK_OPTION_LE(max_incidence_deg, 90.0);
  CHECK_OPTION_GT(max_distance_mm, 0.0);
  return true;
}

namespace {

constexpr size_t kQueryPass = 2;

// The pixel where a frame sees `point` unoccluded on `surface_index`, inside
// the border, at most `max_incidence_deg` off the normal and `max_distance`
// away, or nullopt.
std::optional<Eigen::Vector2d> VisiblePixel(const CombustorScene& combustor, const Camera& camera,
                                            const Rigid3d& cam_from_world,
                                            const Eigen::Vector3d& point,
                                            const Eigen::Vector3d& normal, int surface_index,
                                            double border_fraction, double max_incidence_deg,
                                            double max_distance) {
  const Eigen::Vector3d point_in_cam = cam_from_world * point;
  if (point_in_cam.z() <= 0.0 || point_in_cam.norm() > max_distance) return std::nullopt;
  const Eigen::Vector3d to_eye = (ProjectionCenter(cam_from_world) - point).normalized();
  if (normal.dot(to_eye) < std::cos(max_incidence_deg * M_PI / 180.0)) return std::nullopt;
  const Eigen::Vector2d pixel = camera.ImgFromCam(point_in_cam);
  const double margin_x = border_fraction * camera.width;
  const double margin_y = border_fraction * camera.height;
  if (pixel.x() < margin_x || pixel.y() < margin_y || pixel.x() > camera.width - margin_x ||
      pixel.y() > camera.height - margin_y) {
    return std::nullopt;
  }
  // Beyond the fold of a barrel model a point may land in the image too.
  if (camera.CamRayFromImg(pixel).dot(point_in_cam.normalized()) < 1.0 - 1e-9) return std::nullopt;
  if (!PointVisibleFrom(combustor.scene, ProjectionCenter(cam_from_world), point, surface_index)) {
    return std::nullopt;
  }
  return pixel;
}

}  // namespace

std::vector<InspectionMark> MakeInspectionMarks(const InspectionDataset& dataset,
                                                const InspectionMarkOptions& options) {
  ThrowIfInvalid(options, "InspectionMarkOptions");
  const CombustorScene& combustor = dataset.combustor;
  const std::vector<SyntheticFrame>& query = dataset.passes.at(kQueryPass);
  const Camera& camera = dataset.cameras.at(kQueryPass);
  std::vector<InspectionMark> marks;
  if (query.empty()) return marks;
  constexpr int kMaxTries = 500;
  for (int label = 0; label < options.num_labels; ++label) {
    KeyedRandom random(HashCombine(options.seed, static_cast<uint64_t>(label)));
    for (int attempt = 0; attempt < kMaxTries; ++attempt) {
      const size_t first = random.NextBits() % query.size();
      const Eigen::Vector2d pixel(
          camera.width *
              (options.border_fraction + (1.0 - 2.0 * options.border_fraction) * random.Uniform()),
          camera.height *
              (options.border_fraction + (1.0 - 2.0 * options.border_fraction) * random.Uniform()));
      const Rigid3d& cam_from_world = query[first].cam_from_world;
      const Rigid3d world_from_cam = cam_from_world.Inverse();
      Ray ray;
      ray.origin = ProjectionCenter(cam_from_world);
      ray.direction = (world_from_cam.rotation * camera.CamRayFromImg(pixel)).normalized();
      const std::optional<SurfaceHit> hit = combustor.scene.Intersect(ray);
      if (!hit || hit->surface_index == combustor.probe_tube ||
          hit->surface_index == combustor.probe_tip ||
          -hit->normal.dot(ray.direction) < std::cos(options.max_incidence_deg * M_PI / 180.0) ||
          hit->t > options.max_distance_mm) {
        continue;
      }
      // The reference frame with the most pixels per mm of the spot.
      std::string best_reference;
      double best_score = 0.0;
      for (size_t pass = 0; pass < kQueryPass; ++pass) {
        for (const SyntheticFrame& frame : dataset.passes[pass]) {
          if (!VisiblePixel(combustor, dataset.cameras[pass], frame.cam_from_world, hit->point,
                            hit->normal, hit->surface_index, options.view_border_fraction, 90.0,
                            std::numeric_limits<double>::infinity())) {
            continue;
          }
          const Eigen::Vector3d to_eye = ProjectionCenter(frame.cam_from_world) - hit->point;
          const double score = hit->normal.dot(to_eye.normalized()) / to_eye.norm();
          if (score > best_score) {
            best_score = score;
            best_reference = frame.name;
          }
        }
      }
      if (best_reference.empty()) continue;
      // The other query frames that see it, in a random order, kept apart.
      std::vector<size_t> frames = {first};
      const size_t offset = random.NextBits() % query.size();
      for (size_t step = 0;
           step < query.size() && frames.size() < static_cast<size_t>(options.views_per_label);
           ++step) {
        const size_t k = (offset + step * 7919) % query.size();
        bool apart = true;
        for (const size_t chosen : frames) {
          apart = apart && std::abs(static_cast<long>(k) - static_cast<long>(chosen)) >=
                               options.min_frame_gap;
        }
        if (apart && VisiblePixel(combustor, camera, query[k].cam_from_world, hit->point,
                                  hit->normal, hit->surface_index, options.border_fraction,
                                  options.max_incidence_deg, options.max_distance_mm)) {
          frames.push_back(k);
        }
      }
      for (const size_t k : frames) {
        InspectionMark mark;
        mark.frame = query[k].name;
        mark.pixel = k == first ? pixel : camera.ImgFromCam(query[k].cam_from_world * hit->point);
        mark.label = StrCat("mark_", label < 100 ? "0" : "", label < 10 ? "0" : "", label);
        mark.point = hit->point;
        mark.normal = hit->normal;
        mark.best_reference = best_reference;
        marks.push_back(mark);
      }
      break;
    }
  }
  return marks;
}

void WriteInspectionMarks(const std::vector<InspectionMark>& marks, const fs::path& dir) {
  const fs::path input_path = dir / "marks.txt";
  const fs::path truth_path = dir / "ground_truth" / "marks.txt";
  std::ofstream input(input_path);
  std::ofstream truth(truth_path);
  if (!input) ThrowError(input_path.string(), ": cannot open for writing");
  if (!truth) ThrowError(truth_path.string(), ": cannot open for writing");
  input << "# frame x y label: a spot marked in a frame (pixels, COLMAP convention)\n"
        << std::setprecision(10);
  truth << "# frame x y label X Y Z nx ny nz best_reference: the spot (mm), its surface\n"
        << "# normal and the reference frame that sees it best\n"
        << std::setprecision(10);
  for (const InspectionMark& mark : marks) {
    input << mark.frame << ' ' << mark.pixel.x() << ' ' << mark.pixel.y() << ' ' << mark.label
          << '\n';
    truth << mark.frame << ' ' << mark.pixel.x() << ' ' << mark.pixel.y() << ' ' << mark.label
          << ' ' << mark.point.x() << ' ' << mark.point.y() << ' ' << mark.point.z() << ' '
          << mark.normal.x() << ' ' << mark.normal.y() << ' ' << mark.normal.z() << ' '
          << mark.best_reference << '\n';
  }
  input.close();
  truth.close();
  if (!input) ThrowError(input_path.string(), ": write failed");
  if (!truth) ThrowError(truth_path.string(), ": write failed");
}

}  // namespace anchorloc
