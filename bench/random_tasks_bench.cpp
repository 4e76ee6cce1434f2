// The randomised planning benchmark (issue 11): seeded random tasks (tests/random_tasks.hpp:
// 1–7 joints, 2–10 waypoints, random limits and end conditions, every kernel, both forms,
// a third in radians), each planned in minimum time (4 starts of seed 1, as `mqrbf plan`)
// and at a fixed T above it, and the answers checked:
//   planned      share of tasks --min-time plans (the rest say why: infeasible, …)
//   certified    share of the plans the shared verdict passes (must be 100 %), and the
//                worst peak / limit found by dense sampling (independent of the verdict)
//   optimal      share of min-time plans that no probe beats by ≥ 0.5 %: a fixed-T
//                plan at 0.995·T (default start), the same with 4 starts of another
//                seed (2), a min-time plan with 4 starts of seed 2 (other random starts
//                than the plan's), or the plan compressed in time by 0.5 %; each
//                probe's wins are counted
//   fixed T      plans at 1.1·T_min, where a plan is known to exist (false infeasible)
//   units        the same task in degrees and in radians: same T to 1e-6
//   time         min-time and fixed-T solve time, median and p95
// A program that prints a table, not a Google Benchmark: it measures answers.
//
//   mqrbf_bench_random_tasks [tasks=600] [seed=11] [first=0]   (tasks first … first+tasks−1)
// MQRBF_BENCH_VERBOSE=1 lists the failures and beaten plans; MQRBF_BENCH_TASKS=1 prints
// one line per task (T, evaluations, time, the seed-2 min-time T / T) for comparing runs
// task by task; MQRBF_BENCH_QUICK=1 skips the two 4-start probes (the slow part).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "../tests/random_tasks.hpp"
#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/safety.hpp"

namespace {

using namespace mqrbf;
using planner::Objective;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))];
}

bool safe(const planner::Task& task, const planner::Trajectory& trajectory) {
  return planner::certify(trajectory, task).safe();
}

// Every angle-carrying field of the task times `factor`, now in `units`.
planner::Task converted(planner::Task task, planner::Units units, double factor) {
  task.units = units;
  task.waypoints *= factor;
  for (auto* list : {&task.limits->velocity, &task.limits->acceleration, &task.limits->jerk}) {
    for (double& x : *list) x *= factor;
  }
  for (planner::EndConditions* end : {&task.boundary.start, &task.boundary.end}) {
    for (auto* x : {&end->velocity, &end->acceleration, &end->jerk}) {
      if (*x) **x *= factor;
    }
  }
  return task;
}

planner::Task in_degrees(planner::Task task) {
  if (task.units == planner::Units::deg) return task;
  return converted(std::move(task), planner::Units::deg, 180.0 / std::numbers::pi);
}

planner::Task in_radians(planner::Task task) {
  return converted(in_degrees(std::move(task)), planner::Units::rad, std::numbers::pi / 180.0);
}

// "null" when time scaling is exact (every prescribed end value 0), else "moving".
std::string ends_kind(const planner::Task& task) {
  for (const planner::EndConditions* end : {&task.boundary.start, &task.boundary.end}) {
    for (const auto* x : {&end->velocity, &end->acceleration, &end->jerk}) {
      if (*x && **x != 0.0) return "moving";
    }
  }
  return "null";
}

constexpr int kProbes = 4;
constexpr const char* kProbeNames[kProbes] = {"fixed T at 0.995 T", "fixed T at 0.995 T (4 starts, seed 2)",
                                              "min-time (4 starts, seed 2)", "compression by 0.5 %"};

}  // namespace

int main(int argc, char** argv) {
  const int tasks = argc > 1 ? std::atoi(argv[1]) : 600;
  const std::uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 11;
  const int first = argc > 3 ? std::atoi(argv[3]) : 0;
  // Min-time plans as `mqrbf plan --min-time` makes them: 4 starts of seed 1
  // (MQRBF_BENCH_STARTS overrides the count).
  planner::OptimizeOptions planning;
  planning.starts = std::getenv("MQRBF_BENCH_STARTS") != nullptr ? std::atoi(std::getenv("MQRBF_BENCH_STARTS")) : 4;
  int planned = 0, certified = 0, optimal = 0, ill_conditioned = 0, infeasible = 0, budget_cut = 0;
  int beaten_by[kProbes] = {};
  int fixed_tried = 0, fixed_planned = 0, fixed_certified = 0;
  int units_tried = 0, units_agree = 0;
  double worst_sampled = 0.0, worst_difference = 0.0;
  std::vector<double> min_time_seconds, fixed_seconds, min_time_evaluations;
  std::vector<std::string> failures;
  for (int index = first; index < first + tasks; ++index) {
    const planner::Task task = testing::random_task(seed, index);
    auto started = std::chrono::steady_clock::now();
    const planner::Result<planner::Optimized> fastest =
        planner::optimize(task, Objective{Objective::Mode::min_time, 1.0, 0.0, 0.0}, planning);
    min_time_seconds.push_back(seconds_since(started));
    if (!fastest) {
      const std::string& why = fastest.error().message;
      if (why.find("ill-conditioned") != std::string::npos || why.find("singular") != std::string::npos) {
        ++ill_conditioned;
      } else {
        ++infeasible;
      }
      failures.push_back(task.source + ": " + why);
      continue;
    }
    ++planned;
    min_time_evaluations.push_back(fastest->report.evaluations);
    if (fastest->report.status.find("evaluation budget") != std::string::npos) ++budget_cut;
    const double T = fastest->trajectory.duration();
    if (safe(task, fastest->trajectory)) ++certified;
    else failures.push_back(task.source + ": min-time plan fails the verdict");
    const testing::IndependentCheck check = testing::check_independently(fastest->trajectory, *task.limits);
    worst_sampled = std::max(worst_sampled, check.worst_ratio);
    worst_difference = std::max(worst_difference, check.worst_difference);

    // Probes: a fixed-T plan 0.5 % shorter from the default start and from 4 starts of
    // another seed, a min-time plan from 4 starts of that seed, and the plan itself
    // compressed by 0.5 %.
    planner::OptimizeOptions other_seed;
    other_seed.starts = 4;
    other_seed.seed = 2;
    const Objective shorter_T{Objective::Mode::total_time, 0.0, 1.0, 0.995 * T};
    const planner::Result<planner::Optimized> shorter = planner::optimize(task, shorter_T);
    const bool quick = std::getenv("MQRBF_BENCH_QUICK") != nullptr;
    const planner::Result<planner::Optimized> shorter_seeded =
        quick ? planner::Result<planner::Optimized>(planner::Error{"skipped"}) : planner::optimize(task, shorter_T, other_seed);
    const planner::Result<planner::Optimized> seeded =
        quick ? planner::Result<planner::Optimized>(planner::Error{"skipped"})
              : planner::optimize(task, Objective{Objective::Mode::min_time, 1.0, 0.0, 0.0}, other_seed);
    planner::Candidate compressed = fastest->parameters;
    planner::stretch(compressed, 0.995);
    const planner::Result<planner::Trajectory> squeezed =
        planner::interpolate(planner::interpolation_problem(task, compressed.intervals, compressed.sigma));
    const bool by_probe[] = {
        shorter && safe(task, shorter->trajectory),
        shorter_seeded && safe(task, shorter_seeded->trajectory),
        seeded && safe(task, seeded->trajectory) && seeded->trajectory.duration() <= 0.995 * T,
        squeezed && safe(task, *squeezed)};
    std::string by;
    for (int p = 0; p < kProbes; ++p) {
      if (!by_probe[p]) continue;
      ++beaten_by[p];
      by += (by.empty() ? "" : ", ") + std::string(kProbeNames[p]);
    }
    if (std::getenv("MQRBF_BENCH_TASKS") != nullptr) {
      std::printf("  task %s: T %.6f, %d evaluations, %.1f ms; seed-2 min-time %s%s\n", task.source.c_str(), T,
                  fastest->report.evaluations, 1e3 * min_time_seconds.back(),
                  seeded ? std::to_string(seeded->trajectory.duration() / T).c_str() : "-",
                  by.empty() ? "" : ", beaten");
    }
    if (by.empty()) ++optimal;
    else failures.push_back(task.source + ": beaten by " + by + " (ends " + ends_kind(task) + ", T = " + std::to_string(T) +
                            (seeded ? ", seed-2 min-time T = " + std::to_string(seeded->trajectory.duration()) : "") + ")");

    // A fixed T above a known feasible one must plan.
    ++fixed_tried;
    started = std::chrono::steady_clock::now();
    const planner::Result<planner::Optimized> fixed =
        planner::optimize(task, Objective{Objective::Mode::total_time, 0.0, 1.0, 1.1 * T}, planning);
    fixed_seconds.push_back(seconds_since(started));
    if (fixed) {
      ++fixed_planned;
      if (safe(task, fixed->trajectory)) ++fixed_certified;
    } else {
      failures.push_back(task.source + ": fixed T = 1.1 T_min: " + fixed.error().message);
    }

    // Units: every fifth task also in the other unit.
    if (index % 5 == 0) {
      ++units_tried;
      const planner::Task other = task.units == planner::Units::deg ? in_radians(task) : in_degrees(task);
      const planner::Result<planner::Optimized> again =
          planner::optimize(other, Objective{Objective::Mode::min_time, 1.0, 0.0, 0.0}, planning);
      if (again && std::abs(again->trajectory.duration() - T) <= 1e-6 * T) ++units_agree;
      else failures.push_back(task.source + ": units disagree: T = " + std::to_string(T) + " vs " +
                              (again ? std::to_string(again->trajectory.duration()) : again.error().message));
    }
  }
  const auto share = [](int part, int whole) { return whole > 0 ? 100.0 * part / whole : 0.0; };
  std::printf("random tasks: %d (seed %llu), min-time with %d starts\n", tasks, static_cast<unsigned long long>(seed),
              planning.starts);
  std::printf("  planned (min-time)      %5.1f %%  (%d; infeasible %d, ill-conditioned %d)\n", share(planned, tasks),
              planned, infeasible, ill_conditioned);
  std::printf("  certified               %5.1f %%  of planned; dense sampling: worst peak/limit %.9f\n",
              share(certified, planned), worst_sampled);
  std::printf("  derivatives vs central differences: worst %.2e of the limit\n", worst_difference);
  std::printf("  min-time optimal        %5.1f %%  (no probe >= 0.5 %% shorter; %d cut short by the evaluation budget)\n",
              share(optimal, planned), budget_cut);
  for (int p = 0; p < kProbes; ++p) std::printf("    beaten by %-40s %d\n", kProbeNames[p], beaten_by[p]);
  std::printf("  fixed T = 1.1 T_min     %5.1f %%  planned, %5.1f %% certified (false infeasible %d)\n",
              share(fixed_planned, fixed_tried), share(fixed_certified, fixed_planned), fixed_tried - fixed_planned);
  std::printf("  deg/rad same T (1e-6)   %5.1f %%  of %d\n", share(units_agree, units_tried), units_tried);
  std::printf("  min-time solve          median %.1f ms, p95 %.1f ms\n", 1e3 * quantile(min_time_seconds, 0.5),
              1e3 * quantile(min_time_seconds, 0.95));
  std::printf("  min-time evaluations    median %.0f, p95 %.0f  (machine-independent)\n",
              quantile(min_time_evaluations, 0.5), quantile(min_time_evaluations, 0.95));
  std::printf("  fixed-T solve           median %.1f ms, p95 %.1f ms\n", 1e3 * quantile(fixed_seconds, 0.5),
              1e3 * quantile(fixed_seconds, 0.95));
  const char* verbose = std::getenv("MQRBF_BENCH_VERBOSE");
  if (verbose != nullptr) {
    for (const std::string& failure : failures) std::printf("  - %s\n", failure.c_str());
  }
  return 0;
}
