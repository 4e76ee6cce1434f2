#pragma once
// MQ-RBF against the spline baselines under one optimiser: each method minimises JM at
// the same total time under the same limits, and is measured by the same analysis
// (Table 10 of the paper, but with every method computed here).

#include <optional>
#include <string>
#include <vector>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::planner {

struct ComparisonRow {
  std::string method;          // "MQ-RBF hermite", "MQ-RBF paper", "quintic spline", "cubic spline"
  std::optional<Metrics> metrics;  // empty when the method found no feasible plan
  SolverReport report;
  std::string error;           // why not, when metrics is empty
};

std::vector<ComparisonRow> compare_methods(const Task& task, double total_time);

// Averages over joints, as in Table 10.
struct JointAverages {
  double velocity_max = 0, acceleration_max = 0, jerk_max = 0;
  double velocity_mean = 0, acceleration_mean = 0, jerk_mean = 0;
};
JointAverages average_over_joints(const Metrics& metrics);

}  // namespace mqrbf::planner
