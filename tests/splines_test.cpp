// The spline baselines: an analytic case (the quintic rest-to-rest polynomial), the
// defining conditions on the PUMA task, and the analysis of a spline whose jerk jumps.
#include "mqrbf/planner/splines.hpp"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/comparison.hpp"
#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::load_example;

TEST(Splines, QuinticRestToRestIsTheMinimumJerkPolynomial) {
  Task task;
  task.joints = {"a"};
  task.waypoints = Eigen::MatrixXd(2, 1);
  task.waypoints << 10.0, 70.0;
  task.boundary.start = {0.0, 0.0, std::nullopt};
  task.boundary.end = {0.0, 0.0, std::nullopt};
  const Result<SplineTrajectory> spline = interpolate_spline(SplineKind::quintic, task, {2.0});
  ASSERT_TRUE(spline.ok()) << spline.error().message;
  for (double t : {0.0, 0.3, 1.0, 1.7, 2.0}) {
    const double s = t / 2.0;
    EXPECT_NEAR(spline->derivative(0, 0, t), 10.0 + 60.0 * (10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5)),
                1e-9);
  }
  EXPECT_EQ(spline->breakpoints().size(), 2u);  // no extra knots needed
}

class SplineConditions : public ::testing::TestWithParam<SplineKind> {};

TEST_P(SplineConditions, InterpolatesMeetsBoundaryConditionsAndIsSmoothAtBreakpoints) {
  Task task = load_example("puma560.yaml");
  // Each joint its own moving start (compare's baselines start where the RBF plan does).
  task.boundary.start = {std::vector<double>{20.0, -15.0, 10.0, 0.0, -25.0, 5.0},
                         std::vector<double>{10.0, -8.0, 0.0, 15.0, -5.0, 3.0}, 0.0};
  const Result<SplineTrajectory> spline = interpolate_spline(GetParam(), task, task.intervals);
  ASSERT_TRUE(spline.ok()) << spline.error().message;
  const int degree = static_cast<int>(GetParam());
  // v, a, j prescribed at each end: (3 − (d − 1)/2) extra knots per end.
  EXPECT_EQ(spline->breakpoints().size(), 4u + 2u * static_cast<std::size_t>(3 - (degree - 1) / 2));
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(spline->derivative(j, 0, spline->knot_times()[static_cast<std::size_t>(i)]), task.waypoints(i, j), 1e-9);
    }
    for (int k = 1; k <= 3; ++k) {
      EXPECT_NEAR(spline->derivative(j, k, 0.0), (*task.boundary.start.of_order(k))[j], 1e-8) << j << " " << k;
      EXPECT_NEAR(spline->derivative(j, k, spline->duration()), 0.0, 1e-8);
    }
    const std::vector<double>& breaks = spline->breakpoints();
    for (std::size_t b = 1; b + 1 < breaks.size(); ++b) {
      for (int k = 0; k < degree; ++k) {
        const double left = spline->derivative(j, k, breaks[b] - 1e-9);
        const double right = spline->derivative(j, k, breaks[b]);
        EXPECT_NEAR(left, right, 1e-5 * std::max(1.0, std::abs(right))) << "joint " << j << " order " << k;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, SplineConditions, ::testing::Values(SplineKind::quintic, SplineKind::cubic));

// A cubic's jerk is piecewise constant: its peaks are jumps, which no root of the
// next derivative reveals. The analysis must still never report less than a sample.
TEST(Splines, AnalysisFindsJerkPeaksAtJumps) {
  const Task task = load_example("puma560.yaml");
  const SplineTrajectory spline = *interpolate_spline(SplineKind::cubic, task, task.intervals);
  const Metrics metrics = analyze(spline);
  for (int j = 0; j < 6; ++j) {
    double sampled = 0.0;
    for (int i = 0; i <= 20000; ++i) {
      sampled = std::max(sampled, std::abs(spline.derivative(j, 3, spline.duration() * i / 20000)));
    }
    EXPECT_GE(metrics.joints[static_cast<std::size_t>(j)].jerk.value, sampled * (1 - 1e-9));
    EXPECT_LE(metrics.joints[static_cast<std::size_t>(j)].jerk.value, sampled * (1 + 1e-6));
  }
}

TEST(Comparison, EveryMethodMeetsTheLimitsAtACommonTime) {
  const Task task = load_example("puma560.yaml");
  const std::vector<ComparisonRow> rows = compare_methods(task, 12.0);
  ASSERT_EQ(rows.size(), 4u);
  for (const ComparisonRow& row : rows) {
    ASSERT_TRUE(row.metrics.has_value()) << row.method << ": " << row.error;
    EXPECT_NEAR(row.metrics->duration, 12.0, 1e-6) << row.method;
    for (std::size_t j = 0; j < 6; ++j) {
      const JointMetrics& m = row.metrics->joints[j];
      EXPECT_LE(m.velocity.value, task.limits->velocity[j] * (1 + 1e-6)) << row.method;
      EXPECT_LE(m.acceleration.value, task.limits->acceleration[j] * (1 + 1e-6)) << row.method;
      EXPECT_LE(m.jerk.value, task.limits->jerk[j] * (1 + 1e-6)) << row.method;
    }
  }
  EXPECT_EQ(rows[0].method, "MQ-RBF hermite");
  EXPECT_EQ(rows[2].method, "quintic spline");
}

}  // namespace
}  // namespace mqrbf::planner
