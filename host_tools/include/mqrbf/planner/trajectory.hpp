#pragma once
// A multi-joint MQ-RBF trajectory: common knot times, one kernel, one σ and one
// basis-term list per joint. Built by interpolate(); evaluated with the firmware's
// evaluate_basis, the same code the controller runs.

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mqrbf/basis.hpp"
#include "mqrbf/kernel.hpp"
#include "mqrbf/planner/profiles.hpp"
#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::planner {

struct JointTrajectory {
  std::string name;
  double sigma = 1.0;
  std::vector<BasisTerm<double>> basis;
  double condition = 0.0;  // 1-norm condition estimate of the interpolation matrix

  KernelShape<double> shape(KernelType kernel) const { return make_kernel_shape(kernel, sigma); }
};

// Position and its first three derivatives of every joint at one time.
struct State {
  Eigen::VectorXd q, v, a, j;
};

struct Trajectory final : Profiles {
  KernelType kernel = KernelType::multiquadric;
  Form form = Form::hermite;
  Units units = Units::deg;
  std::vector<double> knots;  // x_1 = 0 < x_2 < … < x_m
  std::vector<JointTrajectory> joints;

  int joint_count() const override { return static_cast<int>(joints.size()); }
  std::string_view joint_name(int joint) const override { return joints[static_cast<std::size_t>(joint)].name; }
  const std::vector<double>& knot_times() const override { return knots; }
  // Inside [0, T] as the basis gives it, no clamping (at_time holds the end state).
  void derivatives(int joint, double t, int first, int count, double* out) const override;
  void derivatives_at(int joint, std::span<const double> times, int first, int count, double* out) const override;
  double feature_scale(int joint) const override { return joints[static_cast<std::size_t>(joint)].sigma; }
  // q, q', q'', q''' of every joint; outside [0, T] the end state is held
  // (position of the nearest end, zero derivatives).
  State at_time(double t) const;
};

// The parameters of one interpolation, separate from the task so that an optimiser
// can vary intervals and σ without copying the task.
struct InterpolationProblem {
  const Eigen::MatrixXd* waypoints = nullptr;  // m × n
  std::span<const double> intervals;           // m − 1
  std::span<const double> sigma;               // n
  const Boundary* boundary = nullptr;
  InterpolationSettings settings;
  std::span<const std::string> joint_names;    // n, for messages and output
  Units units = Units::deg;
};

// How one joint's basis moves with the parameters p = (h_1 … h_{m−1}, σ_joint):
// weight(c, p) = ∂weight_c/∂p, center(c, l) = ∂center_c/∂h_l.
struct JointSensitivity {
  Eigen::MatrixXd weight;
  Eigen::MatrixXd center;
};

// Solves the interpolation system of every joint. Fails, naming the joint and what
// to change, when a system is singular or its condition estimate exceeds
// settings.max_condition.
Result<Trajectory> interpolate(const InterpolationProblem& problem);
// The same, also differentiating every joint's basis through the linear solve
// (∂w = −A⁻¹·∂A·w) for the optimiser's analytic gradients.
Result<Trajectory> interpolate(const InterpolationProblem& problem, std::vector<JointSensitivity>* sensitivities);

// ∂q^(order)(t)/∂p of one joint at fixed times, p = (h_1 … h_{m−1}, σ_joint), four
// times per pass: values[i] = q^(order)(times[i]) (it comes with the gradient) and its
// gradient in out[i·m … i·m + m − 1]. order 0 … 3.
void parameter_gradients(const Trajectory& trajectory, const JointSensitivity& sensitivity, int joint, int order,
                         std::span<const double> times, double* values, double* out);

// The task's waypoints, boundary conditions and settings with these parameters; the
// task must outlive the problem.
InterpolationProblem interpolation_problem(const Task& task, std::span<const double> intervals,
                                           std::span<const double> sigma);

// The task's own parameters; fails if the task gives no intervals.
Result<Trajectory> interpolate(const Task& task);

}  // namespace mqrbf::planner
