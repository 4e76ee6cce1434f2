// Planning on the PUMA 560 task (Tables 4–5): the issue's acceptance numbers, limits
// checked independently of the optimiser's own constraint evaluation, gradients
// against finite differences, and infeasible tasks reported by name.
#include "mqrbf/planner/optimize.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/safety.hpp"
#include "random_tasks.hpp"
#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::load_example;

// Every limit, on a 1 ms grid and at the located extrema, with a relative slack only
// for rounding.
void expect_within_limits(const Task& task, const Trajectory& trajectory) {
  const Limits& limits = *task.limits;
  const double slack = 1 + 1e-6;
  const std::vector<double>* per_order[] = {nullptr, &limits.velocity, &limits.acceleration, &limits.jerk};
  for (int j = 0; j < trajectory.joint_count(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    for (int k = 1; k <= 3; ++k) {
      const double limit = (*per_order[k])[jj];
      for (double t = 0.0; t <= trajectory.duration(); t += 1e-3) {
        ASSERT_LE(std::abs(trajectory.derivative(j, k, t)), limit * slack)
            << task.joints[jj] << " " << derivative_name(k) << " at t = " << t;
      }
      for (const Extremum& e : joint_extrema(trajectory, j).of_order[k]) {
        ASSERT_LE(std::abs(e.value), limit * slack) << task.joints[jj] << " " << derivative_name(k) << " at " << e.time;
      }
    }
  }
}

Objective total_time(double t) { return {Objective::Mode::total_time, 0.0, 1.0, t}; }

TEST(Optimize, TotalTimeHermiteBeatsThePaperOptimum) {
  const Task task = load_example("puma560.yaml");
  const Result<Optimized> result = optimize(task, total_time(9.0971));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_NEAR(result->trajectory.duration(), 9.0971, 1e-6);
  const Metrics metrics = analyze(result->trajectory);
  EXPECT_LE(metrics.jerk_index, 173.5);
  expect_within_limits(task, result->trajectory);
  EXPECT_GT(result->report.evaluations, 0);
  EXPECT_FALSE(result->report.status.empty());
}

TEST(Optimize, TotalTimePaperForm) {
  Task task = load_example("puma560.yaml");
  task.interpolation.form = Form::paper;
  const Result<Optimized> result = optimize(task, total_time(9.0971));
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_LE(analyze(result->trajectory).jerk_index, 176.5);  // the paper's own optimum: 177.3
  expect_within_limits(task, result->trajectory);
}

TEST(Optimize, MinimumTimeMakesALimitActive) {
  const Task task = load_example("puma560.yaml");
  const Result<Optimized> result = optimize(task, {Objective::Mode::min_time, 1.0, 0.0, 0.0});
  ASSERT_TRUE(result.ok()) << result.error().message;
  expect_within_limits(task, result->trajectory);
  const Utilisation worst = worst_utilisation(task, analyze(result->trajectory));
  EXPECT_GE(worst.ratio(), 0.995) << "no limit is active: T could shrink";
  EXPECT_LT(result->trajectory.duration(), 9.0971);  // faster than the paper's weighted optimum
}

TEST(Optimize, WeightedSumTradesTimeForJerk) {
  const Task task = load_example("puma560.yaml");
  const Result<Optimized> fast = optimize(task, {Objective::Mode::weighted, 1.0, 0.01, 0.0});
  const Result<Optimized> smooth = optimize(task, {Objective::Mode::weighted, 1.0, 0.2, 0.0});
  ASSERT_TRUE(fast.ok()) << fast.error().message;
  ASSERT_TRUE(smooth.ok()) << smooth.error().message;
  expect_within_limits(task, fast->trajectory);
  expect_within_limits(task, smooth->trajectory);
  EXPECT_LT(fast->trajectory.duration(), smooth->trajectory.duration());
  EXPECT_GT(analyze(fast->trajectory).jerk_index, analyze(smooth->trajectory).jerk_index);
}

TEST(Optimize, EveryShippedExampleWithLimitsPlansInEveryMode) {
  for (const char* name : {"puma560.yaml", "ur5e.yaml"}) {
    const Task task = load_example(name);
    for (const Objective& objective :
         {total_time(10.0), Objective{Objective::Mode::min_time, 1, 0, 0}, Objective{Objective::Mode::weighted, 1, 0.05, 0}}) {
      const Result<Optimized> result = optimize(task, objective);
      ASSERT_TRUE(result.ok()) << name << ": " << result.error().message;
      expect_within_limits(task, result->trajectory);
    }
  }
}

TEST(FeasibleStart, MeetsEveryLimit) {
  const Task task = load_example("puma560.yaml");
  const Result<Candidate> start = feasible_start(task);
  ASSERT_TRUE(start.ok()) << start.error().message;
  Task at_start = task;
  at_start.intervals = start->intervals;
  at_start.sigma = start->sigma;
  expect_within_limits(task, *interpolate(at_start));
}

TEST(Optimize, ZeroLimitIsInfeasibleNamingJointAndQuantity) {
  Task task = load_example("puma560.yaml");
  task.limits->acceleration[2] = 0.0;
  const Result<Optimized> result = optimize(task, total_time(9.0));
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("infeasible"), std::string::npos) << result.error().message;
  EXPECT_NE(result.error().message.find("q3 acceleration"), std::string::npos) << result.error().message;
  EXPECT_EQ(result.error().code, ErrorCode::infeasible);
}

// Beyond its limit an end value contradicts the task itself: bad input, naming the
// field and the joint. On the limit it is valid, but no plan keeps the margin.
TEST(Optimize, BoundaryValueBeyondItsLimitIsBadInputOnItInfeasible) {
  Task task = load_example("puma560.yaml");
  task.boundary.start.velocity = std::vector<double>{50.0, 96.0, 0.0, 0.0, 0.0, 0.0};  // q2's limit is 95
  Result<Optimized> result = optimize(task, {Objective::Mode::min_time, 1, 0, 0});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("boundary.start.velocity[1]: 96 is beyond joint q2's velocity limit 95"),
            std::string::npos)
      << result.error().message;
  EXPECT_EQ(result.error().code, ErrorCode::bad_input);
  task.boundary.start.velocity = std::vector<double>{50.0, 95.0, 0.0, 0.0, 0.0, 0.0};
  result = optimize(task, {Objective::Mode::min_time, 1, 0, 0});
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("q2 velocity at the start is prescribed as 95, on its limit 95"),
            std::string::npos)
      << result.error().message;
  EXPECT_EQ(result.error().code, ErrorCode::infeasible);
}

TEST(Optimize, TooShortATotalTimeIsReportedNotReturned) {
  const Task task = load_example("puma560.yaml");
  const Result<Optimized> result = optimize(task, total_time(5.0));  // minimum time is ~8.7 s
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("infeasible"), std::string::npos) << result.error().message;
  EXPECT_EQ(result.error().code, ErrorCode::infeasible);
}

// Multi-start: start 0 is the single start, so the best of several can only match or
// beat it; the draws come from the seed alone.
TEST(MultiStart, NeverWorseThanTheSingleStartAndWithinEveryLimit) {
  const Task task = load_example("puma560.yaml");
  const Result<Optimized> single = optimize(task, total_time(9.0971));
  OptimizeOptions options;
  options.starts = 4;
  const Result<Optimized> multi = optimize(task, total_time(9.0971), options);
  ASSERT_TRUE(single.ok()) << single.error().message;
  ASSERT_TRUE(multi.ok()) << multi.error().message;
  EXPECT_LE(analyze(multi->trajectory).jerk_index, analyze(single->trajectory).jerk_index);
  EXPECT_NEAR(multi->trajectory.duration(), 9.0971, 1e-6);
  expect_within_limits(task, multi->trajectory);
  EXPECT_EQ(multi->starts.starts, 4);
  EXPECT_GE(multi->starts.feasible, 1);
  EXPECT_LE(multi->starts.feasible, 4);
  EXPECT_LE(multi->starts.converged, 4);
  EXPECT_GE(multi->starts.best, 0);
  EXPECT_LT(multi->starts.best, 4);
  EXPECT_GT(multi->report.evaluations, single->report.evaluations);
  EXPECT_NE(multi->report.status.find("best of 4 starts"), std::string::npos) << multi->report.status;
  // One start reports itself as before multi-start existed.
  EXPECT_EQ(single->starts.starts, 1);
  EXPECT_EQ(single->starts.best, 0);
  EXPECT_EQ(single->report.status.find("starts"), std::string::npos) << single->report.status;
}

TEST(MultiStart, SameSeedSameResultAndProgressPerStart) {
  const Task task = load_example("puma560.yaml");
  const Objective objective{Objective::Mode::weighted, 1.0, 0.05, 0.0};
  std::vector<std::pair<int, int>> calls;
  OptimizeOptions options;
  options.starts = 3;
  options.seed = 7;
  options.progress = [&](int done, int total) { calls.emplace_back(done, total); };
  const Result<Optimized> first = optimize(task, objective, options);
  const Result<Optimized> second = optimize(task, objective, options);
  ASSERT_TRUE(first.ok()) << first.error().message;
  ASSERT_TRUE(second.ok()) << second.error().message;
  EXPECT_EQ(first->parameters.intervals, second->parameters.intervals);
  EXPECT_EQ(first->parameters.sigma, second->parameters.sigma);
  EXPECT_EQ(first->starts.best, second->starts.best);
  const std::vector<std::pair<int, int>> expected{{1, 3}, {2, 3}, {3, 3}, {1, 3}, {2, 3}, {3, 3}};
  EXPECT_EQ(calls, expected);
  expect_within_limits(task, first->trajectory);
}

// From a poor start (σ a fifth of the default, intervals alternately halved and
// doubled) the drawn starts find the best valley known (JM 172.61).
TEST(MultiStart, EscapesTheValleyOfAPoorStart) {
  const Task task = load_example("puma560.yaml");
  Candidate poor = *feasible_start(task);
  for (double& s : poor.sigma) s *= 0.2;
  for (std::size_t i = 0; i < poor.intervals.size(); ++i) poor.intervals[i] *= i % 2 == 0 ? 0.5 : 2.0;
  OptimizeOptions options;
  options.start = poor;
  const Result<Optimized> single = optimize(task, total_time(9.0971), options);
  options.starts = 8;
  const Result<Optimized> multi = optimize(task, total_time(9.0971), options);
  ASSERT_TRUE(single.ok()) << single.error().message;
  ASSERT_TRUE(multi.ok()) << multi.error().message;
  const double single_jm = analyze(single->trajectory).jerk_index;
  const double multi_jm = analyze(multi->trajectory).jerk_index;
  // Since SLSQP sees scaled variables and the start is held to σ ≤ 2·h̄, even the poor
  // start reaches the good valley; more starts never do worse.
  EXPECT_LE(multi_jm, single_jm * (1 + 1e-9));
  EXPECT_LT(multi_jm, 172.62);
  expect_within_limits(task, multi->trajectory);
}

TEST(MultiStart, NoFeasibleStartIsReportedNotReturned) {
  const Task task = load_example("puma560.yaml");
  OptimizeOptions options;
  options.starts = 2;
  const Result<Optimized> result = optimize(task, total_time(5.0), options);  // minimum time is ~8.7 s
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("infeasible"), std::string::npos) << result.error().message;
  EXPECT_NE(result.error().message.find("none of 2 starts"), std::string::npos) << result.error().message;
}

// The analytic gradients SLSQP receives, against central differences of the same
// evaluation. Near a peak-ordering switch a difference would straddle a kink, so the
// check uses a point away from the optimum.
TEST(ProblemGradients, MatchFiniteDifferences) {
  const Task task = load_example("puma560.yaml");
  OptimizeOptions options;
  options.analysis = {400, 8};
  std::vector<double> x = task.intervals;
  x.insert(x.end(), task.sigma.begin(), task.sigma.end());
  for (const Objective& objective : {total_time(9.0971), Objective{Objective::Mode::weighted, 1.0, 0.1, 0.0},
                                     Objective{Objective::Mode::min_time, 1.0, 0.0, 0.0}}) {
    const ProblemPoint base = evaluate_problem(task, objective, options, x);
    const std::size_t n = x.size();
    for (std::size_t p = 0; p < n; ++p) {
      const double step = 1e-6;
      std::vector<double> up = x;
      std::vector<double> down = x;
      up[p] += step;
      down[p] -= step;
      const ProblemPoint plus = evaluate_problem(task, objective, options, up);
      const ProblemPoint minus = evaluate_problem(task, objective, options, down);
      const double numeric = (plus.objective - minus.objective) / (2 * step);
      EXPECT_NEAR(base.gradient[p], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "objective, variable " << p;
      for (std::size_t c = 0; c < base.constraints.size(); ++c) {
        const double dc = (plus.constraints[c] - minus.constraints[c]) / (2 * step);
        EXPECT_NEAR(base.jacobian[c * n + p], dc, 1e-4 * std::max(1.0, std::abs(dc)))
            << "constraint " << c << ", variable " << p;
      }
    }
  }
}


// ---------------------------------------------------------------- issue 11 and 15

Task task_from(const std::string& text) {
  Result<Task> task = parse_task(text, "t.yaml");
  EXPECT_TRUE(task) << task.error().message;
  return task ? std::move(task).value() : Task{};
}

Objective min_time() { return {Objective::Mode::min_time, 1.0, 0.0, 0.0}; }

// ---------------------------------------------------------------- per-joint end conditions

// The same task in radians: every angle-carrying value (waypoints, limits, end values)
// times π/180.
Task in_radians(Task task) {
  const double to_rad = std::numbers::pi / 180.0;
  task.units = Units::rad;
  task.waypoints *= to_rad;
  for (auto* list : {&task.limits->velocity, &task.limits->acceleration, &task.limits->jerk}) {
    for (double& x : *list) x *= to_rad;
  }
  for (EndConditions* end : {&task.boundary.start, &task.boundary.end}) {
    for (auto* x : {&end->velocity, &end->acceleration, &end->jerk}) {
      if (*x) **x *= to_rad;
    }
  }
  return task;
}

// The PUMA task starting from a robot's moving state: each joint its own velocity,
// acceleration and jerk at t = 0 (a share of its limits), at rest at T.
Task puma_moving_start() {
  Task task = load_example("puma560.yaml");
  task.boundary.start = {std::vector<double>{20.0, -15.0, 10.0, 0.0, -25.0, 5.0},
                         std::vector<double>{10.0, -8.0, 0.0, 15.0, -5.0, 3.0},
                         std::vector<double>{5.0, 0.0, -4.0, 0.0, 2.0, 0.0}};
  return task;
}

// q' of one joint at t from its position, q'' and q''' from its velocity, by central
// differences at steps h and h/2 combined by Richardson's rule, twice (O(h^6)): truth
// independent of the jerk and acceleration formulas. The velocity, not the position,
// is differenced twice: a plan whose matrix has a condition number near 1e6 has
// position rounding near 1e-11, which a third difference would amplify by 1/h^3. The
// interpolant is analytic beyond [0, T], so the differences are central at the ends too.
std::array<double, 3> differenced(const Trajectory& trajectory, int joint, double t) {
  const auto q = [&](double x) { return trajectory.derivative(joint, 0, x); };
  const auto v = [&](double x) { return trajectory.derivative(joint, 1, x); };
  const auto at_step = [&](double h) -> std::array<double, 3> {
    return {(q(t + h) - q(t - h)) / (2 * h), (v(t + h) - v(t - h)) / (2 * h),
            (v(t + h) - 2 * v(t) + v(t - h)) / (h * h)};
  };
  const double steps[3] = {1e-2, 1e-2, 2e-2};
  const auto richardson = [&](double h, std::size_t k) { return (4 * at_step(h / 2)[k] - at_step(h)[k]) / 3; };
  std::array<double, 3> found{};
  for (std::size_t k = 0; k < 3; ++k) found[k] = (16 * richardson(steps[k] / 2, k) - richardson(steps[k], k)) / 15;
  return found;
}

void expect_end_conditions_met(const Task& task, const Trajectory& trajectory) {
  for (int j = 0; j < trajectory.joint_count(); ++j) {
    for (const bool at_end : {false, true}) {
      const EndConditions& end = at_end ? task.boundary.end : task.boundary.start;
      const std::array<double, 3> found = differenced(trajectory, j, at_end ? trajectory.duration() : 0.0);
      for (int k = 1; k <= 3; ++k) {
        if (!end.of_order(k)) continue;
        // 1e-4 of the joint's limit: far below the verdict's 1 %, far above the error of
        // the differences.
        EXPECT_NEAR(found[static_cast<std::size_t>(k - 1)], (*end.of_order(k))[j],
                    1e-4 * task.limits->of_order(k)[static_cast<std::size_t>(j)])
            << task.joints[static_cast<std::size_t>(j)] << " " << derivative_name(k) << " at the "
            << (at_end ? "end" : "start");
      }
    }
  }
}

TEST(Issue11, APlanStartsFromEachJointsMovingStateAndEndsAtRest) {
  for (const Form form : {Form::hermite, Form::paper}) {
    Task task = puma_moving_start();
    task.interpolation.form = form;
    const Result<Optimized> fixed = optimize(task, total_time(10.0));
    ASSERT_TRUE(fixed) << to_string(form) << ": " << fixed.error().message;
    EXPECT_NEAR(fixed->trajectory.duration(), 10.0, 1e-9);
    expect_end_conditions_met(task, fixed->trajectory);
    EXPECT_TRUE(certify(fixed->trajectory, task).safe()) << certify(fixed->trajectory, task).first_failure();
    expect_within_limits(task, fixed->trajectory);
  }
  // Minimum time: the stretching and shortening keep the prescribed (unscaled) values.
  const Task task = puma_moving_start();
  const Result<Optimized> fastest = optimize(task, min_time());
  ASSERT_TRUE(fastest) << fastest.error().message;
  expect_end_conditions_met(task, fastest->trajectory);
  EXPECT_TRUE(certify(fastest->trajectory, task).safe()) << certify(fastest->trajectory, task).first_failure();
}

// `velocity: 5` and `velocity: [5, 5, 5]` are the same task: the same plan, bit for bit.
TEST(Issue11, AScalarEndConditionIsTheSameAsOneValuePerJoint) {
  const std::string head =
      "units: deg\njoints: [a, b, c]\nlimits: {velocity: [100, 80, 90], acceleration: [60, 70, 80], "
      "jerk: [60, 66, 85]}\nwaypoints: [[-10, 20, 15], [60, 50, 100], [20, 120, -10]]\n";
  const Task scalar = task_from(head + "boundary: {start: {velocity: 5, acceleration: 0, jerk: 0}, end: {velocity: 0}}\n");
  const Task list = task_from(head +
                              "boundary: {start: {velocity: [5, 5, 5], acceleration: [0, 0, 0], jerk: [0, 0, 0]}, "
                              "end: {velocity: [0, 0, 0]}}\n");
  for (const Objective& objective : {total_time(8.0), min_time()}) {
    const Result<Optimized> a = optimize(scalar, objective);
    const Result<Optimized> b = optimize(list, objective);
    ASSERT_TRUE(a && b) << (a ? b.error().message : a.error().message);
    EXPECT_EQ(a->parameters.intervals, b->parameters.intervals);
    EXPECT_EQ(a->parameters.sigma, b->parameters.sigma);
    for (std::size_t j = 0; j < 3; ++j) {
      ASSERT_EQ(a->trajectory.joints[j].basis.size(), b->trajectory.joints[j].basis.size());
      for (std::size_t c = 0; c < a->trajectory.joints[j].basis.size(); ++c) {
        EXPECT_EQ(a->trajectory.joints[j].basis[c].weight, b->trajectory.joints[j].basis[c].weight);
      }
    }
  }
}

// End values are in the task's units, like the limits: the task in radians, every
// angle-carrying value (per-joint end values too) times π/180, is the same motion.
TEST(Issue11, PerJointEndValuesAreInTheTasksUnitsLikeTheLimits) {
  const Task deg = puma_moving_start();
  const Task rad = in_radians(deg);
  // The task's own intervals and σ: one linear system, its right-hand side scaled.
  const Result<Trajectory> a = interpolate(deg);
  const Result<Trajectory> b = interpolate(rad);
  ASSERT_TRUE(a && b);
  for (int j = 0; j < 6; ++j) {
    for (int s = 0; s <= 100; ++s) {
      const double t = a->duration() * s / 100;
      for (int k = 0; k <= 3; ++k) {
        EXPECT_NEAR(b->derivative(j, k, t), a->derivative(j, k, t) * std::numbers::pi / 180.0, 1e-9) << j << " " << k << " " << t;
      }
    }
  }
  expect_end_conditions_met(rad, *b);
  // Planned: the same shape at the same T.
  const Result<Optimized> planned_deg = optimize(deg, total_time(10.0));
  const Result<Optimized> planned_rad = optimize(rad, total_time(10.0));
  ASSERT_TRUE(planned_deg && planned_rad);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(planned_rad->parameters.intervals[i], planned_deg->parameters.intervals[i], 1e-5);
  }
  expect_end_conditions_met(rad, planned_rad->trajectory);
}

// A joint whose waypoints are all equal stands still when its own end values are 0,
// whatever the other joints' are; given a start velocity of its own, it moves.
TEST(Issue11, TheStillJointRuleReadsEachJointsOwnEndValues) {
  Task task = task_from(
      "units: deg\njoints: [a, still]\nwaypoints: [[0, 150], [90, 150], [30, 150]]\n"
      "limits: {velocity: [100, 60], acceleration: [100, 60], jerk: [100, 60]}\n"
      "boundary: {start: {velocity: [20, 0], acceleration: [-10, 0], jerk: 0}}\n");
  const Result<Optimized> result = optimize(task, total_time(6.0));
  ASSERT_TRUE(result) << result.error().message;
  for (int s = 0; s <= 600; ++s) {
    const double time = 6.0 * s / 600;
    ASSERT_NEAR(result->trajectory.derivative(1, 0, time), 150.0, 1e-9) << time;
  }
  expect_end_conditions_met(task, result->trajectory);
  task.boundary.start.velocity = std::vector<double>{20.0, 5.0};
  const Result<Optimized> moving = optimize(task, total_time(6.0));
  ASSERT_TRUE(moving) << moving.error().message;
  EXPECT_GT(std::abs(moving->trajectory.derivative(1, 0, 1.0) - 150.0), 1e-3);
  expect_end_conditions_met(task, moving->trajectory);
}

// Random tasks, each planned at the T of its feasible start (a plan there is known to
// exist): every one plans, passes the verdict, and holds its limits on a dense grid of
// the derivative formulas, which agree with central differences of the position.
TEST(RandomTasks, EveryPlanIsCertifiedAndHoldsItsLimitsIndependently) {
  int planned = 0;
  int failed = 0;
  for (int index = 0; index < 60; ++index) {
    const Task task = testing::random_task(7, index);
    const Result<Candidate> start = feasible_start(task);
    if (!start) continue;  // e.g. a moving start no stretch can slow enough
    const double T = std::accumulate(start->intervals.begin(), start->intervals.end(), 0.0);
    const Result<Optimized> result = optimize(task, total_time(T));
    if (!result) {
      // Known: a few paper-form tasks with a moving start end with the start's
      // acceleration condition unmet (issue 11's closing note). Never written, but
      // a false "infeasible".
      ++failed;
      std::printf("%s: %s\n", task.source.c_str(), result.error().message.c_str());
      continue;
    }
    ++planned;
    EXPECT_TRUE(certify(result->trajectory, task).safe()) << task.source;
    const testing::IndependentCheck check = testing::check_independently(result->trajectory, *task.limits);
    EXPECT_LE(check.worst_ratio, 1.0) << task.source;
    EXPECT_LT(check.worst_difference, 1e-3) << task.source;
  }
  EXPECT_GE(planned, 50);
  EXPECT_LE(failed, 2);
}

// ../shared/reproducers/starts-crash.yaml: --starts 8 with --min-time aborted
// (a failed interpolation dereferenced in fit_to_limits).
TEST(Issue11, StartsOnTheCrashTaskPlanWithinTheBounds) {
  const Task task = task_from(
      "units: deg\njoints: [j1, j2]\n"
      "limits: {velocity: [98.6, 46.4], acceleration: [325.6, 286.1], jerk: [880, 1269.3]}\n"
      "waypoints: [[122.062, 81.807], [-27.033, 81.807], [-60.617, 34.74]]\nsigma: 0.801\n"
      "boundary: {start: {velocity: 0, jerk: 22.2}, end: {velocity: 0}}\n"
      "interpolation: {kernel: imq, form: paper}\n");
  OptimizeOptions options;
  options.starts = 8;
  const Result<Optimized> result = optimize(task, min_time(), options);
  ASSERT_TRUE(result) << result.error().message;
  EXPECT_TRUE(certify(result->trajectory, task).safe());
  const double mean = result->trajectory.duration() / 2.0;
  for (const double sigma : result->parameters.sigma) {
    EXPECT_LE(sigma, 2.0 * mean * (1 + 1e-6));
    EXPECT_GE(sigma, 0.02 * mean * (1 - 1e-6));
  }
}

// ../shared/reproducers/ill-conditioned-*.yaml: easy tasks that were called ill-conditioned.
TEST(Issue15, EasyTasksAreNotIllConditioned) {
  const Task small = task_from(
      "units: deg\njoints: [a]\nwaypoints: [[0], [10], [5]]\n"
      "limits: {velocity: [100], acceleration: [100], jerk: [100]}\n");
  for (const Objective& objective : {min_time(), total_time(3.0)}) {
    const Result<Optimized> result = optimize(small, objective);
    ASSERT_TRUE(result) << result.error().message;
    EXPECT_TRUE(certify(result->trajectory, small).safe());
  }
  Task dwell = load_example("puma560.yaml");
  for (const double scale : {10.0, 100.0}) {
    Task fast = dwell;
    for (auto* list : {&fast.limits->velocity, &fast.limits->acceleration, &fast.limits->jerk}) {
      for (double& x : *list) x *= scale;
    }
    const Result<Optimized> result = optimize(fast, min_time());
    ASSERT_TRUE(result) << scale << ": " << result.error().message;
    EXPECT_TRUE(certify(result->trajectory, fast).safe());
  }
}

// bounds hold: the start is moved into them, never the bounds widened.
TEST(Issue15, TaskBoundsHold) {
  Task task = load_example("puma560.yaml");
  task.bounds.sigma = {1.0, 1.5};  // the default start (σ ≈ 0.5·h̄ ≈ 2 s) is outside
  const Result<Optimized> result = optimize(task, total_time(12.0));
  ASSERT_TRUE(result) << result.error().message;
  for (const double sigma : result->parameters.sigma) {
    EXPECT_GE(sigma, 1.0);
    EXPECT_LE(sigma, 1.5);
  }
  EXPECT_TRUE(certify(result->trajectory, task).safe());
}

// Waypoints 150°, 150°, 150° with null end conditions: the joint does not move.
TEST(Issue11, AJointWithNothingToDoStandsStill) {
  const Task task = task_from(
      "units: deg\njoints: [a, still]\nwaypoints: [[0, 150], [90, 150], [30, 150]]\n"
      "limits: {velocity: [100, 60], acceleration: [100, 60], jerk: [100, 60]}\n");
  const Result<Optimized> result = optimize(task, min_time());
  ASSERT_TRUE(result) << result.error().message;
  const Trajectory& t = result->trajectory;
  for (int s = 0; s <= 2000; ++s) {
    const double time = t.duration() * s / 2000;
    EXPECT_NEAR(t.derivative(1, 0, time), 150.0, 1e-9);
    for (int k = 1; k <= 3; ++k) ASSERT_LE(std::abs(t.derivative(1, k, time)), 1e-9 * 60.0) << k << " " << time;
  }
  EXPECT_TRUE(certify(t, task).safe());
}

// The PUMA task in radians, and in time units ten times longer (limits / 10, / 100,
// / 1000), is the same problem: the same plan up to the change of unit.
TEST(Issue11, UnitsAndTimeScaleDoNotChangeThePlan) {
  const Task deg = load_example("puma560.yaml");
  const Task rad = in_radians(deg);
  Task slow = deg;
  for (int k = 1; k <= 3; ++k) {
    auto& list = k == 1 ? slow.limits->velocity : k == 2 ? slow.limits->acceleration : slow.limits->jerk;
    for (double& x : list) x /= std::pow(10.0, k);
  }
  const Result<Optimized> a = optimize(deg, min_time());
  const Result<Optimized> b = optimize(rad, min_time());
  const Result<Optimized> c = optimize(slow, min_time());
  ASSERT_TRUE(a && b && c);
  const double T = a->trajectory.duration();
  EXPECT_NEAR(b->trajectory.duration(), T, 1e-6 * T);
  EXPECT_NEAR(c->trajectory.duration(), 10.0 * T, 1e-5 * T);
  for (std::size_t j = 0; j < a->parameters.sigma.size(); ++j) {
    EXPECT_NEAR(b->parameters.sigma[j] / T, a->parameters.sigma[j] / T, 1e-6);
    EXPECT_NEAR(c->parameters.sigma[j] / (10 * T), a->parameters.sigma[j] / T, 1e-5);
  }
  EXPECT_LE(T, 8.702);  // issue 11's acceptance
}

// With every prescribed end value 0, stretching a plan in time by s scales its k-th
// derivative by 1/s^k, so the shortest T of its shape is T·max over joints and k of
// (peak_k / limit_k)^(1/k): a minimum-time plan must sit on that bound, up to the
// planning margin (a plan further inside its limits could be compressed; one outside
// breaks them). The peaks here come from dense sampling of the plan, not the verdict.
double sampled_time_scale(const Task& task, const Trajectory& trajectory) {
  double scale = 0.0;
  for (int j = 0; j < trajectory.joint_count(); ++j) {
    for (int k = 1; k <= 3; ++k) {
      const double limit = task.limits->of_order(k)[static_cast<std::size_t>(j)];
      double peak = 0.0;
      for (std::size_t i = 0; i + 1 < trajectory.knots.size(); ++i) {
        const double a = trajectory.knots[i];
        const double h = trajectory.knots[i + 1] - a;
        for (int s = 0; s <= 2000; ++s) peak = std::max(peak, std::abs(trajectory.derivative(j, k, a + h * s / 2000)));
      }
      scale = std::max(scale, std::pow(peak / limit, 1.0 / k));
    }
  }
  return scale;
}

bool ends_scale_in_time(const Task& task) {
  for (const EndConditions* end : {&task.boundary.start, &task.boundary.end}) {
    for (int k = 1; k <= 3; ++k) {
      if (end->of_order(k) && *end->of_order(k) != 0.0) return false;
    }
  }
  return true;
}

TEST(Issue11, MinimumTimeSitsOnItsBindingLimitWhereTimeScales) {
  int checked = 0;
  for (int index = 0; index < 40 && checked < 8; ++index) {
    const Task task = testing::random_task(7, index);
    if (!ends_scale_in_time(task) || task.knot_count() > 6) continue;
    const Result<Optimized> result = optimize(task, min_time());
    if (!result) continue;  // a task no stretch can meet (its own test elsewhere)
    ++checked;
    const double scale = sampled_time_scale(task, result->trajectory);
    EXPECT_LE(scale, 1.0) << task.source;
    EXPECT_GE(scale, 1.0 - 2.0 * kPlanningMargin) << task.source << ": compressible to " << scale << " T";
  }
  EXPECT_GE(checked, 6);
  const Task puma = load_example("puma560.yaml");
  const Result<Optimized> fastest = optimize(puma, min_time());
  ASSERT_TRUE(fastest) << fastest.error().message;
  const double scale = sampled_time_scale(puma, fastest->trajectory);
  EXPECT_LE(scale, 1.0);
  EXPECT_GE(scale, 1.0 - 2.0 * kPlanningMargin);
}

// Issue 11's acceptance on the PUMA task with the command line's default of 4 starts:
// minimum time ≤ 8.702 s, and JM at the paper's T = 9.0971 s ≤ 172.62 (Hermite form).
TEST(Issue11, PumaAcceptanceNumbersWithTheDefaultStarts) {
  const Task task = load_example("puma560.yaml");
  OptimizeOptions options;
  options.starts = 4;
  const Result<Optimized> fastest = optimize(task, min_time(), options);
  ASSERT_TRUE(fastest) << fastest.error().message;
  EXPECT_LE(fastest->trajectory.duration(), 8.702);
  EXPECT_TRUE(certify(fastest->trajectory, task).safe());
  const Result<Optimized> smooth = optimize(task, total_time(9.0971), options);
  ASSERT_TRUE(smooth) << smooth.error().message;
  EXPECT_LE(analyze(smooth->trajectory).jerk_index, 172.62);
  EXPECT_TRUE(certify(smooth->trajectory, task).safe());
}

// One knot interval and null end values: T fixes the interval, so a joint's shape is its
// σ/T alone, joints do not interact, and the shortest T is max over joints of the min
// over σ/T of that joint's time scale (sampled_time_scale at T = 1). A brute-force scan
// of σ/T over the relative bounds [0.02, 2] by dense sampling (not the optimiser, not
// the verdict) is the truth the minimum-time plan must meet to 0.5 %, in both forms
// (the feasible start is 7 % above it; the plan is within 5e-5).
TEST(Issue11, MinimumTimeMatchesABruteForceScanOfTheShape) {
  for (const char* form : {"hermite", "paper"}) {
    const Task task = task_from(std::string("units: deg\njoints: [a, b]\nwaypoints: [[0, 10], [90, -40]]\n"
                                            "limits: {velocity: [100, 30], acceleration: [150, 20], jerk: [400, 90]}\n"
                                            "interpolation: {form: ") +
                                form + "}\n");
    double shortest = 0.0;
    for (int j = 0; j < task.joint_count(); ++j) {
      double best = HUGE_VAL;
      for (int s = 0; s <= 400; ++s) {
        const double ratio = 0.02 * std::pow(100.0, s / 400.0);
        const Result<Trajectory> shape =
            interpolate(interpolation_problem(task, std::vector<double>{1.0}, std::vector<double>(2, ratio)));
        if (!shape) continue;
        Task alone = task;  // this joint's limits only: the other's are met by its own σ
        for (auto* list : {&alone.limits->velocity, &alone.limits->acceleration, &alone.limits->jerk}) {
          (*list)[static_cast<std::size_t>(1 - j)] = HUGE_VAL;
        }
        best = std::min(best, sampled_time_scale(alone, *shape));
      }
      shortest = std::max(shortest, best);
    }
    const Result<Optimized> fastest = optimize(task, min_time());
    ASSERT_TRUE(fastest) << fastest.error().message;
    EXPECT_LE(fastest->trajectory.duration(), 1.005 * shortest) << form;
    EXPECT_GE(fastest->trajectory.duration(), 0.995 * shortest) << form;
    EXPECT_TRUE(certify(fastest->trajectory, task).safe()) << form;
  }
}

// Two knot intervals and null end values (random-11-30: one joint, Gaussian kernel): at
// T = 1 a shape is h_1/T and σ/h̄, and its shortest T is its sampled_time_scale. A scan
// of σ/h̄ over [0.1, 2], with a golden-section search over h_1/T for each, finds two
// valleys, σ ≈ 0.3 h̄ and σ ≈ 1.6 h̄, 1.5 % apart; every one of the 4 default starts
// (σ ≥ 0.5 h̄) ends in the longer one, and the plan must still be within 0.5 % of the
// scan's best (the polish's extra starts, optimize.cpp, find the shorter valley).
TEST(Issue11, MinimumTimeFindsTheShorterOfTwoSigmaValleys) {
  const Task task = testing::random_task(11, 30);
  ASSERT_EQ(task.joint_count(), 1);
  ASSERT_EQ(task.knot_count(), 3);
  const auto scale_of = [&](double first, double ratio) {  // ratio = σ / h̄, h̄ = 1/2 at T = 1
    const Result<Trajectory> shape = interpolate(
        interpolation_problem(task, std::vector<double>{first, 1.0 - first}, std::vector<double>{0.5 * ratio}));
    return shape ? sampled_time_scale(task, *shape) : HUGE_VAL;
  };
  double shortest = HUGE_VAL;
  double longer_valley = HUGE_VAL;  // the best with σ above 0.5 h̄
  const double golden = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int s = 0; s <= 30; ++s) {
    const double ratio = 0.1 * std::pow(20.0, s / 30.0);
    double a = 0.05, b = 0.95;
    double left = b - golden * (b - a), right = a + golden * (b - a);
    double at_left = scale_of(left, ratio), at_right = scale_of(right, ratio);
    for (int step = 0; step < 16; ++step) {
      if (at_left < at_right) {
        b = right, right = left, at_right = at_left;
        left = b - golden * (b - a), at_left = scale_of(left, ratio);
      } else {
        a = left, left = right, at_left = at_right;
        right = a + golden * (b - a), at_right = scale_of(right, ratio);
      }
    }
    const double best = std::min(at_left, at_right);
    shortest = std::min(shortest, best);
    if (ratio > 0.5) longer_valley = std::min(longer_valley, best);
  }
  EXPECT_LT(shortest, 0.99 * longer_valley);
  OptimizeOptions options;
  options.starts = 4;
  const Result<Optimized> fastest = optimize(task, min_time(), options);
  ASSERT_TRUE(fastest) << fastest.error().message;
  EXPECT_LE(fastest->trajectory.duration(), 1.005 * shortest) << fastest->report.status;
  EXPECT_TRUE(certify(fastest->trajectory, task).safe());
}

// Starts that all end on one T are no sign of one valley (random-11-221: five joints,
// four knots, MQ). A fixed-T plan at 0.995 of that T from four starts of another seed,
// certified by the verdict, shows a shorter plan exists; the min-time plan must be at
// least as short, which it is only because the polish runs there too.
TEST(Issue11, MinimumTimePolishesWhereEveryStartEndsOnOneT) {
  const Task task = testing::random_task(11, 221);
  OptimizeOptions options;
  options.starts = 4;
  options.polish_evaluations = 0;  // the starts alone
  const Result<Optimized> unpolished = optimize(task, min_time(), options);
  ASSERT_TRUE(unpolished) << unpolished.error().message;
  const double T = unpolished->trajectory.duration();
  for (const double start : unpolished->starts.values) EXPECT_NEAR(start, T, 1e-5 * T);

  OptimizeOptions other_seed;
  other_seed.starts = 4;
  other_seed.seed = 2;
  const Result<Optimized> shorter = optimize(task, Objective::fixed_time(0.995 * T), other_seed);
  ASSERT_TRUE(shorter) << shorter.error().message;
  ASSERT_TRUE(certify(shorter->trajectory, task).safe());

  options.polish_evaluations = OptimizeOptions{}.polish_evaluations;
  const Result<Optimized> fastest = optimize(task, min_time(), options);
  ASSERT_TRUE(fastest) << fastest.error().message;
  EXPECT_LE(fastest->trajectory.duration(), shorter->trajectory.duration()) << fastest->report.status;
  EXPECT_TRUE(certify(fastest->trajectory, task).safe());
}

// The min-time polish is bounded by a count of evaluations, not a time: the same task
// gives the same plan to the last bit, and a budget too small to polish stops it,
// says so, and still returns a certified plan, the unpolished (longer) one.
TEST(Issue11, MinimumTimeBudgetIsACountAndTheAnswerIsReproducible) {
  const Task task = testing::random_task(11, 22);  // polish shortens it, 1.418 -> 1.347 s
  const Result<Optimized> first = optimize(task, min_time());
  const Result<Optimized> again = optimize(task, min_time());
  ASSERT_TRUE(first && again);
  EXPECT_EQ(first->trajectory.duration(), again->trajectory.duration());
  EXPECT_EQ(first->parameters.sigma, again->parameters.sigma);
  OptimizeOptions tight;
  tight.polish_evaluations = 0;  // no round starts
  const Result<Optimized> cut = optimize(task, min_time(), tight);
  ASSERT_TRUE(cut) << cut.error().message;
  EXPECT_NE(cut->report.status.find("evaluation budget"), std::string::npos) << cut->report.status;
  EXPECT_TRUE(certify(cut->trajectory, task).safe());
  EXPECT_GT(cut->trajectory.duration(), 1.02 * first->trajectory.duration());
}

}  // namespace
}  // namespace mqrbf::planner
