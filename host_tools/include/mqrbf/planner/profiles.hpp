#pragma once
// What analysis and verification need of a trajectory: its knot times and the
// derivatives of every joint at a time. The MQ-RBF trajectory and the spline
// baselines both provide it, so that they are measured by the same code.

#include <cmath>
#include <span>
#include <string_view>
#include <vector>

namespace mqrbf::planner {

class Profiles {
 public:
  // Orders a caller may ask for: up to jerk, and the two above it for locating and
  // refining jerk peaks.
  static constexpr int kMaxOrder = 5;

  virtual ~Profiles() = default;

  virtual int joint_count() const = 0;
  virtual std::string_view joint_name(int joint) const = 0;
  // x_1 = 0 < x_2 < … < x_m = T.
  virtual const std::vector<double>& knot_times() const = 0;
  // out[i] = q_joint^(first + i)(t) for i < count; first + count − 1 ≤ kMaxOrder.
  virtual void derivatives(int joint, double t, int first, int count, double* out) const = 0;
  // The same at many times: out[i·count + k] = q_joint^(first + k)(times[i]). One call for
  // an analysis grid, which a representation may evaluate several times at once.
  virtual void derivatives_at(int joint, std::span<const double> times, int first, int count, double* out) const {
    for (std::size_t i = 0; i < times.size(); ++i) {
      derivatives(joint, times[i], first, count, out + i * static_cast<std::size_t>(count));
    }
  }

  // Derivatives of order above this may jump at the breakpoints (a spline's pieces);
  // the analysis then also looks at both sides of each breakpoint.
  virtual int continuity() const { return kMaxOrder; }
  virtual std::vector<double> breakpoint_times() const { return {}; }

  // The time over which the joint's profiles can change shape (an RBF's σ), which the
  // analysis grid must resolve; infinite where the knot intervals alone set it.
  virtual double feature_scale(int /*joint*/) const { return HUGE_VAL; }

  double derivative(int joint, int order, double t) const {
    double value = 0.0;
    derivatives(joint, t, order, 1, &value);
    return value;
  }
  double duration() const { return knot_times().empty() ? 0.0 : knot_times().back(); }

 protected:
  Profiles() = default;
  Profiles(const Profiles&) = default;
  Profiles& operator=(const Profiles&) = default;
  Profiles(Profiles&&) = default;
  Profiles& operator=(Profiles&&) = default;
};

}  // namespace mqrbf::planner
