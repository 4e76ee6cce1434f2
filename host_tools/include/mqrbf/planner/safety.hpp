#pragma once
// Whether a trajectory is safe to run, in one report (`mqrbf verify`): every limit
// with its peak, margin and time of the peak; the end conditions and waypoints it was
// asked to meet; and the firmware evaluator's error in the controller's number format.
// Peaks come from the exact analysis (roots of the next derivative), not from a grid,
// so a peak between two control ticks is not missed.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::planner {

// What the trajectory must do; each part is checked when present.
struct SafetyExpectations {
  std::optional<Limits> limits;
  std::optional<Eigen::MatrixXd> waypoints;  // one row per knot, one column per joint
  std::optional<Boundary> boundary;
};

// The one verdict. plan, pareto, verify and export accept a trajectory only when
// check_safety says safe() with these tolerances: a peak must not exceed its limit at
// all (no relative slack), so what one command accepts another never calls unsafe.
// The optimiser aims a little inside each limit (kPlanningMargin below) so that its
// results pass this strict test with room for the rounding of a re-analysis.
struct SafetyTolerances {
  double position = 1e-3;     // waypoint residual, in the trajectory's unit
  double derivative = 0.01;   // end-condition deviation, share of the limit (or of the peak without limits)
};

// Share of each limit the optimiser keeps free: it holds every peak to
// (1 − kPlanningMargin)·limit, so that the strict verdict passes in double and with the
// error of float evaluation added (3e-6 of the PUMA jerk limit), at a cost in T of
// about kPlanningMargin/3.
inline constexpr double kPlanningMargin = 1e-4;

struct LimitCheck {
  int joint = 0;
  int order = 1;        // 1 velocity, 2 acceleration, 3 jerk
  double peak = 0.0;    // max |q^(order)| over [0, T]
  double time = 0.0;    // where it occurs
  double limit = 0.0;
  // Numeric error of the target format in this derivative (0 without a format): the
  // controller's value can be this much above the exact peak.
  double numeric_error = 0.0;

  double margin() const { return 1.0 - (peak + numeric_error) / limit; }  // share of the limit left
  bool holds() const { return peak + numeric_error <= limit; }
};

struct EndCheck {
  int joint = 0;
  bool at_end = false;  // false: t = 0
  int order = 1;
  double required = 0.0;
  double actual = 0.0;
  double tolerance = 0.0;

  double deviation() const;
  bool holds() const { return deviation() <= tolerance; }
};

struct WaypointCheck {
  int joint = 0;
  int knot = 0;
  double residual = 0.0;  // |q(x_knot) − waypoint|
};

struct SafetyReport {
  std::vector<std::string> joint_names;  // for messages
  std::vector<LimitCheck> limits;  // joint-major: v, a, j of joint 0, then joint 1, …
  std::vector<EndCheck> ends;      // the prescribed end conditions only
  std::vector<WaypointCheck> waypoints;  // one per knot and joint
  double position_tolerance = 0.0;
  std::optional<VerifyReport> numeric;   // the evaluator in a target format, on the control grid
  Metrics metrics;                       // the full analysis the verdict was drawn from

  bool limits_checked() const { return !limits.empty(); }
  // The smallest margin (of one derivative order when given), or nullptr without limits.
  const LimitCheck* tightest_limit(std::optional<int> order = std::nullopt) const;
  const EndCheck* worst_end() const;
  const WaypointCheck* worst_waypoint() const;
  // Everything that was checked holds, and the limits were among the checks.
  bool safe() const;
  // Why not, in one line ("" when safe).
  std::string first_failure() const;
};

// Checks the trajectory in double against the expectations. The expectations must
// match the trajectory in joint count (waypoints in knot count, each end value one for
// all joints or one per joint, as validate(Task) and parse_plan ensure); the caller
// checks that and reports a mismatch as bad input. `numeric`, when given, is the
// evaluator's verification in the target format: its error is added to each peak.
SafetyReport check_safety(const Profiles& trajectory, const SafetyExpectations& expectations,
                          const SafetyTolerances& tolerances = {},
                          const std::optional<VerifyReport>& numeric = std::nullopt);

// What a task asks of its trajectory: its limits, waypoints and end conditions.
SafetyExpectations expectations_of(const Task& task);
// check_safety against the task with the default tolerances: the verdict a planned
// trajectory must pass before it is written (and `verify --limits TASK` repeats).
SafetyReport certify(const Profiles& trajectory, const Task& task);

// "66.0000000035" beside "66": the shortest forms (at least 4 digits) that tell a value
// from its limit, for messages about a tiny excess.
std::pair<std::string, std::string> distinguishable(double value, double limit);

}  // namespace mqrbf::planner
