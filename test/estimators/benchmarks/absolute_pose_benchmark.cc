// Google Benchmark: absolute pose on 1000 correspondences with 50% outliers
// and 1 px noise (target < 5 ms for RANSAC), plus the Ceres refinement.
// Run: build/test/estimators/estimators_absolute_pose_benchmark (or
// scripts/benchmark_core.sh).
#include <benchmark/benchmark.h>

#include "estimators/absolute_pose.h"
#include "estimators/pose_refinement.h"
#include "estimators/pose_test_scene.h"

namespace anchorloc {
namespace {

const test::PoseScene& Scene() {
  static const test::PoseScene scene = test::MakePoseScene(1000, 0.5, 1.0, 20);
  return scene;
}

// LO-RANSAC alone on normalized points, EstimateAbsolutePose's defaults
// (12 px threshold, confidence 0.99999, 100..10000 trials).
void BM_LoRansacPose1000(benchmark::State& state) {
  const test::PoseScene& scene = Scene();
  std::vector<Eigen::Vector2d> normalized;
  for (const auto& pixel : scene.points2D) {
    normalized.push_back(scene.camera.CamFromImg(pixel));
  }
  AbsolutePoseEstimationOptions options;
  RANSACOptions ransac_options = options.ransac_options;
  ransac_options.max_error = scene.camera.CamFromImgThreshold(ransac_options.max_error);
  size_t num_trials = 0, num_inliers = 0;
  for (auto _ : state) {
    LORANSAC<AbsolutePoseEstimator, AbsolutePoseRefinementEstimator> ransac(ransac_options);
    const auto report = ransac.Estimate(normalized, scene.points3D);
    num_trials = report.num_trials;
    num_inliers = report.support.num_inliers;
    benchmark::DoNotOptimize(report.model);
  }
  state.counters["trials"] = num_trials;
  state.counters["inliers"] = num_inliers;
}
BENCHMARK(BM_LoRansacPose1000)->Unit(benchmark::kMillisecond);

// The public entry point: pixel unprojection (SIMPLE_RADIAL) + LO-RANSAC.
void BM_EstimateAbsolutePose1000(benchmark::State& state) {
  const test::PoseScene& scene = Scene();
  const AbsolutePoseEstimationOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        EstimateAbsolutePose(options, scene.camera, scene.points2D, scene.points3D));
  }
}
BENCHMARK(BM_EstimateAbsolutePose1000)->Unit(benchmark::kMillisecond);

// Ceres refinement over the 500 inliers from the RANSAC pose.
void BM_RefineAbsolutePose500(benchmark::State& state) {
  const test::PoseScene& scene = Scene();
  const auto estimate = EstimateAbsolutePose(AbsolutePoseEstimationOptions(), scene.camera,
                                             scene.points2D, scene.points3D);
  if (!estimate) {
    state.SkipWithError("EstimateAbsolutePose failed");
    return;
  }
  const AbsolutePoseRefinementOptions options;
  for (auto _ : state) {
    Rigid3d pose = estimate->cam_from_world;
    benchmark::DoNotOptimize(RefineAbsolutePose(options, estimate->inlier_mask, scene.points2D,
                                                scene.points3D, scene.camera, &pose));
  }
}
BENCHMARK(BM_RefineAbsolutePose500)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace anchorloc

BENCHMARK_MAIN();
