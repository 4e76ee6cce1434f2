#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"
#include "report.hpp"

namespace mqrbf::cli {
namespace {

struct AnalyzeOptions {
  std::string task_path;
  std::string kernel;
  std::string form;
  std::vector<double> sigma;
  std::vector<double> intervals;
  std::optional<double> delta;
  bool json = false;
};

// Command-line values override the task file; they are checked as strictly as the file.
std::optional<std::string> apply_overrides(const AnalyzeOptions& options, planner::Task& task) {
  if (!options.kernel.empty()) {
    const auto kernel = planner::parse_kernel(options.kernel);
    if (!kernel) return "--kernel: unknown kernel '" + options.kernel + "' (expected mq, ga, imq or iq)";
    task.interpolation.kernel = *kernel;
  }
  if (!options.form.empty()) {
    const auto form = planner::parse_form(options.form);
    if (!form) return "--form: unknown form '" + options.form + "' (expected paper or hermite)";
    task.interpolation.form = *form;
  }
  if (options.delta) {
    if (!(*options.delta > 0.0 && 3.0 * *options.delta < 0.5)) return "--delta: must lie in (0, 1/6)";
    task.interpolation.delta = *options.delta;
  }
  if (!options.sigma.empty()) {
    const auto n = static_cast<std::size_t>(task.joint_count());
    if (options.sigma.size() != 1 && options.sigma.size() != n) {
      return "--sigma: expected 1 or " + std::to_string(n) + " values, got " + std::to_string(options.sigma.size());
    }
    for (double s : options.sigma) {
      if (!(s > 0.0) || !std::isfinite(s)) return "--sigma: every value must be positive and finite";
    }
    task.sigma = options.sigma.size() == 1 ? std::vector<double>(n, options.sigma[0]) : options.sigma;
  }
  if (!options.intervals.empty()) {
    const auto expected = static_cast<std::size_t>(task.knot_count() - 1);
    if (options.intervals.size() != expected) {
      return "--intervals: expected " + std::to_string(expected) + " values (one per pair of waypoints), got " +
             std::to_string(options.intervals.size());
    }
    for (double h : options.intervals) {
      if (!(h > 0.0) || !std::isfinite(h)) return "--intervals: every interval must be positive and finite";
    }
    task.intervals = options.intervals;
  }
  return std::nullopt;
}

int run(const AnalyzeOptions& options) {
  planner::Result<planner::Task> task = planner::load_task(options.task_path);
  if (!task) {
    return report_error(task.error().message, kExitBadInput);
  }
  if (const auto problem = apply_overrides(options, *task)) {
    return report_error(*problem, kExitBadInput);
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
  // Build the whole output first: a failure never leaves half a report on stdout.
  std::ostringstream out;
  if (options.json) {
    out << metrics_json(metrics, *trajectory).dump(2) << "\n";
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
  command->add_option("--kernel", options->kernel, "Kernel: mq, ga, imq or iq (overrides the task)");
  command->add_option("--form", options->form, "Formulation: paper or hermite (overrides the task)");
  command->add_option("--sigma", options->sigma, "Shape parameter: one value, or one per joint (comma-separated)")
      ->delimiter(',');
  command->add_option("--intervals", options->intervals, "Time intervals h_1,...,h_{m-1} in seconds")->delimiter(',');
  command->add_option("--delta", options->delta, "Paper form: virtual-centre spacing (Eq. 21)");
  command->add_flag("--json", options->json, "Print one JSON object instead of the table");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
