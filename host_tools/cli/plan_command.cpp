#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/trajectory.hpp"
#include "task_options.hpp"

namespace mqrbf::cli {
namespace {

struct PlanOptions {
  std::string task_path;
  TaskOverrides overrides;
  bool as_given = false;
  std::string output;
};

int run(const PlanOptions& options) {
  planner::Result<planner::Task> task = load_task_with_overrides(options.task_path, options.overrides);
  if (!task) {
    return report_error(task.error().message, kExitBadInput);
  }
  if (!options.as_given) {
    return report_error("plan: choose a mode (--as-given)", kExitBadInput);
  }
  if (task->intervals.empty()) {
    return report_error(task->source + ": intervals: missing; --as-given needs h_1 … h_" +
                            std::to_string(task->knot_count() - 1) + " in the task or with --intervals",
                        kExitBadInput);
  }
  planner::Result<planner::Trajectory> trajectory = planner::interpolate(*task);
  if (!trajectory) {
    return report_error(task->source + ": " + trajectory.error().message, kExitRejected);
  }
  const planner::Plan plan = planner::make_plan(*task, std::move(trajectory).value());
  const std::string text = planner::plan_to_json(plan);
  if (options.output.empty() || options.output == "-") {
    std::cout << text;
    return kExitOk;
  }
  if (const auto written = planner::write_file_atomically(options.output, text); !written) {
    return report_error(written.error().message, kExitBadInput);
  }
  return kExitOk;
}

}  // namespace

Runner add_plan_command(CLI::App& app) {
  auto options = std::make_shared<PlanOptions>();
  CLI::App* command = app.add_subcommand("plan", "Plan a trajectory for a task and write PLAN.json");
  command->footer("Example:\n  mqrbf plan examples/puma560.yaml --as-given -o puma.plan.json");
  command->add_option("task", options->task_path, "Task file (YAML)")->required();
  add_task_override_options(*command, options->overrides);
  command->add_flag("--as-given", options->as_given, "Use the task's intervals and sigma as they are (no optimisation)");
  command->add_option("-o,--output", options->output, "Output PLAN.json (default: stdout)");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
