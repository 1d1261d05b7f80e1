#include "estimators/ransac.h"

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <Eigen/Dense>

namespace anchorloc {
namespace {

// A line y = m[0] x + m[1] through two samples.
struct LineEstimator {
  static const int kMinNumSamples = 2;
  using X_t = double;
  using Y_t = double;
  using M_t = Eigen::Vector2d;
  static void Estimate(const std::vector<X_t>& X, const std::vector<Y_t>& Y,
                       std::vector<M_t>* models) {
    models->clear();
    if (X[0] == X[1]) return;
    const double slope = (Y[1] - Y[0]) / (X[1] - X[0]);
    models->emplace_back(slope, Y[0] - slope * X[0]);
  }
  static void Residuals(const std::vector<X_t>& X, const std::vector<Y_t>& Y, const M_t& model,
                        std::vector<double>* residuals) {
    residuals->resize(X.size());
    for (size_t i = 0; i < X.size(); ++i) {
      const double r = Y[i] - (model[0] * X[i] + model[1]);
      (*residuals)[i] = r * r;
    }
  }
};

// Least-squares line through all given pairs (the local estimator).
struct LeastSquaresLineEstimator : LineEstimator {
  static void Estimate(const std::vector<X_t>& X, const std::vector<Y_t>& Y,
                       std::vector<M_t>* models) {
    Eigen::MatrixXd A(X.size(), 2);
    Eigen::VectorXd b(X.size());
    for (size_t i = 0; i < X.size(); ++i) {
      A.row(i) << X[i], 1.0;
      b[i] = Y[i];
    }
    models->assign(1, A.colPivHouseholderQr().solve(b));
  }
};

// A local estimator with Refine: RANSAC must prefer it over Estimate.
struct RefiningLineEstimator : LeastSquaresLineEstimator {
  static inline int num_refine_calls = 0;
  static inline int num_estimate_calls = 0;
  static void Estimate(const std::vector<X_t>& X, const std::vector<Y_t>& Y,
                       std::vector<M_t>* models) {
    ++num_estimate_calls;
    LeastSquaresLineEstimator::Estimate(X, Y, models);
  }
  static bool Refine(const std::vector<X_t>& X, const std::vector<Y_t>& Y, M_t* model) {
    ++num_refine_calls;
    std::vector<M_t> models;
    LeastSquaresLineEstimator::Estimate(X, Y, &models);
    *model = models[0];
    return true;
  }
};

// Pairs on y = 2x + 1; the last num_outliers are moved off the line by at
// least 1 (noise-free inliers unless inlier_noise > 0).
void MakeLineData(size_t num_inliers, size_t num_outliers, double inlier_noise,
                  std::vector<double>* X, std::vector<double>* Y) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (size_t i = 0; i < num_inliers + num_outliers; ++i) {
    const double x = uniform(rng);
    double y = 2.0 * x + 1.0;
    if (i < num_inliers) {
      y += inlier_noise * noise(rng);
    } else {
      const double offset = uniform(rng);
      y += offset + (offset < 0 ? -1.0 : 1.0);
    }
    X->push_back(x);
    Y->push_back(y);
  }
}

RANSACOptions ValidOptions() {
  RANSACOptions options;
  options.max_error = 1e-6;
  return options;
}

TEST(RANSACOptions, CheckAcceptsValidValues) {
  EXPECT_TRUE(ValidOptions().Check());
  RANSACOptions options = ValidOptions();
  options.min_inlier_ratio = 0.0;
  options.confidence = 1.0;
  options.random_seed = -1;
  options.min_num_trials = options.max_num_trials = 7;
  EXPECT_TRUE(options.Check());
}

TEST(RANSACOptions, CheckRejectsBadValues) {
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const double kInf = std::numeric_limits<double>::infinity();
  // The default max_error (0) must be set by the caller.
  EXPECT_FALSE(RANSACOptions().Check());
  std::vector<RANSACOptions> bad(14, ValidOptions());
  bad[0].max_error = -1.0;
  bad[1].max_error = kNaN;
  bad[2].max_error = kInf;
  bad[3].min_inlier_ratio = -0.1;
  bad[4].min_inlier_ratio = 1.1;
  bad[5].min_inlier_ratio = kNaN;
  bad[6].confidence = 0.0;
  bad[7].confidence = 1.5;
  bad[8].confidence = kNaN;
  bad[9].dyn_num_trials_multiplier = 0.0;
  bad[10].dyn_num_trials_multiplier = kNaN;
  bad[11].min_num_trials = 10;
  bad[11].max_num_trials = 9;
  bad[12].max_num_trials = 0;
  bad[13].random_seed = -2;
  for (size_t i = 0; i < bad.size(); ++i) {
    EXPECT_FALSE(bad[i].Check()) << "case " << i;
    EXPECT_THROW((RANSAC<LineEstimator>(bad[i])), Error) << "case " << i;
  }
}

TEST(ComputeRansacNumTrials, MatchesClosedForm) {
  // log(0.01) / log(1 - 0.5^2) = 16.008 -> 17.
  EXPECT_EQ(ComputeRansacNumTrials(50, 100, 2, 0.99, 1.0), 17u);
  // Times 3: 48.02 -> 49.
  EXPECT_EQ(ComputeRansacNumTrials(50, 100, 2, 0.99, 3.0), 49u);
  EXPECT_EQ(ComputeRansacNumTrials(100, 100, 3, 0.99, 3.0), 1u);
  EXPECT_EQ(ComputeRansacNumTrials(0, 100, 3, 0.99, 3.0), std::numeric_limits<size_t>::max());
  EXPECT_EQ(ComputeRansacNumTrials(50, 100, 3, 1.0, 3.0), std::numeric_limits<size_t>::max());
}

TEST(RandomSampler, DrawsDistinctIndicesUniformly) {
  RandomSampler sampler(2, 7);
  sampler.Initialize(5);
  EXPECT_EQ(sampler.MaxNumSamples(), 10u);
  std::map<std::pair<size_t, size_t>, int> counts;
  std::vector<size_t> indices;
  constexpr int kNumDraws = 100000;
  for (int i = 0; i < kNumDraws; ++i) {
    sampler.Sample(&indices);
    ASSERT_EQ(indices.size(), 2u);
    ASSERT_NE(indices[0], indices[1]);
    ASSERT_LT(std::max(indices[0], indices[1]), 5u);
    ++counts[{std::min(indices[0], indices[1]), std::max(indices[0], indices[1])}];
  }
  ASSERT_EQ(counts.size(), 10u);
  // Each subset has probability 0.1: expected 10000 draws, standard
  // deviation ~95; allow 5 sigma.
  for (const auto& [subset, count] : counts) {
    EXPECT_NEAR(count, kNumDraws / 10, 475) << subset.first << subset.second;
  }
}

TEST(RandomSampler, SameSeedSameSequence) {
  RandomSampler a(3, 123), b(3, 123), c(3, 124);
  a.Initialize(1000);
  b.Initialize(1000);
  c.Initialize(1000);
  std::vector<size_t> ia, ib, ic;
  bool any_differs = false;
  for (int i = 0; i < 100; ++i) {
    a.Sample(&ia);
    b.Sample(&ib);
    c.Sample(&ic);
    EXPECT_EQ(ia, ib);
    any_differs |= ia != ic;
  }
  EXPECT_TRUE(any_differs);
}

TEST(RANSAC, HalfOutliersGiveExactInlierSet) {
  std::vector<double> X, Y;
  MakeLineData(100, 100, 0.0, &X, &Y);
  RANSACOptions options = ValidOptions();
  RANSAC<LineEstimator> ransac(options);
  const auto report = ransac.Estimate(X, Y);
  ASSERT_TRUE(report.success);
  EXPECT_EQ(report.support.num_inliers, 100u);
  ASSERT_EQ(report.inlier_mask.size(), 200u);
  for (size_t i = 0; i < 200; ++i) {
    EXPECT_EQ(report.inlier_mask[i] != 0, i < 100) << i;
  }
  EXPECT_NEAR(report.model[0], 2.0, 1e-12);
  EXPECT_NEAR(report.model[1], 1.0, 1e-12);
  // Adaptive stop: once the 50% model is found, 49 trials suffice at 0.99.
  EXPECT_EQ(report.num_trials, ComputeRansacNumTrials(100, 200, 2, 0.99, 3.0));
  EXPECT_EQ(report.num_local_optimizations, 0u);
}

TEST(RANSAC, FixedSeedIsRepeatable) {
  std::vector<double> X, Y;
  MakeLineData(60, 140, 0.01, &X, &Y);
  RANSACOptions options = ValidOptions();
  options.max_error = 0.03;
  options.random_seed = 99;
  const auto report1 = RANSAC<LineEstimator>(options).Estimate(X, Y);
  const auto report2 = RANSAC<LineEstimator>(options).Estimate(X, Y);
  ASSERT_TRUE(report1.success);
  EXPECT_EQ(report1.num_trials, report2.num_trials);
  EXPECT_EQ(report1.inlier_mask, report2.inlier_mask);
  EXPECT_EQ(report1.model, report2.model);
}

TEST(RANSAC, TrialBoundsAreRespected) {
  std::vector<double> X, Y;
  MakeLineData(100, 100, 0.0, &X, &Y);
  RANSACOptions options = ValidOptions();
  options.min_num_trials = 500;
  EXPECT_EQ(RANSAC<LineEstimator>(options).Estimate(X, Y).num_trials, 500u);
  options.min_num_trials = 0;
  options.max_num_trials = 5;
  EXPECT_EQ(RANSAC<LineEstimator>(options).Estimate(X, Y).num_trials, 5u);
  // min_inlier_ratio bounds the trials: 1 - 0.9^2 = 0.19 -> 9 trials.
  options.max_num_trials = 1000;
  options.min_inlier_ratio = 0.9;
  options.max_error = 1e-12;  // Forces the loop to run to its bound.
  std::vector<double> X_noisy, Y_noisy;
  MakeLineData(200, 0, 1.0, &X_noisy, &Y_noisy);
  EXPECT_EQ(RANSAC<LineEstimator>(options).Estimate(X_noisy, Y_noisy).num_trials,
            ComputeRansacNumTrials(90000, 100000, 2, 0.99, 3.0));
}

TEST(RANSAC, FailsWithoutEnoughDataOrModels) {
  const RANSACOptions options = ValidOptions();
  const auto too_few = RANSAC<LineEstimator>(options).Estimate({1.0}, {2.0});
  EXPECT_FALSE(too_few.success);
  EXPECT_EQ(too_few.num_trials, 0u);
  // Identical X values: the estimator never returns a model.
  const std::vector<double> X(10, 3.0), Y(10, 1.0);
  const auto degenerate = RANSAC<LineEstimator>(options).Estimate(X, Y);
  EXPECT_FALSE(degenerate.success);
  EXPECT_TRUE(degenerate.inlier_mask.empty());
}

TEST(LORANSAC, LocalOptimizationImprovesNoisyFit) {
  std::vector<double> X, Y;
  MakeLineData(300, 300, 0.02, &X, &Y);
  RANSACOptions options = ValidOptions();
  options.max_error = 0.08;  // 4 sigma.
  options.random_seed = 5;
  const auto plain = RANSAC<LineEstimator>(options).Estimate(X, Y);
  const auto local = LORANSAC<LineEstimator, LeastSquaresLineEstimator>(options).Estimate(X, Y);
  ASSERT_TRUE(plain.success);
  ASSERT_TRUE(local.success);
  EXPECT_GE(local.num_local_optimizations, 1u);
  EXPECT_GE(local.support.num_inliers, plain.support.num_inliers);
  // A least-squares line through ~300 points with sigma 0.02 over x in
  // [-10, 10]: slope error ~2e-4, so 2e-3 is a 10-sigma bound.
  EXPECT_NEAR(local.model[0], 2.0, 2e-3);
  EXPECT_NEAR(local.model[1], 1.0, 1e-2);
  size_t num_true_inliers_found = 0;
  for (size_t i = 0; i < 300; ++i) num_true_inliers_found += local.inlier_mask[i];
  EXPECT_GE(num_true_inliers_found, 299u);
}

TEST(LORANSAC, UsesRefineWhenTheLocalEstimatorHasIt) {
  std::vector<double> X, Y;
  MakeLineData(100, 100, 0.02, &X, &Y);
  RANSACOptions options = ValidOptions();
  options.max_error = 0.08;
  RefiningLineEstimator::num_refine_calls = 0;
  RefiningLineEstimator::num_estimate_calls = 0;
  const auto report = LORANSAC<LineEstimator, RefiningLineEstimator>(options).Estimate(X, Y);
  ASSERT_TRUE(report.success);
  EXPECT_GE(RefiningLineEstimator::num_refine_calls, 1);
  EXPECT_EQ(RefiningLineEstimator::num_estimate_calls, 0);
}

TEST(RANSAC, MEstimatorSupportFindsTheLine) {
  std::vector<double> X, Y;
  MakeLineData(100, 100, 0.0, &X, &Y);
  const auto report =
      RANSAC<LineEstimator, MEstimatorSupportMeasurer>(ValidOptions()).Estimate(X, Y);
  ASSERT_TRUE(report.success);
  EXPECT_EQ(report.support.num_inliers, 100u);
  EXPECT_NEAR(report.model[0], 2.0, 1e-12);
}

}  // namespace
}  // namespace anchorloc
