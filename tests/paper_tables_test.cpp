// Reproductions of the paper's tables (DESIGN.md: the reading of Eq. 20 with the
// derivative conditions imposed at x_1 and x_m). The expected numbers are the paper's,
// copied from its Table 3 and Table 6; the tolerances are the issue's.
#include <cmath>

#include <gtest/gtest.h>

#include "mqrbf/planner/analysis.hpp"
#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::build;
using mqrbf::testing::load_example;

struct Table3Row {
  KernelType kernel;
  const char* name;
  double q_max, v_max, a_max, j_max;
};

// Table 3: single link, q = 120, 60, 80, 120, 0 deg, h = 2 s, σ = 1, null v, a, j at both ends.
constexpr Table3Row kTable3[] = {
    {KernelType::gaussian, "Ga", 148.53, 119.58, 177.55, 387.59},
    {KernelType::inverse_multiquadric, "IMQ", 122.88, 100.45, 166.97, 429.95},
    {KernelType::inverse_quadric, "IQ", 120.85, 103.01, 238.54, 577.20},
    {KernelType::multiquadric, "MQ", 131.99, 102.43, 138.88, 338.47},
};

TEST(PaperTable3, EveryKernelWithin2Point5Percent) {
  for (const Table3Row& row : kTable3) {
    Task task = load_example("single_link.yaml");
    task.interpolation.kernel = row.kernel;
    task.interpolation.form = Form::paper;
    const Metrics metrics = analyze(build(task));
    ASSERT_EQ(metrics.joints.size(), 1u);
    const JointMetrics& m = metrics.joints[0];
    EXPECT_NEAR(m.position.value, row.q_max, 0.025 * row.q_max) << row.name;
    EXPECT_NEAR(m.velocity.value, row.v_max, 0.025 * row.v_max) << row.name;
    EXPECT_NEAR(m.acceleration.value, row.a_max, 0.025 * row.a_max) << row.name;
    EXPECT_NEAR(m.jerk.value, row.j_max, 0.025 * row.j_max) << row.name;
  }
}

// Table 6, "proposed approach": V, A, J maxima per joint at the paper's SQP optimum.
constexpr double kTable6[3][6] = {
    {36.66, 46.67, 62.59, 27.60, 40.02, 40.71},
    {39.76, 52.67, 69.38, 16.09, 32.70, 44.84},
    {51.35, 64.50, 73.67, 20.49, 48.84, 58.72},
};

TEST(PaperTable6, MaximaAtThePaperOptimumWithin4Percent) {
  Task task = load_example("puma560.yaml");
  task.interpolation.form = Form::paper;
  const Metrics metrics = analyze(build(task));
  ASSERT_EQ(metrics.joints.size(), 6u);
  EXPECT_NEAR(metrics.duration, 9.0971, 1e-12);
  for (std::size_t j = 0; j < 6; ++j) {
    const JointMetrics& m = metrics.joints[j];
    EXPECT_NEAR(m.velocity.value, kTable6[0][j], 0.04 * kTable6[0][j]) << m.name;
    EXPECT_NEAR(m.acceleration.value, kTable6[1][j], 0.04 * kTable6[1][j]) << m.name;
    EXPECT_NEAR(m.jerk.value, kTable6[2][j], 0.04 * kTable6[2][j]) << m.name;
  }
  EXPECT_NEAR(metrics.jerk_index, 177.3, 0.5);
}

// The better-conditioned form meets the same conditions with a slightly smoother
// trajectory (DESIGN.md: JM = 173.7 on the same parameters).
TEST(PaperTable6, HermiteFormAtThePaperOptimum) {
  const Metrics metrics = analyze(build(load_example("puma560.yaml")));
  EXPECT_NEAR(metrics.jerk_index, 173.7, 0.5);
  for (std::size_t j = 0; j < 6; ++j) {
    EXPECT_NEAR(metrics.joints[j].velocity.value, kTable6[0][j], 0.06 * kTable6[0][j]);
  }
}

}  // namespace
}  // namespace mqrbf::planner
