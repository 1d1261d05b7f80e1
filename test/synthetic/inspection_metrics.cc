// The difficulty figures of a synthesize_inspection dataset (docs/benchmark.md),
// from stock colmap outputs only:
//   reference: share of db1 + db2 frames in DATA/reference and their camera
//     centre errors against the truth (the model is already aligned; none here);
//   tracking: consecutive query frames with >= 50 verified matches (database.db);
//   --registered_path: a model from colmap image_registrator: query frames
//     unregistered or more than 5 mm from their truth;
//   --query_models_path: colmap mapper output on the query alone (sparse/N):
//     the share of query frames in the largest model;
//   --check_matches 1: every verified pair's inlier matches against the true
//     geometry (the scene is rebuilt from scene.txt, each keypoint of image 1
//     ray-cast to its surface point and projected into image 2): pairs where
//     most inliers are wrong (repeated parts matched to their copies).
// Usage: inspection_metrics --data_dir DATA [--registered_path MODEL]
//                           [--query_models_path SPARSE]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "scene/database.h"
#include "scene/reconstruction_io.h"
#include "synthetic/inspection_dataset.h"
#include "synthetic/inspection_parameters.h"

namespace anchorloc {
namespace {

namespace fs = std::filesystem;

constexpr double kWrongMm = 5.0;
constexpr size_t kMinTrackMatches = 50;

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0;
}

double Median(std::vector<double> values) {
  if (values.empty()) return -1.0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

double Percent(size_t part, size_t whole) { return whole > 0 ? 100.0 * part / whole : 0.0; }

// Position errors (mm) of the model's images whose names start with one of
// the prefixes; *num_frames counts the truth's frames with those prefixes.
std::vector<double> PositionErrors(const Reconstruction& truth, const Reconstruction& model,
                                   const std::vector<std::string>& prefixes, size_t* num_frames) {
  auto selected = [&](const std::string& name) {
    for (const std::string& prefix : prefixes) {
      if (StartsWith(name, prefix)) return true;
    }
    return false;
  };
  *num_frames = 0;
  for (const image_t image_id : truth.ImageIds()) {
    if (selected(truth.GetImage(image_id).name)) ++*num_frames;
  }
  std::vector<double> errors;
  for (const image_t image_id : model.ImageIds()) {
    const Image& image = model.GetImage(image_id);
    if (!selected(image.name)) continue;
    const Image* true_image = truth.FindImageWithName(image.name);
    if (true_image == nullptr) continue;
    errors.push_back(
        (ProjectionCenter(image.cam_from_world) - ProjectionCenter(true_image->cam_from_world))
            .norm());
  }
  return errors;
}

bool list_errors = false;  // --list_errors 1: print every frame's error

constexpr double kMatchTolerancePx = 4.0;

// Kind of a pair for the false-match census.
std::string PairKind(const std::string& name1, const std::string& name2) {
  const std::string pass1 = name1.substr(0, name1.find('/'));
  const std::string pass2 = name2.substr(0, name2.find('/'));
  const bool query1 = pass1 == "query", query2 = pass2 == "query";
  if (query1 && query2) return "query-query";
  if (query1 || query2) return "query-reference";
  return pass1 == pass2 ? "within " + pass1 : "db1-db2";
}

void CheckMatches(const fs::path& data_dir, const Reconstruction& truth) {
  const InspectionDatasetOptions options = ReadSceneFile(data_dir / "scene.txt");
  const InspectionDataset dataset = MakeInspectionDataset(options);
  const SyntheticScene& scene = dataset.combustor.scene;
  const Database database(data_dir / "database.db");
  std::map<image_t, const Image*> true_images;  // by database image id
  for (const DatabaseImage& image : database.ReadAllImages()) {
    if (const Image* true_image = truth.FindImageWithName(image.name)) {
      true_images[image.image_id] = true_image;
    }
  }
  struct Census {
    size_t pairs = 0, false_pairs = 0, inliers = 0, wrong_inliers = 0;
  };
  std::map<std::string, Census> census;
  std::map<int, Census> by_gap;  // within a pass, by frame gap
  std::map<image_t, FeatureKeypoints> keypoints;
  auto keypoints_of = [&](image_t image_id) -> const FeatureKeypoints& {
    auto it = keypoints.find(image_id);
    if (it == keypoints.end())
      it = keypoints.emplace(image_id, database.ReadKeypoints(image_id)).first;
    return it->second;
  };
  for (const ImagePairCount& pair : database.ReadVerifiedImagePairs()) {
    const auto it1 = true_images.find(pair.image_id1), it2 = true_images.find(pair.image_id2);
    if (it1 == true_images.end() || it2 == true_images.end()) continue;
    const Image& image1 = *it1->second;
    const Image& image2 = *it2->second;
    const Camera& camera1 = truth.GetCamera(image1.camera_id);
    const Camera& camera2 = truth.GetCamera(image2.camera_id);
    const TwoViewGeometry geometry = database.ReadTwoViewGeometry(pair.image_id1, pair.image_id2);
    const FeatureKeypoints& points1 = keypoints_of(pair.image_id1);
    const FeatureKeypoints& points2 = keypoints_of(pair.image_id2);
    const Rigid3d world_from_cam1 = image1.cam_from_world.Inverse();
    size_t wrong = 0;
    for (int m = 0; m < geometry.inlier_matches.rows(); ++m) {
      const Eigen::Vector2d x1 = points1.xy.row(geometry.inlier_matches(m, 0)).cast<double>();
      const Eigen::Vector2d x2 = points2.xy.row(geometry.inlier_matches(m, 1)).cast<double>();
      Ray ray;
      ray.origin = world_from_cam1.translation;
      ray.direction = world_from_cam1.rotation * camera1.CamRayFromImg(x1);
      const std::optional<SurfaceHit> hit = scene.Intersect(ray);
      bool right = false;
      if (hit) {
        const Eigen::Vector3d in_cam2 = image2.cam_from_world * hit->point;
        right = in_cam2.z() > 0.0 && (camera2.ImgFromCam(in_cam2) - x2).norm() < kMatchTolerancePx;
      }
      if (!right) ++wrong;
    }
    const size_t num_inliers = geometry.inlier_matches.rows();
    const bool false_pair = 2 * wrong > num_inliers;
    for (Census* c : {&census[PairKind(image1.name, image2.name)], &census["all"]}) {
      ++c->pairs;
      c->inliers += num_inliers;
      c->wrong_inliers += wrong;
      if (false_pair) ++c->false_pairs;
    }
    if (PairKind(image1.name, image2.name).rfind("within", 0) == 0 ||
        PairKind(image1.name, image2.name) == "query-query") {
      const int gap = std::abs(std::stoi(image1.name.substr(image1.name.find('/') + 1)) -
                               std::stoi(image2.name.substr(image2.name.find('/') + 1)));
      Census& c = by_gap[(gap - 1) / 5 * 5 + 1];
      ++c.pairs;
      c.inliers += num_inliers;
      c.wrong_inliers += wrong;
      if (false_pair) ++c.false_pairs;
    }
  }
  for (const auto& [kind, c] : census) {
    std::printf(
        "matches %-16s verified pairs %6zu, mostly wrong %5zu (%.1f %%), wrong inliers %.1f %%\n",
        kind.c_str(), c.pairs, c.false_pairs, Percent(c.false_pairs, c.pairs),
        Percent(c.wrong_inliers, c.inliers));
  }
  for (const auto& [gap, c] : by_gap) {
    std::printf(
        "matches within a pass, frame gap %2d-%2d: pairs %6zu, mostly wrong %5zu (%.1f %%)\n", gap,
        gap + 4, c.pairs, c.false_pairs, Percent(c.false_pairs, c.pairs));
  }
}

void ListErrors(const Reconstruction& truth, const Reconstruction& model) {
  if (!list_errors) return;
  std::vector<std::pair<std::string, double>> rows;
  for (const image_t image_id : model.ImageIds()) {
    const Image& image = model.GetImage(image_id);
    const Image* true_image = truth.FindImageWithName(image.name);
    if (true_image == nullptr) continue;
    rows.emplace_back(image.name, (ProjectionCenter(image.cam_from_world) -
                                   ProjectionCenter(true_image->cam_from_world))
                                      .norm());
  }
  std::sort(rows.begin(), rows.end());
  for (const auto& [name, error] : rows) std::printf("    %s %.3f\n", name.c_str(), error);
}

void ReportReference(const fs::path& data_dir, const Reconstruction& truth) {
  const fs::path path = data_dir / "reference";
  if (!fs::is_directory(path)) {
    std::printf("reference: %s missing\n", path.string().c_str());
    return;
  }
  const Reconstruction reference = ReadReconstruction(path);
  size_t num_frames = 0;
  std::vector<double> errors = PositionErrors(truth, reference, {"db1/", "db2/"}, &num_frames);
  std::sort(errors.begin(), errors.end());
  double sum = 0.0;
  for (const double e : errors) sum += e;
  std::printf("reference_registered %zu / %zu = %.1f %%\n", errors.size(), num_frames,
              Percent(errors.size(), num_frames));
  if (!errors.empty()) {
    std::printf("reference_error_mm median %.3f mean %.3f p90 %.3f max %.3f\n", Median(errors),
                sum / errors.size(), errors[errors.size() * 9 / 10], errors.back());
  }
  for (const std::string pass : {"db1/", "db2/"}) {
    size_t num_pass_frames = 0;
    const std::vector<double> pass_errors =
        PositionErrors(truth, reference, {pass}, &num_pass_frames);
    std::printf("  %s registered %zu / %zu, median error %.3f mm\n", pass.c_str(),
                pass_errors.size(), num_pass_frames, Median(pass_errors));
  }
  std::printf("reference_points3D %zu\n", reference.NumPoints3D());
  ListErrors(truth, reference);
}

void ReportTracking(const fs::path& data_dir, const Reconstruction& truth) {
  const fs::path path = data_dir / "database.db";
  if (!fs::exists(path)) return;
  const Database database(path);
  std::vector<std::string> names;
  for (const image_t image_id : truth.ImageIds()) {
    const std::string& name = truth.GetImage(image_id).name;
    if (StartsWith(name, "query/")) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  size_t num_pairs = 0, num_tracked = 0, least = static_cast<size_t>(-1);
  std::vector<double> counts;
  for (size_t k = 0; k + 1 < names.size(); ++k) {
    const auto a = database.ReadImageWithName(names[k]);
    const auto b = database.ReadImageWithName(names[k + 1]);
    ++num_pairs;
    const size_t inliers = a && b ? database.NumInlierMatches(a->image_id, b->image_id) : 0;
    counts.push_back(static_cast<double>(inliers));
    least = std::min(least, inliers);
    if (inliers >= kMinTrackMatches) ++num_tracked;
  }
  std::printf(
      "query_consecutive_pairs_with_%zu_verified %zu / %zu = %.1f %% (median %.0f, least %zu)\n",
      kMinTrackMatches, num_tracked, num_pairs, Percent(num_tracked, num_pairs), Median(counts),
      num_pairs > 0 ? least : 0);
}

void ReportRegistered(const fs::path& path, const Reconstruction& truth) {
  const Reconstruction model = ReadReconstruction(path);
  size_t num_frames = 0;
  const std::vector<double> errors = PositionErrors(truth, model, {"query/"}, &num_frames);
  const size_t num_right =
      std::count_if(errors.begin(), errors.end(), [](double e) { return e <= kWrongMm; });
  const size_t num_failed = num_frames - num_right;
  std::printf("query_single_image registered %zu, within %.0f mm %zu, median error %.3f mm\n",
              errors.size(), kWrongMm, num_right, Median(errors));
  ListErrors(truth, model);
  std::printf("query_single_image_unregistered_or_wrong %zu / %zu = %.1f %%\n", num_failed,
              num_frames, Percent(num_failed, num_frames));
}

void ReportQueryModels(const fs::path& path, const Reconstruction& truth) {
  size_t num_query = 0;
  for (const image_t image_id : truth.ImageIds()) {
    if (StartsWith(truth.GetImage(image_id).name, "query/")) ++num_query;
  }
  size_t largest = 0, num_models = 0;
  std::vector<size_t> sizes;
  for (const auto& entry : fs::directory_iterator(path)) {
    if (!fs::exists(entry.path() / "images.bin") && !fs::exists(entry.path() / "images.txt")) {
      continue;
    }
    ++num_models;
    const Reconstruction model = ReadReconstruction(entry.path());
    size_t count = 0;
    for (const image_t image_id : model.ImageIds()) {
      if (StartsWith(model.GetImage(image_id).name, "query/")) ++count;
    }
    sizes.push_back(count);
    largest = std::max(largest, count);
  }
  std::sort(sizes.rbegin(), sizes.rend());
  std::string list;
  for (const size_t size : sizes) list += " " + std::to_string(size);
  std::printf("query_mapper_models %zu (sizes%s)\n", num_models, list.c_str());
  std::printf("query_mapper_largest_model %zu / %zu = %.1f %%\n", largest, num_query,
              Percent(largest, num_query));
}

}  // namespace
}  // namespace anchorloc

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  fs::path data_dir, registered_path, query_models_path;
  bool check_matches = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--data_dir") {
      data_dir = argv[i + 1];
    } else if (flag == "--registered_path") {
      registered_path = argv[i + 1];
    } else if (flag == "--check_matches") {
      check_matches = std::string(argv[i + 1]) == "1";
    } else if (flag == "--list_errors") {
      anchorloc::list_errors = std::string(argv[i + 1]) == "1";
    } else if (flag == "--query_models_path") {
      query_models_path = argv[i + 1];
    } else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return EXIT_FAILURE;
    }
  }
  if (data_dir.empty()) {
    std::fprintf(stderr,
                 "usage: inspection_metrics --data_dir DATA [--registered_path MODEL] "
                 "[--query_models_path SPARSE]\n");
    return EXIT_FAILURE;
  }
  try {
    const anchorloc::Reconstruction truth =
        anchorloc::ReadReconstructionText(data_dir / "ground_truth");
    anchorloc::ReportReference(data_dir, truth);
    anchorloc::ReportTracking(data_dir, truth);
    if (!registered_path.empty()) anchorloc::ReportRegistered(registered_path, truth);
    if (!query_models_path.empty()) anchorloc::ReportQueryModels(query_models_path, truth);
    if (check_matches) anchorloc::CheckMatches(data_dir, truth);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "inspection_metrics: %s\n", error.what());
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
