// One SLSQP solve of the PUMA task (Tables 4–5) per mode and form; minimum time also
// with its polish (the library's default, 1 start) and both modes as `mqrbf plan` runs
// them (4 starts); and one NSGA-II front with the paper's settings. A Python/SciPy
// SLSQP with sampled constraints and numerical gradients takes about a second here.
//   build/bin/mqrbf_bench_planning
#include <benchmark/benchmark.h>

#include "bench_support.hpp"

#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/pareto.hpp"

namespace {

using namespace mqrbf::planner;

using mqrbf::bench::puma;

void Solve(benchmark::State& state, Form form, Objective objective, OptimizeOptions options) {
  const Task task = puma(form);
  int evaluations = 0;
  for (auto _ : state) {
    Result<Optimized> result = optimize(task, objective, options);
    if (!result) {
      state.SkipWithError(result.error().message.c_str());
      return;
    }
    evaluations = result->report.evaluations;
    benchmark::DoNotOptimize(result);
  }
  state.counters["evaluations"] = evaluations;
}

void Front(benchmark::State& state) {
  const Task task = puma(Form::hermite);
  for (auto _ : state) {
    Result<std::vector<FrontPoint>> front = pareto_front(task);
    benchmark::DoNotOptimize(front);
  }
}

const Objective kTotalTime{Objective::Mode::total_time, 0.0, 1.0, 9.0971};
const Objective kMinTime{Objective::Mode::min_time, 1.0, 0.0, 0.0};

// One SLSQP run: the library's defaults (1 start) and, for minimum time, no polish.
OptimizeOptions one_solve() {
  OptimizeOptions options;
  options.polish_evaluations = 0;
  return options;
}
// What `mqrbf plan` runs: 4 starts, and for minimum time the polish after them.
OptimizeOptions as_the_cli() {
  OptimizeOptions options;
  options.starts = 4;
  return options;
}

BENCHMARK_CAPTURE(Solve, total_time_hermite, Form::hermite, kTotalTime, OptimizeOptions{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Solve, total_time_paper, Form::paper, kTotalTime, OptimizeOptions{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Solve, min_time_hermite_one_solve, Form::hermite, kMinTime, one_solve())->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Solve, min_time_hermite, Form::hermite, kMinTime, OptimizeOptions{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Solve, total_time_hermite_as_the_cli, Form::hermite, kTotalTime, as_the_cli())->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Solve, min_time_hermite_as_the_cli, Form::hermite, kMinTime, as_the_cli())->Unit(benchmark::kMillisecond);
BENCHMARK(Front)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
