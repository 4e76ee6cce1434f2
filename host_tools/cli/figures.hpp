#pragma once
// The figures of the paper, drawn by gnuplot (gnuplot.hpp):
// - profiles (Fig. 1/3/5): position, velocity, acceleration and jerk of every joint in
//   four stacked panels, waypoints marked on the position panel, each joint's limits as
//   dashed lines in its colour, the largest |value| of each panel annotated with its
//   time; further plans drawn dotted for comparison;
// - the time–jerk Pareto front (Fig. 4).

#include <string>
#include <string_view>
#include <vector>

#include "gnuplot.hpp"
#include "mqrbf/planner/pareto.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/result.hpp"

namespace mqrbf::cli {

struct LabeledPlan {
  std::string label;  // the key's entry (the file name)
  planner::Plan plan;
};

// plans[0] is the one annotated and whose limits are drawn; every plan must share its units.
planner::Result<bool> render_profiles(const std::vector<LabeledPlan>& plans, const ImageTarget& target);

planner::Result<bool> render_front(const std::vector<planner::FrontPoint>& front, std::string_view task_name,
                                   planner::Units units, const ImageTarget& target);

}  // namespace mqrbf::cli
