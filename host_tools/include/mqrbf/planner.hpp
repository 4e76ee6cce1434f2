#pragma once
// Everything of the planner component (mqrbf::planner): tasks, interpolation, the
// optimisers, the one safety verdict, sampling and the plan file. With mqrbf::export,
// <mqrbf/export.hpp> adds the trajectory blob. One header per concept below.
//
//   planner::Result<planner::Task> task = planner::load_task("puma560.yaml");
//   planner::Result<planner::Optimized> plan =
//       planner::optimize(*task, planner::Objective::fixed_time(9.0971));
//   planner::certify(plan->trajectory, *task).safe();

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/comparison.hpp"
#include "mqrbf/planner/files.hpp"
#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/pareto.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/ros_export.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/sampling.hpp"
#include "mqrbf/planner/splines.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"
