#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <sstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "input_kind.hpp"
#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/pareto.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/text_format.hpp"
#include "mqrbf/planner/trajectory.hpp"
#include "progress.hpp"
#include "task_options.hpp"
#include "units.hpp"

namespace mqrbf::cli {
namespace {

struct PlanOptions {
  std::string task_path;
  TaskOverrides overrides;
  bool as_given = false;
  std::string total_time;  // durations (units.hpp): 9.0971, 9.0971s
  std::vector<double> weights;
  bool min_time = false;
  std::string front;  // pick a point of an NSGA-II front instead of optimising
  std::string front_time;
  int max_evaluations = planner::OptimizeOptions{}.max_evaluations;
  int starts = 4;  // SLSQP is local: a few seeded starts find the better valleys (PUMA fixed T: 173.2 → 172.6)
  std::optional<std::uint64_t> seed;  // only with random starts: refused where it would change nothing
  std::string output;
  bool quiet = false;
};

// Command-line modes override the task's objective; at most one may be given.
std::optional<std::string> choose_objective(const PlanOptions& options, planner::Objective& objective) {
  const int modes = (options.total_time.empty() ? 0 : 1) + (options.weights.empty() ? 0 : 1) +
                    (options.min_time ? 1 : 0) + (options.as_given ? 1 : 0) + (options.front.empty() ? 0 : 1);
  if (modes > 1) return "--as-given, --front, --total-time, --weights and --min-time exclude one another";
  if (options.front.empty() != options.front_time.empty()) return "--front and --front-time go together";
  if (!options.total_time.empty()) {
    const planner::Result<double> total_time = parse_seconds(options.total_time, "--total-time");
    if (!total_time) return total_time.error().message;
    objective = {planner::Objective::Mode::total_time, 0.0, 1.0, *total_time};
  } else if (!options.weights.empty()) {
    if (options.weights.size() != 2 || options.weights[0] < 0.0 || options.weights[1] < 0.0 ||
        options.weights[0] + options.weights[1] == 0.0) {
      return "--weights: expected K_T,K_J, two non-negative numbers not both zero";
    }
    objective = {planner::Objective::Mode::weighted, options.weights[0], options.weights[1], 0.0};
  } else if (options.min_time) {
    objective = {planner::Objective::Mode::min_time, 1.0, 0.0, 0.0};
  }
  return std::nullopt;
}

// The one verdict (safety.hpp) on whatever is about to be written: a plan over its
// task's limits is refused (exit 1, nothing written), whichever mode made it.
std::optional<std::string> refusal(const planner::Task& task, const planner::Trajectory& trajectory,
                                   const std::string& mode) {
  if (!task.limits) return std::nullopt;
  const planner::SafetyReport report = planner::certify(trajectory, task);
  if (report.safe()) return std::nullopt;
  return task.source + ": " + mode + ": not safe to run, nothing written: " + report.first_failure();
}

void print_binding_limit(const planner::Task& task, const planner::Trajectory& trajectory) {
  if (!task.limits) return;
  const planner::SafetyReport verdict = planner::certify(trajectory, task);
  if (const planner::LimitCheck* tight = verdict.tightest_limit()) {
    std::cerr << "mqrbf: binding limit: "
              << planner::escape::for_message(task.joints[static_cast<std::size_t>(tight->joint)]) << " "
              << planner::derivative_name(tight->order) << " at "
              << planner::significant(100.0 * (1.0 - tight->margin()), 8) << " % of its limit\n";
  }
}

// "infeasible" at a fixed T says what T would do, when one minimum-time run (a single
// SLSQP start, about as long as the failed run) finds it.
std::string shortest_feasible_hint(const planner::Task& task, const planner::Objective& objective,
                                   const planner::OptimizeOptions& failed) {
  if (objective.mode != planner::Objective::Mode::total_time) return "";
  planner::OptimizeOptions options = failed;
  options.starts = 1;
  options.progress = nullptr;
  const planner::Result<planner::Optimized> fastest =
      planner::optimize(task, {planner::Objective::Mode::min_time, 1.0, 0.0, 0.0}, options);
  if (!fastest) return "";
  const double t = fastest->trajectory.duration();
  if (t > objective.total_time) {
    return "; the shortest T found within every limit is " + planner::significant(t, 6) + " s (--min-time)";
  }
  return "; T = " + planner::significant(t, 6) + " s meets every limit (--min-time): more --starts may find one at " +
         planner::significant(objective.total_time, 6) + " s";
}

int run(const PlanOptions& options) {
  if (const int writable = check_output(options.output); writable != kExitOk) return writable;  // before optimising
  planner::Result<planner::Task> task = load_task_with_overrides(options.task_path, options.overrides, "mqrbf plan");
  if (!task) {
    return report_error(task.error().message, kExitBadInput);
  }
  planner::Objective objective = task->objective;
  if (const auto problem = choose_objective(options, objective)) {
    return report_error(*problem, kExitBadInput);
  }
  if (options.starts < 1) return report_error("--starts: must be at least 1", kExitBadInput);
  if (options.seed && (options.starts == 1 || options.as_given || !options.front.empty())) {
    return report_error(
        "--seed: draws the random starts of SLSQP; it changes nothing with --starts 1, --as-given or --front",
        kExitBadInput);
  }

  std::optional<planner::Plan> plan;
  if (!options.front.empty()) {
    const planner::Result<double> front_time = parse_seconds(options.front_time, "--front-time");
    if (!front_time) return report_error(front_time.error().message, kExitBadInput);
    const planner::Result<std::vector<std::byte>> text =
        read_input(options.front, {InputKind::front}, "mqrbf plan --front");
    if (!text) return report_error(text.error().message, kExitBadInput);
    const planner::Result<std::vector<planner::FrontPoint>> front =
        planner::parse_front_csv(text_of(*text), options.front, *task);
    if (!front) return report_error(front.error().message, kExitBadInput);
    const planner::FrontPoint& point = planner::nearest_on_front(*front, *front_time);
    task->intervals = point.parameters.intervals;
    task->sigma = point.parameters.sigma;
    planner::Result<planner::Trajectory> trajectory = planner::interpolate(*task);
    if (!trajectory) return report_error(task->source + ": " + trajectory.error().message, kExitRejected);
    if (const auto refused = refusal(*task, *trajectory, "--front")) return report_error(*refused, kExitRejected);
    const auto index = static_cast<std::size_t>(&point - front->data());
    planner::SolverReport report;
    report.method = "nsga2";
    report.status = "front point " + std::to_string(index + 1) + " of " + std::to_string(front->size()) + " in " +
                    planner::path_for_message(options.front) + ", T nearest " + planner::significant(*front_time, 8) +
                    " s";
    report.objective = point.jerk_index;  // NSGA-II's second objective; the first, T, is the plan's own
    plan = planner::make_plan(*task, std::move(trajectory).value(), report);
    if (!options.quiet) {
      std::cerr << "mqrbf: --front: point " << index + 1 << " of " << front->size()
                << " (T = " << planner::significant(plan->metrics.duration, 8)
                << " s, JM = " << planner::significant(plan->metrics.jerk_index, 8) << ", nearest --front-time "
                << planner::significant(*front_time, 8)
                << " s): its intervals and sigma as they are, no optimisation\n";
      print_binding_limit(*task, plan->trajectory);
    }
  } else if (options.as_given) {
    if (task->intervals.empty()) {
      return report_error(task->source + ": intervals: missing; --as-given needs h_1 … h_" +
                              std::to_string(task->knot_count() - 1) + " in the task or with --intervals",
                          kExitBadInput);
    }
    planner::Result<planner::Trajectory> trajectory = planner::interpolate(*task);
    if (!trajectory) {
      return report_error(task->source + ": " + trajectory.error().message, kExitRejected);
    }
    if (const auto refused = refusal(*task, *trajectory, "--as-given")) return report_error(*refused, kExitRejected);
    plan = planner::make_plan(*task, std::move(trajectory).value());
    if (!options.quiet) {
      std::cerr << "mqrbf: --as-given: the task's intervals and sigma, no optimisation; T = "
                << planner::significant(plan->metrics.duration, 8)
                << " s, JM = " << planner::significant(plan->metrics.jerk_index, 8) << "\n";
      print_binding_limit(*task, plan->trajectory);
    }
  } else {
    if (!task->limits) {
      return report_error(task->source + ": limits: missing; planning needs velocity, acceleration and jerk limits",
                          kExitBadInput);
    }
    planner::OptimizeOptions optimize_options;
    optimize_options.max_evaluations = options.max_evaluations;
    optimize_options.starts = options.starts;
    if (options.seed) optimize_options.seed = *options.seed;
    planner::Result<planner::Optimized> optimized = [&] {
      // A single start takes milliseconds: a bar would only flicker. The bar ends
      // (its line closed) before anything else goes to stderr.
      Progress progress("SLSQP starts", options.quiet || options.starts == 1);
      optimize_options.progress = [&](int done, int total) { progress.update(done, total); };
      return planner::optimize(*task, objective, optimize_options);
    }();
    if (!optimized) {
      const std::string& why = optimized.error().message;
      const std::string hint =
          why.rfind("infeasible", 0) == 0 ? shortest_feasible_hint(*task, objective, optimize_options) : "";
      return report_error(task->source + ": " + why + hint, kExitRejected);
    }
    if (const auto refused = refusal(*task, optimized->trajectory, "plan")) return report_error(*refused, kExitRejected);
    const planner::StartsReport starts = optimized->starts;
    plan = planner::make_plan(*task, std::move(optimized->trajectory), optimized->report);
    if (!options.quiet) {
      const planner::SolverReport& r = plan->solver;
      std::cerr << "mqrbf: " << r.method << ": " << r.status << "; " << r.evaluations << " evaluations, "
                << r.seconds * 1e3 << " ms; T = " << plan->metrics.duration << " s, JM = " << plan->metrics.jerk_index
                << "\n";
      print_binding_limit(*task, plan->trajectory);
      if (starts.starts > 1) {
        std::cerr << "mqrbf: multi-start: " << starts.starts << " starts (seed " << optimize_options.seed << "), "
                  << starts.feasible << " feasible, " << starts.converged << " converged, best from start "
                  << starts.best << "\n";
      }
    }
  }
  return write_output(options.output, planner::plan_to_json(*plan));
}

}  // namespace

Runner add_plan_command(CLI::App& app) {
  auto options = std::make_shared<PlanOptions>();
  CLI::App* command = app.add_subcommand(
      "plan", "Optimise the intervals and shape parameters of a task under its limits, and write PLAN.json");
  command->footer(
      "The mode comes from the task's objective: (default: minimum time) unless a flag chooses one.\n"
      "Examples:\n"
      "  mqrbf plan examples/puma560.yaml --total-time 9.0971 -o puma.plan.json\n"
      "  mqrbf plan examples/puma560.yaml --min-time\n"
      "  mqrbf plan examples/puma560.yaml --weights 1,0.05\n"
      "  mqrbf plan examples/puma560.yaml --total-time 9.0971 --starts 8   # best of 8 SLSQP runs\n"
      "  mqrbf plan examples/puma560.yaml --as-given   # the task's own intervals and sigma");
  command->add_option("task", options->task_path, "Task file (YAML)")->required();
  add_task_override_options(*command, options->overrides);
  command
      ->add_option("--total-time", options->total_time,
                   "Minimise JM with the total time T fixed, a duration (9.0971, 9.0971s)")
      ->type_name("DURATION");
  command->add_option("--weights", options->weights, "Minimise K_T*T + K_J*JM, given as K_T,K_J")->delimiter(',');
  command->add_flag("--min-time", options->min_time, "The shortest T that meets every limit");
  command->add_option("--front", options->front, "Take the parameters from a front written by mqrbf pareto ...");
  command->add_option("--front-time", options->front_time, "... at the front point whose T is nearest this")
      ->type_name("DURATION");
  command->add_flag("--as-given", options->as_given, "Use the task's intervals and sigma as they are (no optimisation)");
  command->add_option("--max-evaluations", options->max_evaluations, "SLSQP evaluation budget")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--starts", options->starts,
                   "SLSQP runs: the usual start, then seeded random ones around it; the best feasible end wins")
      ->capture_default_str();
  command->add_option("--seed", options->seed,
                      "Random seed of the starts after the first (fixed by default: runs repeat); needs --starts > 1");
  command->add_option("-o,--output", options->output, "Output PLAN.json (default: stdout)");
  command->add_flag("-q,--quiet", options->quiet, "No solver summary on stderr");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
