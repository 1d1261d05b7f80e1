// Timings of the descriptor matchers (run by hand, not by ctest).
#include <random>

#include <benchmark/benchmark.h>

#include "features/matching.h"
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
}
BENCHMARK(BM_MatchDescriptors4000)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace anchorloc

BENCHMARK_MAIN();
