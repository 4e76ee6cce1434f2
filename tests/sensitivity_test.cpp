// The optimiser's analytic derivatives through the linear solve, against central
// finite differences of rebuilt trajectories (the test oracle the issue asks for).
#include <cmath>

#include <gtest/gtest.h>

#include "../host_tools/src/kernel_sigma.hpp"
#include "mqrbf/planner/trajectory.hpp"
#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::load_example;

TEST(KernelSigma, MatchesFiniteDifferencesInSigma) {
  for (KernelType type : {KernelType::multiquadric, KernelType::gaussian, KernelType::inverse_multiquadric,
                          KernelType::inverse_quadric}) {
    for (double r : {-2.0, 0.0, 0.4, 3.0}) {
      const double sigma = 1.3;
      const double step = 1e-6;
      double analytic[7];
      double up[7];
      double down[7];
      kernel_sigma_derivatives(type, r, sigma, 7, analytic);
      kernel_derivatives(make_kernel_shape(type, sigma + step), r, 7, up);
      kernel_derivatives(make_kernel_shape(type, sigma - step), r, 7, down);
      for (int k = 0; k < 7; ++k) {
        const double numeric = (up[k] - down[k]) / (2 * step);
        EXPECT_NEAR(analytic[k], numeric, 1e-6 * std::max(1.0, std::abs(numeric)))
            << "kernel " << static_cast<int>(type) << " r " << r << " order " << k;
      }
    }
  }
}

struct Case {
  KernelType kernel;
  Form form;
};
class Sensitivity : public ::testing::TestWithParam<Case> {};

TEST_P(Sensitivity, GradientMatchesFiniteDifferences) {
  Task task = load_example("puma560.yaml");
  task.interpolation.kernel = GetParam().kernel;
  task.interpolation.form = GetParam().form;
  task.boundary.end.jerk.reset();  // a free end jerk: the row set differs from the start's
  InterpolationProblem problem;
  problem.waypoints = &task.waypoints;
  problem.boundary = &task.boundary;
  problem.settings = task.interpolation;
  problem.joint_names = task.joints;
  std::vector<double> intervals = task.intervals;
  std::vector<double> sigma = task.sigma;
  const auto build = [&](std::vector<JointSensitivity>* sensitivities) {
    problem.intervals = intervals;
    problem.sigma = sigma;
    Result<Trajectory> t = interpolate(problem, sensitivities);
    EXPECT_TRUE(t.ok()) << (t.ok() ? "" : t.error().message);
    return std::move(t).value();
  };
  std::vector<JointSensitivity> sensitivities;
  const Trajectory base = build(&sensitivities);
  const int m = task.knot_count();
  // The paper form's weights are ~1e5 for values ~1e2: a smaller step would drown
  // the difference in rounding.
  const double step = GetParam().form == Form::paper ? 1e-4 : 1e-6;
  for (int joint : {0, 3}) {
    for (int order = 0; order <= 3; ++order) {
      // Three times in one call: one group of lanes, its last lane a repeat.
      const std::vector<double> times{0.7, 4.1, 8.5};
      std::vector<double> values(times.size());
      std::vector<double> gradients(times.size() * static_cast<std::size_t>(m));
      parameter_gradients(base, sensitivities[static_cast<std::size_t>(joint)], joint, order, times, values.data(),
                          gradients.data());
      for (std::size_t i = 0; i < times.size(); ++i) {
        const double t = times[i];
        EXPECT_DOUBLE_EQ(values[i], base.derivative(joint, order, t)) << "joint " << joint << " order " << order << " t " << t;
        const double* gradient = &gradients[i * static_cast<std::size_t>(m)];
        for (int p = 0; p < m; ++p) {
          double& parameter = p < m - 1 ? intervals[static_cast<std::size_t>(p)] : sigma[static_cast<std::size_t>(joint)];
          const double saved = parameter;
          parameter = saved + step;
          const double up = build(nullptr).derivative(joint, order, t);
          parameter = saved - step;
          const double down = build(nullptr).derivative(joint, order, t);
          parameter = saved;
          const double numeric = (up - down) / (2 * step);
          EXPECT_NEAR(gradient[p], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
              << "joint " << joint << " order " << order << " t " << t << " parameter " << p;
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(KernelsAndForms, Sensitivity,
                         ::testing::Values(Case{KernelType::multiquadric, Form::hermite},
                                           Case{KernelType::multiquadric, Form::paper},
                                           Case{KernelType::gaussian, Form::hermite},
                                           Case{KernelType::inverse_multiquadric, Form::paper},
                                           Case{KernelType::inverse_quadric, Form::hermite}));

}  // namespace
}  // namespace mqrbf::planner
