#pragma once
// How analysis results are shown: a table for people, JSON for programs.
// The JSON field names are a contract (analyze --json, and PLAN.json's "metrics").

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::cli {

nlohmann::json metrics_json(const planner::Metrics& metrics, const planner::Trajectory& trajectory);

void print_metrics_table(std::ostream& out, const planner::Task& task, const planner::Trajectory& trajectory,
                         const planner::Metrics& metrics);

// "deg/s^2" and the like: the unit of the k-th derivative in the task's units.
std::string derivative_unit(planner::Units units, int order);

}  // namespace mqrbf::cli
