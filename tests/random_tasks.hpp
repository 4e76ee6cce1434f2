#pragma once
// Seeded random planning tasks for the randomised test (tests/optimize_test.cpp) and
// the planning benchmark (bench/planning_bench.cpp): 1–7 joints, 2–10 waypoints, some
// dwells (a joint or all joints holding between two waypoints) and still joints, random
// limits, end conditions (null, free jerk, free acceleration and jerk, small moving
// starts), every kernel, both forms, a third of them in radians.
//
// The independent check (check_independently) does not use the verdict's code: it
// samples the derivative formulas densely and compares them with central differences
// of the position, so that a verdict that missed a peak, or derivatives that do not
// belong to the positions, would show.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::testing {

// Uniform in [0, 1) from the generator's bits, the same on every standard library.
inline double unit_uniform(std::mt19937_64& random) { return static_cast<double>(random() >> 11) * 0x1.0p-53; }
inline double uniform(std::mt19937_64& random, double low, double high) {
  return low + (high - low) * unit_uniform(random);
}
inline int uniform_int(std::mt19937_64& random, int low, int high) {  // [low, high]
  return low + static_cast<int>(random() % static_cast<std::uint64_t>(high - low + 1));
}

// Task `index` of the sequence for `seed`: the same task whatever else is drawn.
inline planner::Task random_task(std::uint64_t seed, int index) {
  std::mt19937_64 random(seed * 1'000'003u + static_cast<std::uint64_t>(index));
  planner::Task task;
  task.source = "random-" + std::to_string(seed) + "-" + std::to_string(index);
  task.name = task.source;
  const int n = uniform_int(random, 1, 7);
  const int m = uniform_int(random, 2, 10);
  for (int j = 0; j < n; ++j) task.joints.push_back("j" + std::to_string(j + 1));
  task.waypoints.resize(m, n);
  for (int j = 0; j < n; ++j) {
    const bool still = unit_uniform(random) < 0.05;
    for (int i = 0; i < m; ++i) {
      const bool hold = i > 0 && unit_uniform(random) < 0.15;
      task.waypoints(i, j) = still && i > 0 ? task.waypoints(0, j)
                             : hold        ? task.waypoints(i - 1, j)
                                           : std::round(uniform(random, -180.0, 180.0) * 1000.0) / 1000.0;
    }
  }
  planner::Limits limits;
  for (int j = 0; j < n; ++j) {
    limits.velocity.push_back(std::round(uniform(random, 20.0, 200.0) * 10.0) / 10.0);
    limits.acceleration.push_back(std::round(uniform(random, 20.0, 400.0) * 10.0) / 10.0);
    limits.jerk.push_back(std::round(uniform(random, 20.0, 1500.0) * 10.0) / 10.0);
  }
  // End conditions: the same for every joint, so a moving start is a small share of
  // the smallest limit.
  const double v_small = *std::min_element(limits.velocity.begin(), limits.velocity.end());
  const double a_small = *std::min_element(limits.acceleration.begin(), limits.acceleration.end());
  switch (uniform_int(random, 0, 4)) {
    case 0: case 1: break;  // null v, a, j at both ends (the paper's default)
    case 2: task.boundary.start.jerk.reset(); task.boundary.end.jerk.reset(); break;
    case 3:
      task.boundary.start = {0.0, std::nullopt, std::nullopt};
      task.boundary.end = {0.0, std::nullopt, std::nullopt};
      break;
    default:
      task.boundary.start = {std::round(uniform(random, -0.2, 0.2) * v_small * 10.0) / 10.0,
                             std::round(uniform(random, -0.2, 0.2) * a_small * 10.0) / 10.0, std::nullopt};
      task.boundary.end = {0.0, 0.0, std::nullopt};
      break;
  }
  task.interpolation.kernel = static_cast<KernelType>(uniform_int(random, 0, 3));
  task.interpolation.form = unit_uniform(random) < 0.5 ? planner::Form::hermite : planner::Form::paper;
  task.sigma.assign(static_cast<std::size_t>(n), 1.0);
  if (unit_uniform(random) < 1.0 / 3.0) {
    // The same task in radians: every value scaled, the optimum the same up to the unit.
    const double to_rad = std::numbers::pi / 180.0;
    task.units = planner::Units::rad;
    task.waypoints *= to_rad;
    for (auto* list : {&limits.velocity, &limits.acceleration, &limits.jerk}) {
      for (double& x : *list) x *= to_rad;
    }
    for (planner::EndConditions* end : {&task.boundary.start, &task.boundary.end}) {
      for (auto* x : {&end->velocity, &end->acceleration, &end->jerk}) {
        if (*x) **x *= to_rad;
      }
    }
  }
  task.limits = limits;
  return task;
}

struct IndependentCheck {
  double worst_ratio = 0.0;          // max over samples of |q^(k)| / limit
  double worst_difference = 0.0;     // max |formula − central difference| / limit
};

// Dense samples (samples_per_interval per knot interval, and the knots) of the
// derivative formulas against the limits, and the first three derivatives against
// central differences of the one below.
inline IndependentCheck check_independently(const planner::Trajectory& trajectory, const planner::Limits& limits,
                                            int samples_per_interval = 400) {
  IndependentCheck check;
  const std::vector<double>& knots = trajectory.knots;
  for (int j = 0; j < trajectory.joint_count(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const double limit[4] = {0.0, limits.velocity[jj], limits.acceleration[jj], limits.jerk[jj]};
    for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
      const double h = knots[i + 1] - knots[i];
      for (int s = 0; s <= samples_per_interval; ++s) {
        const double t = knots[i] + h * s / samples_per_interval;
        for (int k = 1; k <= 3; ++k) {
          check.worst_ratio = std::max(check.worst_ratio, std::abs(trajectory.derivative(j, k, t)) / limit[k]);
        }
        if (s % 40 == 20) {
          // Central difference of q^(k−1) with a step well inside the interval.
          const double step = 1e-4 * h;
          for (int k = 1; k <= 3; ++k) {
            const double difference =
                (trajectory.derivative(j, k - 1, t + step) - trajectory.derivative(j, k - 1, t - step)) / (2 * step);
            check.worst_difference =
                std::max(check.worst_difference, std::abs(difference - trajectory.derivative(j, k, t)) / limit[k]);
          }
        }
      }
    }
  }
  return check;
}

}  // namespace mqrbf::testing
