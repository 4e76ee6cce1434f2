// Plans the paper's PUMA 560 motion from code, without a task file: four waypoints,
// the joint limits, a fixed total time; then samples the result at 1 kHz as a
// controller would. Build: part of the default build (bin/mqrbf_plan_from_code).
//
// The three lines that matter:
//   planner::Result<planner::Optimized> plan = planner::optimize(task, objective);
//   planner::Result<planner::Samples> samples = planner::sample(plan->trajectory, 1000.0);
//   samples->values[planner::kPosition](i, joint)

#include <cstdio>

#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/sampling.hpp"

namespace planner = mqrbf::planner;

int main() {
  planner::Task task;
  task.name = "PUMA 560 from code";
  task.units = planner::Units::deg;
  task.joints = {"q1", "q2", "q3", "q4", "q5", "q6"};
  task.waypoints.resize(4, 6);
  task.waypoints << -10, 20, 15, 150, 30, 120,  //
      60, 50, 100, 100, 110, 60,                //
      20, 120, -10, 40, 90, 100,                //
      55, 35, 30, 10, 70, 25;
  task.limits = planner::Limits{{100, 95, 100, 150, 130, 110},  // deg/s
                                {60, 60, 75, 70, 90, 80},       // deg/s^2
                                {60, 66, 85, 70, 75, 70}};      // deg/s^3
  // Least jerk (JM) at T = 9.0971 s; boundary: rest at both ends (the defaults).
  const planner::Objective objective = planner::Objective::fixed_time(9.0971);

  const planner::Result<planner::Optimized> plan = planner::optimize(task, objective);
  if (!plan) {
    std::fprintf(stderr, "plan_from_code: %s\n", plan.error().message.c_str());
    return 1;
  }
  const planner::Result<planner::Samples> samples = planner::sample(plan->trajectory, 1000.0);
  if (!samples) {
    std::fprintf(stderr, "plan_from_code: %s\n", samples.error().message.c_str());
    return 1;
  }

  std::printf("planned: T = %.4f s, %s: %s\n", plan->trajectory.duration(), plan->report.method.c_str(),
              plan->report.status.c_str());
  std::printf("samples: %d at %.0f Hz\n", samples->count(), samples->rate);
  // The position every 1.5 s, then at T itself (the trajectory, not the grid).
  const auto print_row = [&](double t) {
    std::printf("t = %7.4f s  q =", t);
    for (int j = 0; j < plan->trajectory.joint_count(); ++j) std::printf(" %9.4f", plan->trajectory.derivative(j, 0, t));
    std::printf("\n");
  };
  for (int i = 0; i < samples->count(); i += 1500) print_row(samples->time[static_cast<std::size_t>(i)]);
  print_row(plan->trajectory.duration());
  return 0;
}
