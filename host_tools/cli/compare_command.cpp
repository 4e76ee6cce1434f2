#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "mqrbf/planner/comparison.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/sampling.hpp"
#include "mqrbf/planner/text_format.hpp"
#include "report.hpp"
#include "task_options.hpp"
#include "units.hpp"

namespace mqrbf::cli {
namespace {

struct CompareOptions {
  std::string task_path;
  TaskOverrides overrides;
  std::string total_time;  // a duration (units.hpp)
  bool json = false;
};

std::string table(const planner::Task& task, double total_time, const std::vector<planner::ComparisonRow>& rows) {
  std::ostringstream out;
  out << planner::escape::visible(task.name) << ": every method minimises JM at T = " << total_time
      << " s under the same limits (averages over joints, as in Table 10)\n\n";
  out << planner::printf_string("%-16s %8s %8s %8s %8s %8s %8s %9s %9s  %s\n", "method", "V max", "A max", "J max",
                                "V mean", "A mean", "J mean", "T", "JM", "solver");
  for (const planner::ComparisonRow& row : rows) {
    if (!row.metrics) {
      out << row.method << ": " << row.error << "\n";
      continue;
    }
    const planner::JointAverages a = planner::average_over_joints(*row.metrics);
    out << planner::printf_string("%-16s %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %9.4f %9.2f  %d evaluations\n",
                                  row.method.c_str(), a.velocity_max, a.acceleration_max, a.jerk_max, a.velocity_mean,
                                  a.acceleration_mean, a.jerk_mean, row.metrics->duration, row.metrics->jerk_index,
                                  row.report.evaluations);
  }
  out << "units: " << planner::unit_of_order(task.units, 1) << ", " << planner::unit_of_order(task.units, 2) << ", "
      << planner::unit_of_order(task.units, 3) << "\n";
  return out.str();
}

std::string json(double total_time, const std::vector<planner::ComparisonRow>& rows) {
  nlohmann::ordered_json methods = nlohmann::ordered_json::array();
  for (const planner::ComparisonRow& row : rows) {
    nlohmann::ordered_json entry = {{"method", row.method}};
    if (row.metrics) {
      const planner::JointAverages a = planner::average_over_joints(*row.metrics);
      entry["T"] = row.metrics->duration;
      entry["JM"] = row.metrics->jerk_index;
      entry["average_max"] = {{"v", a.velocity_max}, {"a", a.acceleration_max}, {"j", a.jerk_max}};
      entry["average_mean"] = {{"v", a.velocity_mean}, {"a", a.acceleration_mean}, {"j", a.jerk_mean}};
      entry["evaluations"] = row.report.evaluations;
    } else {
      entry["error"] = row.error;
    }
    methods.push_back(std::move(entry));
  }
  return nlohmann::ordered_json{{"total_time", total_time}, {"methods", std::move(methods)}}.dump(2) + "\n";
}

int run(const CompareOptions& options) {
  const planner::Result<double> total_time = parse_seconds(options.total_time, "--total-time");
  if (!total_time) return report_error(total_time.error().message, kExitBadInput);
  planner::Result<planner::Task> task = load_task_with_overrides(options.task_path, options.overrides, "mqrbf compare");
  if (!task) return report_error(task.error().message, kExitBadInput);
  if (!task->limits) {
    return report_error(task->source + ": limits: missing; the comparison needs velocity, acceleration and jerk limits",
                        kExitBadInput);
  }
  const std::vector<planner::ComparisonRow> rows = planner::compare_methods(*task, *total_time);
  std::cout << (options.json ? json(*total_time, rows) : table(*task, *total_time, rows));
  for (const planner::ComparisonRow& row : rows) {
    if (!row.metrics) return kExitRejected;
  }
  return kExitOk;
}

}  // namespace

Runner add_compare_command(CLI::App& app) {
  auto options = std::make_shared<CompareOptions>();
  CLI::App* command = app.add_subcommand(
      "compare", "MQ-RBF (both forms) against quintic and cubic splines, each optimised at the same total time");
  command->footer("Example:\n  mqrbf compare examples/puma560.yaml --total-time 9.0971");
  command->add_option("task", options->task_path, "Task file (YAML)")->required();
  add_task_override_options(*command, options->overrides);
  command->add_option("--total-time", options->total_time, "The common total time T, a duration (9.0971, 9.0971s)")
      ->type_name("DURATION")
      ->required();
  command->add_flag("--json", options->json, "Print one JSON object instead of the table");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
