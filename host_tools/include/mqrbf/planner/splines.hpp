#pragma once
// Polynomial-spline baselines through the same via-points with the same boundary
// conditions, so that MQ-RBF is compared with them under one optimiser and one
// analysis (the comparison the paper could not make: its Tables 6–10 quote other
// papers' numbers).
//
// A degree-d spline with C^(d−1) continuity leaves d − 1 conditions free, (d − 1)/2 per
// end. An end with more prescribed derivatives than that gets extra knots, evenly
// spaced inside its end interval, with no value imposed there: each extra knot adds
// one degree of freedom (the quintic B-spline of Gasparetto and Huang with null
// velocity, acceleration and jerk is exactly this: a C4 quintic with one extra knot
// per end). An end with fewer gets "natural" conditions on its highest derivatives.

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "mqrbf/planner/profiles.hpp"
#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::planner {

enum class SplineKind { cubic = 3, quintic = 5 };
std::string_view to_string(SplineKind kind);

class SplineTrajectory final : public Profiles {
 public:
  int joint_count() const override { return static_cast<int>(joint_names_.size()); }
  std::string_view joint_name(int joint) const override { return joint_names_[static_cast<std::size_t>(joint)]; }
  const std::vector<double>& knot_times() const override { return knots_; }
  void derivatives(int joint, double t, int first, int count, double* out) const override;
  int continuity() const override { return static_cast<int>(kind_) - 1; }
  std::vector<double> breakpoint_times() const override { return breakpoints_; }

  SplineKind kind() const { return kind_; }
  // Where the pieces meet: the knots and the extra knots.
  const std::vector<double>& breakpoints() const { return breakpoints_; }

 private:
  friend Result<SplineTrajectory> interpolate_spline(SplineKind, const Task&, const std::vector<double>&);

  SplineKind kind_ = SplineKind::quintic;
  std::vector<std::string> joint_names_;
  std::vector<double> knots_;
  std::vector<double> breakpoints_;
  // coefficients_[joint](piece, k): piece p is Σ_k c_k (t − breakpoint_p)^k.
  std::vector<Eigen::MatrixXd> coefficients_;
};

// The spline of the task's waypoints and boundary conditions with these intervals.
Result<SplineTrajectory> interpolate_spline(SplineKind kind, const Task& task, const std::vector<double>& intervals);

}  // namespace mqrbf::planner
