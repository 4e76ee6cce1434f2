// Building a 6-joint PUMA trajectory (m = 4) in both forms, and evaluating q, q', q'',
// q''' of all joints at one time. The paper's MATLAB build took 6.61 ms.
//   build/bin/mqrbf_bench_interpolation
#include <benchmark/benchmark.h>

#include "bench_support.hpp"

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace {

using namespace mqrbf::planner;

using mqrbf::bench::puma;

void BuildTrajectory(benchmark::State& state, Form form) {
  const Task task = puma(form);
  for (auto _ : state) {
    Result<Trajectory> trajectory = interpolate(task);
    benchmark::DoNotOptimize(trajectory);
  }
}

void SampleAllJoints(benchmark::State& state, Form form) {
  const Result<Trajectory> trajectory = interpolate(puma(form));
  double t = 0.0;
  for (auto _ : state) {
    State sample = trajectory->at_time(t);
    benchmark::DoNotOptimize(sample);
    t = t < 9.0 ? t + 0.001 : 0.0;
  }
}

void AnalyzeTrajectory(benchmark::State& state, Form form) {
  const Result<Trajectory> trajectory = interpolate(puma(form));
  for (auto _ : state) {
    Metrics metrics = analyze(*trajectory);
    benchmark::DoNotOptimize(metrics);
  }
}

BENCHMARK_CAPTURE(BuildTrajectory, hermite, Form::hermite);
BENCHMARK_CAPTURE(BuildTrajectory, paper, Form::paper);
BENCHMARK_CAPTURE(SampleAllJoints, hermite, Form::hermite);
BENCHMARK_CAPTURE(SampleAllJoints, paper, Form::paper);
BENCHMARK_CAPTURE(AnalyzeTrajectory, hermite, Form::hermite)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
