// The analysis against brute force: located peaks agree with (and are never below) a
// dense sampling, exact means agree with fine quadrature, and the quadrature rule is
// exact where Gauss–Legendre must be.
#include "mqrbf/planner/analysis.hpp"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "mqrbf/planner/optimize.hpp"
#include "random_tasks.hpp"
#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::build;
using mqrbf::testing::load_example;

TEST(GaussLegendre, IsExactForPolynomialsUpToDegree2nMinus1) {
  for (int n : {1, 2, 5, 8, 16}) {
    for (int degree = 0; degree <= 2 * n - 1; ++degree) {
      const double integral = integrate_gauss_legendre(-0.5, 2.0, n, [&](double t) { return std::pow(t, degree); });
      const double exact = (std::pow(2.0, degree + 1) - std::pow(-0.5, degree + 1)) / (degree + 1);
      EXPECT_NEAR(integral, exact, 1e-12 * std::max(1.0, std::abs(exact))) << "n " << n << " degree " << degree;
    }
  }
}

class AnalysisOnPuma : public ::testing::TestWithParam<Form> {
 protected:
  Trajectory trajectory() const {
    Task task = load_example("puma560.yaml");
    task.interpolation.form = GetParam();
    return build(task);
  }
};

TEST_P(AnalysisOnPuma, PeaksMatchDenseSamplingAndAreNeverExceededByIt) {
  const Trajectory t = trajectory();
  const Metrics metrics = analyze(t);
  const int samples = 40000;
  for (int j = 0; j < t.joint_count(); ++j) {
    const Peak located[] = {metrics.joints[static_cast<std::size_t>(j)].position,
                            metrics.joints[static_cast<std::size_t>(j)].velocity,
                            metrics.joints[static_cast<std::size_t>(j)].acceleration,
                            metrics.joints[static_cast<std::size_t>(j)].jerk};
    for (int k = 0; k <= 3; ++k) {
      double sampled = 0.0;
      for (int i = 0; i <= samples; ++i) {
        sampled = std::max(sampled, std::abs(t.derivative(j, k, t.duration() * i / samples)));
      }
      // Sampling can only under-estimate a peak; between samples at most by O(Δt²).
      EXPECT_GE(located[k].value, sampled * (1 - 1e-12)) << "joint " << j << " order " << k;
      EXPECT_LE(located[k].value, sampled * (1 + 1e-6)) << "joint " << j << " order " << k;
      EXPECT_NEAR(std::abs(t.derivative(j, k, located[k].time)), located[k].value, 1e-9 * located[k].value);
    }
  }
}

// A search refines only the extrema that may be among the few it constrains, and stops
// Newton on a bound of the local quadratic's error (AnalysisOptions::refine_largest,
// peak_tolerance). Against the same grid refined in full, to the verdict's 1e-13 s,
// over random tasks of every kernel, form and end condition: the largest three of
// every order are the same extrema, to 1e-7 of the joint's peak (the sums' own
// rounding reaches 1e-9 of it where large weights cancel) and, where they are more
// than rounding, 1e-6 of T.
TEST(Analysis, SearchFindsTheLargestExtremaAsFullRefinementDoes) {
  AnalysisOptions full = kSearchAnalysis;
  full.refine_largest = 0;
  full.peak_tolerance = 0.0;
  int compared = 0;
  for (int index = 0; index < 120; ++index) {
    const Task task = testing::random_task(5, index);
    const Result<Candidate> start = feasible_start(task);
    if (!start) continue;
    const Result<Trajectory> built = interpolate(interpolation_problem(task, start->intervals, start->sigma));
    if (!built) continue;
    const double T = built->duration();
    for (int j = 0; j < built->joint_count(); ++j) {
      const JointExtrema searched = joint_extrema(*built, j, kSearchAnalysis);
      const JointExtrema refined = joint_extrema(*built, j, full);
      for (int k = 1; k <= 3; ++k) {
        std::vector<Extremum> largest = searched.of_order[k];
        std::sort(largest.begin(), largest.end(),
                  [](const Extremum& a, const Extremum& b) { return std::abs(a.value) > std::abs(b.value); });
        largest.resize(std::min<std::size_t>(largest.size(), 3));
        const std::vector<Extremum>& all = refined.of_order[k];
        ASSERT_EQ(searched.of_order[k].size(), all.size()) << task.source << " joint " << j << " order " << k;
        double peak = 0.0;
        for (const Extremum& e : all) peak = std::max(peak, std::abs(e.value));
        for (const Extremum& e : largest) {
          const auto same = std::min_element(all.begin(), all.end(), [&](const Extremum& a, const Extremum& b) {
            return std::abs(a.time - e.time) < std::abs(b.time - e.time);
          });
          // (Where a value is rounding noise, at an end at rest, so is its time.)
          if (std::abs(same->value) > 1e-6 * peak) {
            EXPECT_NEAR(e.time, same->time, 1e-6 * T) << task.source << " joint " << j << " order " << k;
          }
          EXPECT_NEAR(e.value, same->value, 1e-7 * peak) << task.source << " joint " << j << " order " << k;
        }
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 500);
}

// The grid follows σ, not only the intervals: with σ a thousandth of the intervals (a
// task's own bounds allow it), a grid of 200 points per interval would straddle the
// kernels' features; every peak must still match a dense sampling.
TEST(Analysis, PeaksMatchDenseSamplingWhenSigmaIsFarBelowTheIntervals) {
  Task task = load_example("puma560.yaml");
  const std::vector<double> intervals = {20.0, 30.0, 25.0};
  const std::vector<double> sigma(6, 0.02);
  const Result<Trajectory> built = interpolate(interpolation_problem(task, intervals, sigma));
  ASSERT_TRUE(built) << built.error().message;
  const Trajectory& t = *built;
  const Metrics metrics = analyze(t);
  const int samples = 400000;  // 100 per σ
  for (int j = 0; j < t.joint_count(); ++j) {
    for (int k = 1; k <= 3; ++k) {
      double sampled = 0.0;
      for (int i = 0; i <= samples; ++i) {
        sampled = std::max(sampled, std::abs(t.derivative(j, k, t.duration() * i / samples)));
      }
      const double located = metrics.joints[static_cast<std::size_t>(j)].peak_of_order(k).value;
      EXPECT_GE(located, sampled * (1 - 1e-9)) << "joint " << j << " order " << k;
      EXPECT_LE(located, sampled * (1 + 1e-4)) << "joint " << j << " order " << k;
    }
  }
}

TEST_P(AnalysisOnPuma, ExtremaAreRootsOfTheNextDerivative) {
  const Trajectory t = trajectory();
  for (int j = 0; j < t.joint_count(); ++j) {
    const JointExtrema all = joint_extrema(t, j);
    for (int k = 0; k <= 3; ++k) {
      const std::vector<Extremum>& found = all.of_order[k];
      ASSERT_GE(found.size(), 2u);
      EXPECT_EQ(found.front().time, 0.0);
      EXPECT_EQ(found.back().time, t.duration());
      for (std::size_t i = 1; i + 1 < found.size(); ++i) {
        EXPECT_LT(found[i - 1].time, found[i].time);
        const double scale = std::max(1.0, std::abs(t.derivative(j, k + 2, found[i].time)));
        EXPECT_NEAR(t.derivative(j, k + 1, found[i].time), 0.0, 1e-8 * scale) << "joint " << j << " order " << k;
      }
    }
  }
}

TEST_P(AnalysisOnPuma, MeansAndJerkIndexAgreeWithFineQuadrature) {
  const Trajectory t = trajectory();
  const Metrics metrics = analyze(t);
  const double duration = t.duration();
  double jerk_index = 0.0;
  for (int j = 0; j < t.joint_count(); ++j) {
    const JointMetrics& m = metrics.joints[static_cast<std::size_t>(j)];
    // Midpoint rule on a fine grid: an independent (slow) estimate of each integral.
    const int cells = 200000;
    double integral[4] = {};
    for (int i = 0; i < cells; ++i) {
      const double time = duration * (i + 0.5) / cells;
      for (int k = 1; k <= 3; ++k) integral[k] += std::abs(t.derivative(j, k, time));
      integral[0] += std::pow(t.derivative(j, 3, time), 2);
    }
    for (double& value : integral) value *= 1.0 / cells;  // (1/T)∫ = mean over the cells
    EXPECT_NEAR(m.velocity_mean, integral[1], 1e-6 * integral[1]);
    EXPECT_NEAR(m.acceleration_mean, integral[2], 1e-6 * integral[2]);
    EXPECT_NEAR(m.jerk_mean, integral[3], 1e-5 * integral[3]);
    EXPECT_NEAR(m.jerk_rms, std::sqrt(integral[0]), 1e-6 * std::sqrt(integral[0]));
    jerk_index += std::sqrt(integral[0]);
  }
  EXPECT_NEAR(metrics.jerk_index, jerk_index, 1e-6 * jerk_index);
}

TEST_P(AnalysisOnPuma, QuadratureHasConverged) {
  const Trajectory t = trajectory();
  AnalysisOptions fine;
  fine.quadrature_pieces = 64;
  fine.samples_per_interval = 1000;
  EXPECT_NEAR(analyze(t).jerk_index, analyze(t, fine).jerk_index, 1e-10 * analyze(t, fine).jerk_index);
}

INSTANTIATE_TEST_SUITE_P(BothForms, AnalysisOnPuma, ::testing::Values(Form::hermite, Form::paper));

}  // namespace
}  // namespace mqrbf::planner
