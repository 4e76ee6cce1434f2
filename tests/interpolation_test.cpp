// The interpolant meets its defining conditions — waypoints and boundary derivatives —
// in both forms, for every kernel and for partial boundary conditions.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "mqrbf/planner/analysis.hpp"
#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::build;
using mqrbf::testing::load_example;

struct Case {
  KernelType kernel;
  Form form;
};

class InterpolationConditions : public ::testing::TestWithParam<Case> {};

// Largest |q^(k)| on a dense grid: the scale against which "1e-9 relative" is measured
// for conditions whose prescribed value is zero.
double dense_peak(const Trajectory& trajectory, int joint, int order) {
  double peak = 0.0;
  for (int i = 0; i <= 2000; ++i) {
    peak = std::max(peak, std::abs(trajectory.derivative(joint, order, trajectory.duration() * i / 2000.0)));
  }
  return peak;
}

TEST_P(InterpolationConditions, WaypointsAndBoundaryConditionsHold) {
  Task task = load_example("puma560.yaml");
  task.interpolation.kernel = GetParam().kernel;
  task.interpolation.form = GetParam().form;
  // Non-zero boundary values, different per joint (a robot's moving state), and a free
  // jerk at the end, so that every branch counts.
  task.boundary.start = {std::vector<double>{5.0, -7.5, 0.0, 12.0, -1.0, 3.0}, -2.0,
                         std::vector<double>{1.0, 0.0, -4.0, 2.5, 6.0, -3.0}};
  task.boundary.end = {-3.0, std::vector<double>{4.0, -6.0, 0.5, 0.0, 9.0, -2.0}, std::nullopt};
  const Trajectory trajectory = build(task);
  ASSERT_EQ(trajectory.joint_count(), 6);
  for (int j = 0; j < trajectory.joint_count(); ++j) {
    const double scale = dense_peak(trajectory, j, 0);
    for (int i = 0; i < task.knot_count(); ++i) {
      EXPECT_NEAR(trajectory.derivative(j, 0, trajectory.knots[static_cast<std::size_t>(i)]), task.waypoints(i, j),
                  1e-9 * scale)
          << "joint " << j << " knot " << i;
    }
    for (int k = 1; k <= 3; ++k) {
      const double order_scale = std::max(dense_peak(trajectory, j, k), 1.0);
      const auto& start = task.boundary.start.of_order(k);
      const auto& end = task.boundary.end.of_order(k);
      if (start) {
        EXPECT_NEAR(trajectory.derivative(j, k, 0.0), (*start)[j], 1e-9 * order_scale) << "joint " << j << " k " << k;
      }
      if (end) {
        EXPECT_NEAR(trajectory.derivative(j, k, trajectory.duration()), (*end)[j], 1e-9 * order_scale)
            << "joint " << j << " k " << k;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllKernelsBothForms, InterpolationConditions,
                         ::testing::Values(Case{KernelType::multiquadric, Form::hermite},
                                           Case{KernelType::multiquadric, Form::paper},
                                           Case{KernelType::gaussian, Form::hermite},
                                           Case{KernelType::gaussian, Form::paper},
                                           Case{KernelType::inverse_multiquadric, Form::hermite},
                                           Case{KernelType::inverse_multiquadric, Form::paper},
                                           Case{KernelType::inverse_quadric, Form::hermite},
                                           Case{KernelType::inverse_quadric, Form::paper}));

TEST(Interpolation, BasisSizeFollowsTheConstrainedDerivatives) {
  Task task = load_example("puma560.yaml");
  for (Form form : {Form::hermite, Form::paper}) {
    task.interpolation.form = form;
    task.boundary.start = {0.0, 0.0, std::nullopt};  // the paper's other case: free jerk
    task.boundary.end = {0.0, 0.0, std::nullopt};
    EXPECT_EQ(build(task).joints[0].basis.size(), 4u + 4u);
    task.boundary.start = {};
    task.boundary.end = {std::nullopt, std::nullopt, std::nullopt};
    EXPECT_EQ(build(task).joints[0].basis.size(), 4u);
    task.boundary = {};
    EXPECT_EQ(build(task).joints[0].basis.size(), 4u + 6u);
  }
}

TEST(Interpolation, PaperFormPlacesVirtualCentresPerEquation21) {
  Task task = load_example("puma560.yaml");
  task.interpolation.form = Form::paper;
  const Trajectory trajectory = build(task);
  const double h1 = task.intervals.front();
  const double hn = task.intervals.back();
  const double end = trajectory.duration();
  const auto& basis = trajectory.joints[0].basis;
  ASSERT_EQ(basis.size(), 10u);
  const double expected[] = {0.02 * h1, 2 * 0.02 * h1, 3 * 0.02 * h1, end - 0.02 * hn, end - 2 * 0.02 * hn,
                             end - 3 * 0.02 * hn};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(basis[4 + i].center, expected[i], 1e-12);
    EXPECT_EQ(basis[4 + i].order, 0);
  }
}

TEST(Interpolation, HermiteFormIsWellConditionedOnThePumaOptimum) {
  const Trajectory trajectory = build(load_example("puma560.yaml"));
  for (const JointTrajectory& joint : trajectory.joints) {
    EXPECT_LT(joint.condition, 1e3) << joint.name;
    for (const auto& term : joint.basis) {
      EXPECT_LT(std::abs(term.weight), 1e4) << joint.name;
    }
  }
}

// DESIGN.md's hazard, kept visible: the paper's clustered centres need weights of
// ~1e5 to produce values of ~1e2, and the matrix's condition is ~1e5.
TEST(Interpolation, PaperFormNeedsLargeCancellingWeights) {
  Task task = load_example("puma560.yaml");
  task.interpolation.form = Form::paper;
  const Trajectory trajectory = build(task);
  double largest = 0.0;
  for (const JointTrajectory& joint : trajectory.joints) {
    EXPECT_GT(joint.condition, 1e4) << joint.name;
    for (const auto& term : joint.basis) largest = std::max(largest, std::abs(term.weight));
  }
  EXPECT_GT(largest, 1e4);
}

TEST(Interpolation, RefusesAnIllConditionedSystemNamingJointAndRemedy) {
  Task task = load_example("puma560.yaml");
  task.interpolation.form = Form::paper;
  task.sigma[2] = 400.0;
  const Result<Trajectory> trajectory = interpolate(task);
  ASSERT_FALSE(trajectory.ok());
  const std::string& message = trajectory.error().message;
  EXPECT_NE(message.find("joint q3"), std::string::npos) << message;
  EXPECT_NE(message.find("sigma"), std::string::npos) << message;
  EXPECT_NE(message.find("intervals"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_EQ(trajectory.error().code, ErrorCode::ill_conditioned);
}

TEST(Interpolation, RespectsTheConfiguredConditionThreshold) {
  Task task = load_example("puma560.yaml");
  task.interpolation.max_condition = 10.0;  // below even the Hermite form's
  EXPECT_FALSE(interpolate(task).ok());
}

TEST(Interpolation, RejectsBadParametersWithoutThrowing) {
  Task task = load_example("puma560.yaml");
  task.intervals[1] = 0.0;
  EXPECT_FALSE(interpolate(task).ok());
  task = load_example("puma560.yaml");
  task.sigma[0] = -1.0;
  EXPECT_FALSE(interpolate(task).ok());
  task = load_example("puma560.yaml");
  task.intervals.clear();
  EXPECT_FALSE(interpolate(task).ok());
}

TEST(Trajectory, HoldsTheEndStateOutsideItsDuration) {
  Task task = load_example("puma560.yaml");
  task.boundary.end = {0.0, 0.0, std::nullopt};  // the jerk at T is not zero here
  const Trajectory trajectory = build(task);
  const State before = trajectory.at_time(-1.0);
  const State after = trajectory.at_time(trajectory.duration() + 5.0);
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(before.q(j), task.waypoints(0, j), 1e-9);
    EXPECT_NEAR(after.q(j), task.waypoints(3, j), 1e-9);
    EXPECT_EQ(after.v(j), 0.0);
    EXPECT_EQ(after.a(j), 0.0);
    EXPECT_EQ(after.j(j), 0.0);
  }
  const State inside = trajectory.at_time(1.0);
  EXPECT_EQ(inside.v(0), trajectory.derivative(0, 1, 1.0));
  EXPECT_EQ(inside.j(5), trajectory.derivative(5, 3, 1.0));
}

}  // namespace
}  // namespace mqrbf::planner
