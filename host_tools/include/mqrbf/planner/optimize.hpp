#pragma once
// Time–jerk optimal planning (Section 4): the intervals h_1 … h_{m−1} and one σ per
// joint minimise K_T·T + K_J·JM (or JM at fixed T, or T alone) subject to
// |q'| ≤ v_max, |q''| ≤ a_max, |q'''| ≤ j_max for every t in [0, T].
//
// The semi-infinite constraints become a few ordinary ones: the largest local extrema
// of each derivative, located exactly, with gradients from the envelope theorem (the
// time of an interior extremum moves, but the derivative there is zero). SLSQP gets
// analytic gradients of everything through the linear solve.

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::planner {

// A point in the optimiser's variables.
struct Candidate {
  std::vector<double> intervals;
  std::vector<double> sigma;
};

// Bounds on the shape relative to the motion's own time scale, the mean interval
// h̄ = T/(m−1), held as smooth constraints during optimisation (the task's `bounds` are
// absolute and hold as well). σ far above h̄ approaches the kernels' flat limit, where
// the interpolation matrix is ill-conditioned; far below, the kernels cannot bridge an
// interval; an interval far below the mean squeezes two knots together.
struct RelativeBounds {
  double sigma_low = 0.02;
  double sigma_high = 2.0;
  double interval_low = 0.02;
};

// The analysis inside a search (SLSQP's constraints, NSGA-II's fitness): a coarser grid
// and quadrature than analyze()'s defaults, and no position extrema (nothing limits
// them), peaks refined to 1e-12 of themselves, and only the few largest of each order
// (peaks_per_constraint is at most 3 by default; Problem raises refine_largest to it).
// What a search returns is certified with the defaults.
inline constexpr AnalysisOptions kSearchAnalysis{16, 2, 8, 1, 1e-12, 3};

struct OptimizeOptions {
  int max_evaluations = 400;
  double relative_tolerance = 1e-7;  // on the objective and the variables
  // Local extrema per joint and derivative handed to SLSQP as constraints: more than
  // one keeps the constraint set smooth when the largest peak changes place.
  int peaks_per_constraint = 3;
  // Coarser than analyze()'s defaults, for speed; every result is re-verified with the
  // defaults before it is returned.
  AnalysisOptions analysis = kSearchAnalysis;
  // Where SLSQP starts; by default feasible_start(), scaled to the fixed total time.
  std::optional<Candidate> start;
  RelativeBounds relative;
  // SLSQP is local and the problem is not convex in (h, σ): with starts > 1 it also
  // runs from starts − 1 points drawn from seed around that start, and the best end
  // that meets every limit wins (ties within relative_tolerance: the earliest start).
  // Start k is the same for any starts > k, so more starts never do worse.
  int starts = 1;
  std::uint64_t seed = 1;
  // Minimum time only: after the starts the plan is polished by rounds of a JM solve at
  // its T followed by a shortest-stretch solve, the first round also from starts / 4
  // more draws and from the first start's shape at 0.99 T (optimize.cpp, polish), at
  // most 6 rounds and this many evaluations (a count, so the answer does not depend on
  // the machine's load); a run the budget cuts short says so in its report's status.
  int polish_evaluations = 4000;
  // Called after every start, for progress bars.
  std::function<void(int done, int total)> progress;
};

// How a run's starts ended: how many SLSQP stopped on a tolerance (not the evaluation
// limit, not a failure), how many met every limit in the full analysis, and which one
// won (0 is the start in OptimizeOptions).
struct StartsReport {
  int starts = 1;
  int converged = 0;
  int feasible = 0;
  int best = -1;
  // Each start's verified objective, in start order (HUGE_VAL where its end failed the
  // verdict; a start that could not be drawn has none).
  std::vector<double> values;
};


struct Optimized {
  Candidate parameters;
  Trajectory trajectory;
  SolverReport report;  // evaluations, iterations and seconds summed over the starts
  StartsReport starts;
};

// A start that meets every limit: distance-proportional intervals with σ tied to the
// intervals, stretched in time until every peak is within its limit (with null
// boundary conditions the k-th derivative scales exactly as 1/s^k). Fails, naming the
// joint and quantity, when no stretch can work.
Result<Candidate> feasible_start(const Task& task);

// The time stretch s that brings every peak within its limit (≤ 1: already within):
// max over joints and k of (peak_k / limit_k)^(1/k). Exact for null boundary values.
double stretch_to_limits(const Task& task, const Metrics& metrics);
// Scales every interval and σ by factor: the trajectory runs factor times slower.
void stretch(Candidate& candidate, double factor);

Result<Optimized> optimize(const Task& task, const Objective& objective, const OptimizeOptions& options = {});

// The same problem for trajectories without analytic gradients (the spline
// baselines): only the intervals vary, and SLSQP gets central differences.
using IntervalBuilder = std::function<Result<std::unique_ptr<Profiles>>(const std::vector<double>& intervals)>;
struct OptimizedIntervals {
  std::vector<double> intervals;
  std::unique_ptr<Profiles> trajectory;
  SolverReport report;
  StartsReport starts;
};
Result<OptimizedIntervals> optimize_intervals(const Task& task, const Objective& objective, const IntervalBuilder& build,
                                              const OptimizeOptions& options = {});

// The optimiser's view of one point x = (h_1 … h_{m−1}, σ_1 … σ_n), for tests and
// diagnostics: the objective and its gradient, the constraints (≤ 0 is feasible) and
// their Jacobian, row-major.
struct ProblemPoint {
  double objective = 0.0;
  std::vector<double> gradient;
  std::vector<double> constraints;
  std::vector<double> jacobian;
};
ProblemPoint evaluate_problem(const Task& task, const Objective& objective, const OptimizeOptions& options,
                              const std::vector<double>& x);

// The worst limit of a trajectory: which joint, which quantity, peak / limit.
struct Utilisation {
  int joint = -1;
  int order = 0;  // 1 velocity, 2 acceleration, 3 jerk
  double peak = 0.0;
  double limit = 0.0;
  double ratio() const { return limit > 0.0 ? peak / limit : (peak > 0.0 ? HUGE_VAL : 0.0); }
};
Utilisation worst_utilisation(const Task& task, const Metrics& metrics);

std::string_view derivative_name(int order);  // "velocity", "acceleration", "jerk"

}  // namespace mqrbf::planner
