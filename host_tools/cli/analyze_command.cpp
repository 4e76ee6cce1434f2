#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"
#include "report.hpp"
#include "task_options.hpp"

namespace mqrbf::cli {
namespace {

struct AnalyzeOptions {
  std::string task_path;
  TaskOverrides overrides;
  bool json = false;
};

int run(const AnalyzeOptions& options) {
  planner::Result<planner::Task> task = load_task_with_overrides(options.task_path, options.overrides, "mqrbf analyze");
  if (!task) {
    return report_error(task.error().message, kExitBadInput);
  }
  if (task->intervals.empty()) {
    return report_error(task->source + ": intervals: missing; give h_1 … h_" + std::to_string(task->knot_count() - 1) +
                            " in the task or with --intervals",
                        kExitBadInput);
  }
  const planner::Result<planner::Trajectory> trajectory = planner::interpolate(*task);
  if (!trajectory) {
    return report_error(task->source + ": " + trajectory.error().message, kExitRejected);
  }
  const planner::Metrics metrics = planner::analyze(*trajectory);
  if (const planner::Result<bool> finite = planner::check_finite(metrics); !finite) {
    return report_error(task->source + ": " + finite.error().message, kExitRejected);
  }
  // Build the whole output first: a failure never leaves half a report on stdout.
  std::ostringstream out;
  if (options.json) {
    out << planner::metrics_to_json(metrics, *trajectory) << "\n";
  } else {
    print_metrics_table(out, *task, *trajectory, metrics);
  }
  std::cout << out.str();
  return kExitOk;
}

}  // namespace

Runner add_analyze_command(CLI::App& app) {
  auto options = std::make_shared<AnalyzeOptions>();
  CLI::App* command = app.add_subcommand("analyze", "Build the trajectory of a task as given (no optimisation) and "
                                                    "print its kinematic metrics per joint");
  command->footer("Example:\n  mqrbf analyze examples/puma560.yaml\n"
                  "  mqrbf analyze examples/single_link.yaml --kernel ga --json");
  command->add_option("task", options->task_path, "Task file (YAML)")->required();
  add_task_override_options(*command, options->overrides);
  command->add_flag("--json", options->json, "Print one JSON object instead of the table");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
