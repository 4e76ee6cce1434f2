// The controlled stop, sampled as the loop samples it, against the limits and against
// its own derivatives.

#include "mqrbf/stop_ramp.hpp"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace mqrbf::control {
namespace {

constexpr JointLimits kLimits{.velocity = 100.0, .acceleration = 60.0, .jerk = 70.0};
constexpr double kPeriod = 1e-3;
constexpr double kSlack = 1e-9;  // relative, for rounding

// Samples every period until rest and checks limits, continuity and the end state.
void expect_within_limits(const JointState& start, const JointLimits& limits) {
  StopRamp ramp;
  ramp.plan(start, limits);
  const double coast = start.v + start.a * std::fabs(start.a) / (2.0 * limits.jerk);
  const double v_bound = std::max(std::fabs(start.v), std::fabs(coast)) * (1 + kSlack) + 1e-12;
  const JointState first = ramp.at(0.0);
  EXPECT_DOUBLE_EQ(first.q, start.q);
  EXPECT_NEAR(first.v, start.v, 1e-12);
  EXPECT_NEAR(first.a, start.a, 1e-12);
  JointState previous = first;
  const int ticks = static_cast<int>(std::ceil(ramp.duration() / kPeriod)) + 5;
  for (int k = 1; k <= ticks; ++k) {
    const JointState s = ramp.at(k * kPeriod);
    ASSERT_LE(std::fabs(s.v), v_bound) << "tick " << k;
    ASSERT_LE(std::fabs(s.a), limits.acceleration * (1 + kSlack)) << "tick " << k;
    ASSERT_LE(std::fabs(s.j), limits.jerk * (1 + kSlack)) << "tick " << k;
    // No jumps: one period changes a by at most J·T and v by at most A·T.
    ASSERT_LE(std::fabs(s.a - previous.a), limits.jerk * kPeriod * (1 + 1e-6)) << "tick " << k;
    ASSERT_LE(std::fabs(s.v - previous.v), limits.acceleration * kPeriod * (1 + 1e-6)) << "tick " << k;
    // Position is the integral of velocity (trapezoid, error O(J·T³)).
    ASSERT_NEAR(s.q - previous.q, (s.v + previous.v) / 2 * kPeriod, limits.jerk * kPeriod * kPeriod * kPeriod)
        << "tick " << k;
    previous = s;
  }
  const JointState rest = ramp.at(ramp.duration() + 1.0);
  EXPECT_EQ(rest.v, 0.0);
  EXPECT_EQ(rest.a, 0.0);
  EXPECT_NEAR(previous.q, rest.q, 1e-9);
  EXPECT_NEAR(ramp.at(ramp.duration() * (1 - 1e-12)).v, 0.0, 1e-6);
}

TEST(StopRamp, FromFullSpeedTheAccelerationLimitHolds) {
  StopRamp ramp;
  ramp.plan({.q = 10.0, .v = 100.0, .a = 0.0}, kLimits);
  // Trapezoidal acceleration: J-ramp to −A, hold, J-ramp back: A/J + V/A.
  EXPECT_NEAR(ramp.duration(), 60.0 / 70.0 + 100.0 / 60.0, 1e-12);
  // Distance: V·(A/J + V/A)/2 for the symmetric profile.
  EXPECT_NEAR(ramp.at(10.0).q - 10.0, 100.0 * ramp.duration() / 2.0, 1e-9);
  expect_within_limits({.q = 10.0, .v = 100.0, .a = 0.0}, kLimits);
}

TEST(StopRamp, SlowMotionNeverReachesTheAccelerationLimit) {
  StopRamp ramp;
  ramp.plan({.q = 0.0, .v = 2.0, .a = 0.0}, kLimits);
  // a_p = √(J·v) = √140 < 60: two jerk phases of a_p / J each.
  EXPECT_NEAR(ramp.duration(), 2.0 * std::sqrt(140.0) / 70.0, 1e-12);
  EXPECT_NEAR(ramp.at(ramp.duration() / 2.0).a, -std::sqrt(140.0), 1e-9);
}

TEST(StopRamp, AtRestStaysAtRest) {
  StopRamp ramp;
  ramp.plan({.q = 42.0}, kLimits);
  EXPECT_EQ(ramp.duration(), 0.0);
  const JointState s = ramp.at(0.5);
  EXPECT_EQ(s.q, 42.0);
  EXPECT_EQ(s.v, 0.0);
}

TEST(StopRamp, EveryStartWithinTheLimitsStopsWithinThem) {
  for (const double v : {-100.0, -55.0, -3.0, -0.01, 0.0, 0.02, 1.0, 40.0, 99.0}) {
    for (const double a : {-60.0, -35.0, -1.0, 0.0, 0.5, 20.0, 59.0}) {
      // The plan's own velocity would reach v + a|a|/2J: keep it within the limit.
      if (std::fabs(v + a * std::fabs(a) / (2 * kLimits.jerk)) > kLimits.velocity) {
        continue;
      }
      SCOPED_TRACE(testing::Message() << "v0 " << v << " a0 " << a);
      expect_within_limits({.q = -5.0, .v = v, .a = a}, kLimits);
    }
  }
}

TEST(StopRamp, MovingAgainstItsAccelerationBrakesTowardTheCoastingDirection) {
  // Moving −1 deg/s but accelerating +20 deg/s²: bringing a to zero at full jerk leaves
  // v = −1 + 400/140 > 0, so the ramp brakes a positive velocity.
  StopRamp ramp;
  ramp.plan({.q = 0.0, .v = -1.0, .a = 20.0}, kLimits);
  EXPECT_LT(ramp.at(0.001).j, 0.0);
  expect_within_limits({.q = 0.0, .v = -1.0, .a = 20.0}, kLimits);
}

}  // namespace
}  // namespace mqrbf::control
