// Timings of the descriptor matchers (run by hand, not by ctest).
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "features/guided_matching.h"
#include "features/matching.h"
#include "features/matching_kernels.h"
#include "features/test_descriptors.h"

namespace anchorloc {
namespace {

// Brute force on two images of 4000 SIFT-like descriptors, 3000 of which
// correspond; the argument is the thread count.
void BM_MatchDescriptors4000(benchmark::State& state) {
  std::mt19937 rng(1);
  const FeatureDescriptors descriptors1 = test::RandomDescriptors(4000, &rng);
  FeatureDescriptors descriptors2 = test::RandomDescriptors(4000, &rng);
  for (int i = 0; i < 3000; ++i) {
    descriptors2.row(i) = test::PerturbDescriptor(descriptors1.row(i), 20, &rng);
  }
  FeatureMatchingOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  size_t num_matches = 0;
  for (auto _ : state) {
    num_matches = MatchDescriptors(descriptors1, descriptors2, options).size();
    benchmark::DoNotOptimize(num_matches);
  }
  state.counters["matches"] = static_cast<double>(num_matches);
  state.SetLabel(std::string("kernels: ") + MatchingKernelsIsa());
}
BENCHMARK(BM_MatchDescriptors4000)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Projection-guided matching of 4000 3D points (each with a descriptor) into
// a 1280 x 720 frame of 4000 keypoints, 3000 of which observe a point; prior
// pose exact, search radius 20 px. Includes building the keypoint grid.
void BM_MatchProjectedPoints4000(benchmark::State& state) {
  std::mt19937 rng(2);
  const Camera camera = Camera::Create(1, CameraModelId::kSimpleRadial, 1000.0, 1280, 720);
  const Rigid3d cam_from_world;
  std::uniform_real_distribution<double> u(0.0, 1280.0);
  std::uniform_real_distribution<double> v(0.0, 720.0);
  std::uniform_real_distribution<double> depth(4.0, 12.0);
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> keypoints;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector2d pixel(u(rng), v(rng));
    points.push_back(depth(rng) * camera.CamFromImg(pixel).homogeneous());
    keypoints.push_back(i < 3000 ? pixel : Eigen::Vector2d(u(rng), v(rng)));
  }
  const FeatureDescriptors point_descriptors = test::RandomDescriptors(4000, &rng);
  FeatureDescriptors descriptors = test::RandomDescriptors(4000, &rng);
  for (int i = 0; i < 3000; ++i) {
    descriptors.row(i) = test::PerturbDescriptor(point_descriptors.row(i), 20, &rng);
  }
  GuidedMatchingOptions options;
  options.search_radius = 20.0;
  size_t num_matches = 0;
  for (auto _ : state) {
    num_matches = MatchProjectedPoints(camera, cam_from_world, points, point_descriptors, keypoints,
                                       descriptors, options)
                      .size();
    benchmark::DoNotOptimize(num_matches);
  }
  state.counters["matches"] = static_cast<double>(num_matches);
}
BENCHMARK(BM_MatchProjectedPoints4000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace anchorloc

BENCHMARK_MAIN();
