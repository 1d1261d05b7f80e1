// Google Benchmark: Lambda Twist P3P solve time (target < 2 us per solve).
// Run: build/test/estimators/estimators_p3p_benchmark (or
// scripts/benchmark_core.sh).
#include <array>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "estimators/similarity_transform.h"
#include "estimators/solvers/p3p.h"

namespace anchorloc {
namespace {

struct Problem {
  std::array<Eigen::Vector3d, 3> bearings;
  std::array<Eigen::Vector3d, 3> points3D;
};

// 1024 random cameras each seeing three points at depth [1, 10] within a 90
// degree field of view (the distribution of the accuracy test).
std::vector<Problem> MakeProblems() {
  std::mt19937_64 rng(2018);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> depth(1.0, 10.0);
  std::uniform_real_distribution<double> slope(-1.0, 1.0);
  std::vector<Problem> problems(1024);
  for (Problem& problem : problems) {
    const Rigid3d world_from_cam(
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized(),
        3.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    for (int i = 0; i < 3; ++i) {
      const double z = depth(rng);
      const Eigen::Vector3d in_cam(z * slope(rng), z * slope(rng), z);
      problem.bearings[i] = in_cam.normalized();
      problem.points3D[i] = world_from_cam * in_cam;
    }
  }
  return problems;
}

void BM_P3P(benchmark::State& state) {
  const std::vector<Problem> problems = MakeProblems();
  std::vector<Rigid3d> solutions;
  solutions.reserve(4);
  size_t index = 0;
  size_t num_solutions = 0;
  for (auto _ : state) {
    const Problem& problem = problems[index++ & 1023];
    num_solutions += P3P(problem.bearings, problem.points3D, &solutions);
    benchmark::DoNotOptimize(solutions.data());
  }
  state.counters["solutions_per_solve"] = static_cast<double>(num_solutions) / state.iterations();
}
BENCHMARK(BM_P3P)->Unit(benchmark::kMicrosecond);

void BM_Umeyama100(benchmark::State& state) {
  std::mt19937_64 rng(1991);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  std::vector<Eigen::Vector3d> src, dst;
  const Sim3d truth(2.0, Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5), Eigen::Vector3d(1, 2, 3));
  for (int i = 0; i < 100; ++i) {
    src.emplace_back(uniform(rng), uniform(rng), uniform(rng));
    dst.push_back(truth * src.back());
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(EstimateSimilarityTransform(src, dst));
  }
}
BENCHMARK(BM_Umeyama100)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace anchorloc

BENCHMARK_MAIN();
