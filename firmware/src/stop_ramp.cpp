#include "mqrbf/stop_ramp.hpp"

#include <cmath>

namespace mqrbf::control {
namespace {

struct Kinematics {
  double q, v, a;
};

Kinematics advance(const Kinematics& s, double jerk, double t) {
  return {s.q + t * (s.v + t * (s.a / 2.0 + t * jerk / 6.0)), s.v + t * (s.a + t * jerk / 2.0), s.a + t * jerk};
}

}  // namespace

void StopRamp::plan(const JointState& start, const JointLimits& limits) {
  const double J = limits.jerk;
  const double A = limits.acceleration;
  // Braking direction: the velocity once the acceleration is brought to zero at full jerk.
  const double coast = start.v + start.a * std::fabs(start.a) / (2.0 * J);
  const double s = coast >= 0.0 ? 1.0 : -1.0;
  const double v0 = s * start.v;
  const double a0 = s * start.a;
  const double settle = v0 + a0 * a0 / (2.0 * J);  // ≥ 0 in this frame

  double peak = std::sqrt(J * settle);
  double hold = 0.0;
  if (peak > A) {
    peak = A;
    hold = (settle - A * A / J) / A;
  }
  const double t1 = (a0 + peak) / J > 0.0 ? (a0 + peak) / J : 0.0;
  const double t3 = peak / J;

  const double durations[kPhases] = {t1, hold, t3};
  const double jerks[kPhases] = {-J, 0.0, J};
  Kinematics state{start.q, v0 * s, a0 * s};  // back in the joint's own frame
  double t = 0.0;
  for (int i = 0; i < kPhases; ++i) {
    phases_[i] = {state.q, state.v, state.a, s * jerks[i]};
    begin_[i] = t;
    t += durations[i];
    end_[i] = t;
    state = advance(state, s * jerks[i], durations[i]);
  }
  // At rest by construction; the rounding left in v and a is not carried forward.
  rest_ = {state.q, 0.0, 0.0, 0.0};
}

JointState StopRamp::at(double t) const {
  for (int i = 0; i < kPhases; ++i) {
    if (t < end_[i]) {
      const Phase& p = phases_[i];
      const double tau = t - begin_[i] > 0.0 ? t - begin_[i] : 0.0;
      const Kinematics k = advance({p.q, p.v, p.a}, p.jerk, tau);
      return {k.q, k.v, k.a, p.jerk};
    }
  }
  return rest_;
}

}  // namespace mqrbf::control
