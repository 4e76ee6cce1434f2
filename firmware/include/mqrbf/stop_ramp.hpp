#pragma once
// The controlled stop: from wherever a joint is (position, velocity, acceleration), the
// time-optimal jerk-limited ramp to rest, within the joint's velocity, acceleration and
// jerk limits. A lost drive or a bus fault must never make the setpoints jump; this is
// what the loop streams instead of the plan until every joint stands still.
//
// Up to three phases, each of constant jerk:
//   1. jerk −J (toward braking) until the acceleration reaches −a_p,
//   2. acceleration −a_p held (only when the peak would exceed the limit: a_p = A),
//   3. jerk +J until the acceleration and the velocity reach zero together,
// in the frame where braking means negative acceleration (the direction is the sign of
// the velocity the joint would have after bringing its acceleration to zero at full
// jerk, v₀ + a₀|a₀|/2J). Unlimited, the peak is a_p = √(J·v₀ + a₀²/2), from
// v₀ + (a₀² − a_p²)/2J − a_p²/2J = 0.
//
// The velocity never exceeds max(|v₀|, |v₀ + a₀|a₀|/2J|): no jerk-limited motion can do
// better, and a plan that holds its limits reaches at least that much itself.
// Evaluated exactly at any time (cubic per phase), so samples at the loop's ticks obey
// |a| ≤ A and |j| ≤ J exactly, whatever the period.

#include <cstdint>

#include "mqrbf/drive_units.hpp"

namespace mqrbf::control {

struct JointLimits {
  double velocity = 0.0;
  double acceleration = 0.0;
  double jerk = 0.0;
};

class StopRamp {
 public:
  // A ramp from `start`. limits must be positive; |start.a| ≤ limits.acceleration is
  // assumed (a start beyond it brakes at full jerk from there).
  void plan(const JointState& start, const JointLimits& limits);

  // The state t ≥ 0 seconds after the start; at rest after duration().
  JointState at(double t) const;

  double duration() const { return end_[kPhases - 1]; }

 private:
  static constexpr int kPhases = 3;

  struct Phase {
    double q = 0.0, v = 0.0, a = 0.0;  // at the phase's start
    double jerk = 0.0;
  };

  Phase phases_[kPhases]{};
  double begin_[kPhases]{};  // start time of each phase
  double end_[kPhases]{};    // end time of each phase
  JointState rest_{};
};

}  // namespace mqrbf::control
