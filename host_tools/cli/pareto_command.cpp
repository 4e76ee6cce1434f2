#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "figures.hpp"
#include "mqrbf/planner/pareto.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "progress.hpp"
#include "task_options.hpp"

namespace mqrbf::cli {
namespace {

struct ParetoCommandOptions {
  std::string task_path;
  TaskOverrides overrides;
  planner::ParetoOptions pareto;
  std::optional<double> mutation_probability;
  std::string output;
  std::string plot;  // Fig. 4: the front as an image
  FrontFigure figure;
  bool quiet = false;
};

int run(ParetoCommandOptions& options) {
  // Both outputs before the long run: a typo in a path costs no NSGA-II.
  for (const std::string* path : {&options.output, &options.plot}) {
    if (const int writable = check_output(*path); writable != kExitOk) return writable;
  }
  planner::Result<planner::Task> task = load_task_with_overrides(options.task_path, options.overrides, "mqrbf pareto");
  if (!task) {
    return report_error(task.error().message, kExitBadInput);
  }
  if (!task->limits) {
    return report_error(task->source + ": limits: missing; the front needs velocity, acceleration and jerk limits",
                        kExitBadInput);
  }
  if (options.pareto.population < 8 || options.pareto.population % 4 != 0) {
    return report_error("--population: must be a multiple of 4, at least 8", kExitBadInput);
  }
  std::optional<ImageTarget> plot;  // checked before the long run, drawn before the CSV is written
  if (!options.plot.empty()) {
    const planner::Result<ImageFormat> format = image_format_of(options.plot, "--plot");
    if (!format) return report_error(format.error().message, kExitBadInput);
    plot = ImageTarget{options.plot, *format, {1200, 800}, {}};
  }
  options.pareto.mutation_probability = options.mutation_probability;
  Progress progress("NSGA-II", options.quiet);
  options.pareto.progress = [&](int done, int total) { progress.update(done, total); };
  const planner::Result<std::vector<planner::FrontPoint>> front = planner::pareto_front(*task, options.pareto);
  progress.finish();  // the summary or the error starts a line of its own
  if (!front) {
    return report_error(task->source + ": " + front.error().message, kExitRejected);
  }
  if (plot) {
    if (const auto drawn = render_front(*front, *task, options.figure, *plot); !drawn) {
      return report_error(drawn.error().message, kExitBadInput);
    }
  }
  if (const int written = write_output(options.output, planner::front_to_csv(*task, *front)); written != kExitOk) {
    return written;
  }
  if (!options.quiet) {
    std::cerr << "mqrbf: " << front->size() << " front points, T = " << front->front().duration << " … "
              << front->back().duration << " s, JM = " << front->front().jerk_index << " … "
              << front->back().jerk_index << "\n";
  }
  return kExitOk;
}

}  // namespace

Runner add_pareto_command(CLI::App& app) {
  auto options = std::make_shared<ParetoCommandOptions>();
  CLI::App* command = app.add_subcommand("pareto", "The time-jerk Pareto front by NSGA-II, as CSV");
  command->footer(
      "Defaults are the paper's settings (population 100, 80 generations, crossover and mutation\n"
      "distribution indices 20 and 100, mutation probability 1/number of variables).\n"
      "Examples:\n"
      "  mqrbf pareto examples/puma560.yaml --seed 7 -o front.csv\n"
      "  mqrbf plan examples/puma560.yaml --front front.csv --front-time 10 -o plan.json");
  command->add_option("task", options->task_path, "Task file (YAML)")->required();
  add_task_override_options(*command, options->overrides);
  command->add_option("--population", options->pareto.population, "Population size (a multiple of 4)")
      ->capture_default_str();
  command->add_option("--generations", options->pareto.generations, "Generations")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--seed", options->pareto.seed, "Random seed (fixed by default: runs repeat)");
  command->add_option("--mutation-probability", options->mutation_probability, "Default 1/number of variables")
      ->check(CLI::Range(0.0, 1.0));
  command->add_flag("--polish", options->pareto.polish, "Polish each front point with SLSQP at its total time");
  command->add_option("-o,--output", options->output, "Output CSV (default: stdout)");
  command->add_option("--plot", options->plot, "Also draw the front (JM over T) as .png or .svg, through gnuplot");
  command->add_flag("--plot-all", options->figure.all_points,
                    "--plot: every front point (default: up to where JM falls to a tenth of its largest value)");
  command->add_flag("-q,--quiet", options->quiet, "No progress bar, no summary");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
