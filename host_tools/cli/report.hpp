#pragma once
// How analysis results are shown to people (planner::metrics_to_json is for programs).

#include <ostream>
#include <string>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::cli {

void print_metrics_table(std::ostream& out, const planner::Task& task, const planner::Trajectory& trajectory,
                         const planner::Metrics& metrics);

}  // namespace mqrbf::cli
