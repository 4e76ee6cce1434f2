#include "mqrbf/planner/safety.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/text_format.hpp"

namespace mqrbf::planner {
namespace {

std::string number(double x) {
  return significant(x, 4);
}

std::string joint_label(const SafetyReport& report, int joint) {
  if (joint >= 0 && static_cast<std::size_t>(joint) < report.joint_names.size()) {
    return escape::for_message(report.joint_names[static_cast<std::size_t>(joint)]);
  }
  return std::to_string(joint + 1);
}

}  // namespace

// Here rather than in export.cpp: the verdict lives in the planner library, which the
// planner itself (optimize, pareto) calls, and it reads a numeric report when given one.
std::string to_string(ScalarChoice scalar) {
  switch (scalar.format) {
    case ScalarFormat::f64: return "double";
    case ScalarFormat::f32: return "float";
    case ScalarFormat::q32: return "q" + std::to_string(31 - scalar.fraction_bits) + "." + std::to_string(scalar.fraction_bits);
    case ScalarFormat::q64: return "q" + std::to_string(63 - scalar.fraction_bits) + "." + std::to_string(scalar.fraction_bits);
  }
  return "unknown";
}

bool VerifyReport::within_tolerance() const {
  return !non_finite_at && error_share[0] <= position_tolerance && error_share[1] <= derivative_tolerance &&
         error_share[2] <= derivative_tolerance && error_share[3] <= derivative_tolerance;
}

double EndCheck::deviation() const { return std::abs(actual - required); }

const LimitCheck* SafetyReport::tightest_limit(std::optional<int> order) const {
  const LimitCheck* tightest = nullptr;
  for (const LimitCheck& check : limits) {
    if (order && check.order != *order) continue;
    if (tightest == nullptr || check.margin() < tightest->margin()) tightest = &check;
  }
  return tightest;
}

const EndCheck* SafetyReport::worst_end() const {
  // Worst relative to its own tolerance: the one nearest to failing.
  const auto it = std::max_element(ends.begin(), ends.end(), [](const EndCheck& a, const EndCheck& b) {
    return a.deviation() / a.tolerance < b.deviation() / b.tolerance;
  });
  return it == ends.end() ? nullptr : &*it;
}

const WaypointCheck* SafetyReport::worst_waypoint() const {
  const auto it = std::max_element(waypoints.begin(), waypoints.end(),
                                   [](const WaypointCheck& a, const WaypointCheck& b) { return a.residual < b.residual; });
  return it == waypoints.end() ? nullptr : &*it;
}

bool SafetyReport::safe() const { return first_failure().empty(); }

std::string SafetyReport::first_failure() const {
  // Before the limits: an overflow makes every peak and error after it meaningless.
  if (numeric && numeric->non_finite_at) {
    return "the evaluator's value in " + to_string(numeric->scalar) + " is not finite at t = " +
           number(*numeric->non_finite_at) + " s";
  }
  if (!limits_checked()) {
    return "no limits to check against (plan from a task with limits, or verify with --limits TASK.yaml)";
  }
  for (const LimitCheck& check : limits) {
    if (!std::isfinite(check.peak + check.numeric_error)) {
      return "joint " + std::to_string(check.joint + 1) + " " + std::string(derivative_name(check.order)) +
             " is not finite at t = " + number(check.time) + " s";
    }
  }
  for (const LimitCheck& check : limits) {
    if (!check.holds()) {
      const auto [peak, limit] = distinguishable(check.peak + check.numeric_error, check.limit);
      return "joint " + joint_label(*this, check.joint) + " " + std::string(derivative_name(check.order)) + " peak " +
             peak + " exceeds its limit " + limit + " by " + number(100.0 * -check.margin()) + " % at t = " +
             number(check.time) + " s";
    }
  }
  for (const EndCheck& check : ends) {
    if (!check.holds()) {
      return "joint " + joint_label(*this, check.joint) + " " + std::string(derivative_name(check.order)) + " at the " +
             (check.at_end ? "end" : "start") + " is " + number(check.actual) + ", not " + number(check.required);
    }
  }
  if (const WaypointCheck* worst = worst_waypoint(); worst && worst->residual > position_tolerance) {
    return "joint " + joint_label(*this, worst->joint) + " misses waypoint " + std::to_string(worst->knot + 1) + " by " +
           number(worst->residual);
  }
  if (numeric && !numeric->within_tolerance()) {
    return "the evaluator's error in " + to_string(numeric->scalar) + " exceeds the tolerance";
  }
  return "";
}

std::pair<std::string, std::string> distinguishable(double value, double limit) {
  for (int digits = 4; digits < 17; ++digits) {
    std::string a = significant(value, digits);
    std::string b = significant(limit, digits);
    if (a != b || value == limit) return {std::move(a), std::move(b)};
  }
  return {significant(value, 17), significant(limit, 17)};
}

SafetyExpectations expectations_of(const Task& task) { return {task.limits, task.waypoints, task.boundary}; }

SafetyReport certify(const Profiles& trajectory, const Task& task) {
  return check_safety(trajectory, expectations_of(task));
}

SafetyReport check_safety(const Profiles& trajectory, const SafetyExpectations& expectations,
                          const SafetyTolerances& tolerances, const std::optional<VerifyReport>& numeric) {
  SafetyReport report;
  for (int j = 0; j < trajectory.joint_count(); ++j) report.joint_names.emplace_back(trajectory.joint_name(j));
  report.position_tolerance = tolerances.position;
  report.numeric = numeric;
  report.metrics = analyze(trajectory);
  const Metrics& metrics = report.metrics;
  const int n = trajectory.joint_count();
  const double T = trajectory.duration();

  if (expectations.limits) {
    for (int j = 0; j < n; ++j) {
      for (int order = 1; order <= 3; ++order) {
        const Peak& peak = metrics.joints[static_cast<std::size_t>(j)].peak_of_order(order);
        report.limits.push_back({.joint = j,
                                 .order = order,
                                 .peak = peak.value,
                                 .time = peak.time,
                                 .limit = expectations.limits->of_order(order)[static_cast<std::size_t>(j)],
                                 .numeric_error = numeric ? numeric->max_error[order] : 0.0});
      }
    }
  }

  if (expectations.boundary) {
    for (int j = 0; j < n; ++j) {
      for (const bool at_end : {false, true}) {
        const EndConditions& end = at_end ? expectations.boundary->end : expectations.boundary->start;
        for (int order = 1; order <= 3; ++order) {
          const std::optional<JointValues>& required = end.of_order(order);
          if (!required) continue;
          // The scale a deviation is judged on: the limit, or the motion's own peak.
          double scale = expectations.limits
                             ? expectations.limits->of_order(order)[static_cast<std::size_t>(j)]
                             : metrics.joints[static_cast<std::size_t>(j)].peak_of_order(order).value;
          scale = std::max(scale, 1e-9);
          report.ends.push_back({.joint = j,
                                 .at_end = at_end,
                                 .order = order,
                                 .required = (*required)[j],
                                 .actual = trajectory.derivative(j, order, at_end ? T : 0.0),
                                 .tolerance = tolerances.derivative * scale});
        }
      }
    }
  }

  if (expectations.waypoints) {
    const Eigen::MatrixXd& waypoints = *expectations.waypoints;
    for (Eigen::Index i = 0; i < waypoints.rows(); ++i) {
      const double x = trajectory.knot_times()[static_cast<std::size_t>(i)];
      for (int j = 0; j < n; ++j) {
        report.waypoints.push_back(
            {.joint = j, .knot = static_cast<int>(i), .residual = std::abs(trajectory.derivative(j, 0, x) - waypoints(i, j))});
      }
    }
  }
  return report;
}

}  // namespace mqrbf::planner
