#include "task_options.hpp"

#include <cmath>

#include "input_kind.hpp"
#include "units.hpp"

namespace mqrbf::cli {
namespace {

// Command-line values override the task file; they are checked as strictly as the file.
std::optional<std::string> apply(const TaskOverrides& options, planner::Task& task) {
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
    std::vector<double> intervals;
    for (const std::string& text : options.intervals) {
      const planner::Result<double> h = parse_seconds(text, "--intervals");
      if (!h) return h.error().message;
      intervals.push_back(*h);
    }
    task.intervals = std::move(intervals);
  }
  return std::nullopt;
}
}  // namespace

void add_task_override_options(CLI::App& command, TaskOverrides& overrides) {
  command.add_option("--kernel", overrides.kernel, "Kernel: mq, ga, imq or iq (overrides the task)");
  command.add_option("--form", overrides.form, "Formulation: paper or hermite (overrides the task)");
  command.add_option("--sigma", overrides.sigma, "Shape parameter: one value, or one per joint (comma-separated)")
      ->delimiter(',');
  command
      .add_option("--intervals", overrides.intervals,
                  "Time intervals h_1,...,h_{m-1}, durations (2,2.5 in seconds, or 2s,2500ms)")
      ->type_name("DURATION")
      ->delimiter(',');
  command.add_option("--delta", overrides.delta, "Paper form: virtual-centre spacing (Eq. 21)");
}

planner::Result<planner::Task> load_task_with_overrides(const std::string& path, const TaskOverrides& overrides,
                                                        std::string_view command) {
  planner::Result<planner::Task> task = load_task_for(path, command);
  if (task) {
    if (const auto problem = apply(overrides, *task)) {
      return planner::Error{*problem};
    }
  }
  return task;
}

}  // namespace mqrbf::cli
