// One SLSQP solve of the PUMA task (Tables 4–5) per mode and form, and one NSGA-II
// front with the paper's settings. A Python/SciPy SLSQP with sampled constraints and
// numerical gradients takes about a second on this machine.
//   build/bin/mqrbf_bench_planning
#include <benchmark/benchmark.h>

#include "bench_support.hpp"

#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/pareto.hpp"

namespace {

using namespace mqrbf::planner;

using mqrbf::bench::puma;

void Solve(benchmark::State& state, Form form, Objective objective) {
  const Task task = puma(form);
  int evaluations = 0;
  for (auto _ : state) {
    Result<Optimized> result = optimize(task, objective);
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

BENCHMARK_CAPTURE(Solve, total_time_hermite, Form::hermite, kTotalTime)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Solve, total_time_paper, Form::paper, kTotalTime)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Solve, min_time_hermite, Form::hermite, kMinTime)->Unit(benchmark::kMillisecond);
BENCHMARK(Front)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
