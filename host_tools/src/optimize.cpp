#include "mqrbf/planner/optimize.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <random>
#include <stdexcept>

#include <nlopt.hpp>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/text_format.hpp"

namespace mqrbf::planner {

std::string_view derivative_name(int order) {
  switch (order) {
    case 1: return "velocity";
    case 2: return "acceleration";
    case 3: return "jerk";
    default: return "position";
  }
}

namespace {

double limit_of(const Limits& limits, int joint, int order) {
  return limits.of_order(order)[static_cast<std::size_t>(joint)];
}

double peak_of(const JointMetrics& m, int order) { return m.peak_of_order(order).value; }

// What the optimiser holds each peak to: a hair inside the limit, so that the strict
// verdict (safety.hpp) passes what it returns.
double planning_limit(const Limits& limits, int joint, int order) {
  return limit_of(limits, joint, order) * (1.0 - kPlanningMargin);
}

// Derivative k scales as 1/s^k when every interval and σ scale by s: the stretch s that
// puts the binding peak on `share` of its limit.
double stretch_to_share_of_limits(const Task& task, const Metrics& metrics, double share) {
  double stretch = 0.0;
  for (int j = 0; j < static_cast<int>(metrics.joints.size()); ++j) {
    for (int k = 1; k <= 3; ++k) {
      const double ratio =
          peak_of(metrics.joints[static_cast<std::size_t>(j)], k) / (limit_of(*task.limits, j, k) * share);
      stretch = std::max(stretch, std::pow(ratio, 1.0 / k));
    }
  }
  return stretch;
}

std::string format_number(double value) {
  return significant(value, 4);
}

InterpolationProblem problem_for(const Task& task, const Candidate& candidate) {
  return interpolation_problem(task, candidate.intervals, candidate.sigma);
}

// Limits that no stretching in time can meet.
std::optional<Error> hopeless(const Task& task) {
  const Limits& limits = *task.limits;
  for (int j = 0; j < task.joint_count(); ++j) {
    for (int k = 1; k <= 3; ++k) {
      const double limit = limit_of(limits, j, k);
      const std::string quantity = "joint " + task.joints[static_cast<std::size_t>(j)] + " " +
                                   std::string(derivative_name(k));
      if (limit == 0.0) {
        return Error{"infeasible: " + quantity + " limit is 0, and an interpolated joint always moves",
                     ErrorCode::infeasible};
      }
      // An end value beyond its limit is bad input (validate(Task)); one on the limit is
      // valid but leaves no room for the planning margin, and the peak is at least it.
      for (const auto* end : {&task.boundary.start, &task.boundary.end}) {
        const std::optional<JointValues>& value = end->of_order(k);
        if (value && std::abs((*value)[j]) > limit * (1.0 - 0.5 * kPlanningMargin)) {
          const auto [shown, shown_limit] = distinguishable(std::abs((*value)[j]), limit);
          return Error{"infeasible: " + quantity + " at the " + (end == &task.boundary.start ? "start" : "end") +
                       " is prescribed as " + ((*value)[j] < 0.0 ? "-" : "") + shown + ", on its limit " +
                       shown_limit + " (plans keep " + format_number(100.0 * kPlanningMargin) + " % inside it)",
                       ErrorCode::infeasible};
        }
      }
    }
  }
  return std::nullopt;
}

// The constraint rows of one joint and derivative: its largest local extrema (the
// largest repeated when there are fewer), each to be held to |value| / limit − 1 ≤ 0.
std::vector<Extremum> largest_extrema(std::vector<Extremum> extrema, int count) {
  std::sort(extrema.begin(), extrema.end(),
            [](const Extremum& a, const Extremum& b) { return std::abs(a.value) > std::abs(b.value); });
  extrema.resize(static_cast<std::size_t>(count), extrema.empty() ? Extremum{} : extrema.back());
  return extrema;
}

// Rows that keep the shape inside the relative bounds: low − σ_j/h̄ ≤ 0, σ_j/h̄ − high ≤ 0
// and low_h − h_i/h̄ ≤ 0, with h̄ = Σh/(m−1) the mean interval. Dimensionless, so that
// they read the same in any unit of time. values and jacobian (row-major, `variables`
// columns) start at the first of these rows.
int relative_rows(int intervals, int joints) { return intervals + 2 * joints; }

// A task's own bounds replace the relative ones of the same variable.
RelativeBounds effective(const Task& task, RelativeBounds relative) {
  if (task.bounds.sigma != ParameterBounds{}.sigma) relative.sigma_low = 0.0, relative.sigma_high = 1e12;
  if (task.bounds.interval != ParameterBounds{}.interval) relative.interval_low = 0.0;
  return relative;
}

void relative_constraints(const RelativeBounds& bounds, const double* x, int intervals, int joints, int variables,
                          double* values, double* jacobian) {
  const double mean = std::accumulate(x, x + intervals, 0.0) / intervals;
  const auto n = static_cast<std::size_t>(variables);
  std::fill(jacobian, jacobian + static_cast<std::size_t>(relative_rows(intervals, joints)) * n, 0.0);
  // d(v/h̄)/dh_l = −v/(h̄²·(m−1)) for any v that is not h_l itself.
  const auto by_mean = [&](double value, double* row) {
    for (int l = 0; l < intervals; ++l) row[l] -= value / (mean * mean * intervals);
  };
  int r = 0;
  for (int i = 0; i < intervals; ++i, ++r) {
    double* row = jacobian + static_cast<std::size_t>(r) * n;
    values[r] = bounds.interval_low - x[i] / mean;
    by_mean(-x[i], row);
    row[i] -= 1.0 / mean;
  }
  for (int j = 0; j < joints; ++j) {
    const double sigma = x[intervals + j];
    double* low = jacobian + static_cast<std::size_t>(r) * n;
    values[r++] = bounds.sigma_low - sigma / mean;
    by_mean(-sigma, low);
    low[intervals + j] = -1.0 / mean;
    double* high = jacobian + static_cast<std::size_t>(r) * n;
    values[r++] = sigma / mean - bounds.sigma_high;
    by_mean(sigma, high);
    high[intervals + j] = 1.0 / mean;
  }
}

// The objective and constraints at one point, with their gradients, computed together
// (NLopt asks for them separately at the same point).
class Problem {
 public:
  Problem(const Task& task, const Objective& objective, const OptimizeOptions& options)
      : task_(task), objective_(objective), options_(options) {
    if (options_.analysis.refine_largest > 0) {
      options_.analysis.refine_largest = std::max(options_.analysis.refine_largest, options_.peaks_per_constraint);
    }
    intervals_ = task.knot_count() - 1;
    joints_ = task.joint_count();
    variables_ = intervals_ + joints_;
    peak_rows_ = joints_ * 3 * options_.peaks_per_constraint;
    constraints_ = peak_rows_ + relative_rows(intervals_, joints_);
  }

  int variables() const { return variables_; }
  int constraints() const { return constraints_; }
  int evaluations() const { return evaluations_; }

  double objective(const double* x, double* gradient) {
    evaluate(x);
    if (gradient != nullptr) std::copy(objective_gradient_.begin(), objective_gradient_.end(), gradient);
    return objective_value_;
  }

  void constraint_values(const double* x, double* result, double* gradient) {
    evaluate(x);
    std::copy(constraint_values_.begin(), constraint_values_.end(), result);
    if (gradient != nullptr) std::copy(constraint_gradient_.begin(), constraint_gradient_.end(), gradient);
  }

  static Candidate candidate(const Task& task, const double* x) {
    const auto intervals = static_cast<std::size_t>(task.knot_count() - 1);
    Candidate c;
    c.intervals.assign(x, x + intervals);
    c.sigma.assign(x + intervals, x + intervals + static_cast<std::size_t>(task.joint_count()));
    return c;
  }

 private:
  void evaluate(const double* x) {
    const auto n = static_cast<std::size_t>(variables_);
    if (!last_x_.empty() && std::equal(last_x_.begin(), last_x_.end(), x)) return;
    last_x_.assign(x, x + n);
    ++evaluations_;
    objective_gradient_.assign(n, 0.0);
    constraint_values_.assign(static_cast<std::size_t>(constraints_), 0.0);
    constraint_gradient_.assign(static_cast<std::size_t>(constraints_) * n, 0.0);
    relative_constraints(effective(task_, options_.relative), x, intervals_, joints_, variables_, &constraint_values_[static_cast<std::size_t>(peak_rows_)],
                         &constraint_gradient_[static_cast<std::size_t>(peak_rows_) * n]);

    const Candidate c = candidate(task_, x);
    std::vector<JointSensitivity> sensitivities;
    const Result<Trajectory> built = interpolate(problem_for(task_, c), &sensitivities);
    if (!built) {
      // Outside where the system is solvable (σ too large for these intervals): tell
      // SLSQP the point is bad without inventing a gradient.
      objective_value_ = 1e10;
      std::fill(constraint_values_.begin(), constraint_values_.begin() + peak_rows_, 1e3);
      return;
    }
    const Trajectory& trajectory = *built;
    const double duration = trajectory.duration();
    // ∂/∂(h_1 … h_{m−1}, σ_joint) of one joint's values
    const auto parameters = static_cast<std::size_t>(intervals_ + 1);

    double jerk_index = 0.0;
    std::vector<double> jerk_index_gradient(n, 0.0);
    const QuadratureNodes nodes = objective_.mode == Objective::Mode::min_time
                                      ? QuadratureNodes{}
                                      : jerk_quadrature(trajectory.knots, options_.analysis.quadrature_pieces);
    std::vector<double> jerks(nodes.times.size());
    std::vector<double> jerk_gradients(nodes.times.size() * parameters);
    std::vector<double> peak_times;
    std::vector<double> peak_values;
    std::vector<double> peak_gradients;
    std::size_t row = 0;
    for (int j = 0; j < joints_; ++j) {
      const JointSensitivity& sensitivity = sensitivities[static_cast<std::size_t>(j)];
      const auto sigma_column = static_cast<std::size_t>(intervals_ + j);

      // Peak constraints: |extremum| / limit − 1 ≤ 0 for the largest few extrema.
      const JointExtrema found = joint_extrema(trajectory, j, options_.analysis);
      for (int k = 1; k <= 3; ++k) {
        const double limit = planning_limit(*task_.limits, j, k);
        const std::vector<Extremum> peaks = largest_extrema(found.of_order[k], options_.peaks_per_constraint);
        peak_times.clear();
        for (const Extremum& e : peaks) peak_times.push_back(e.time);
        peak_values.resize(peaks.size());
        peak_gradients.resize(peaks.size() * parameters);
        parameter_gradients(trajectory, sensitivity, j, k, peak_times, peak_values.data(), peak_gradients.data());
        for (std::size_t p = 0; p < peaks.size(); ++p) {
          const Extremum& e = peaks[p];
          const double* at = &peak_gradients[p * parameters];
          constraint_values_[row] = std::abs(e.value) / limit - 1.0;
          const double scale = (e.value >= 0.0 ? 1.0 : -1.0) / limit;
          // At t = T the peak's time moves with every interval: dT/dh_l = 1.
          const double end_slope = e.time == duration ? trajectory.derivative(j, k + 1, duration) : 0.0;
          double* out = &constraint_gradient_[row * n];
          for (int l = 0; l < intervals_; ++l) out[l] = scale * (at[l] + end_slope);
          out[sigma_column] = scale * at[intervals_];
          ++row;
        }
      }

      if (objective_.mode == Objective::Mode::min_time) continue;  // JM is not needed
      // JM_j = √(I/T), I = ∫ q'''² dt; dI/dp = ∫ 2 q''' ∂q'''/∂p dt + q'''(T)²·dT/dp.
      double integral = 0.0;
      std::vector<double> integral_gradient(parameters, 0.0);
      parameter_gradients(trajectory, sensitivity, j, 3, nodes.times, jerks.data(), jerk_gradients.data());
      for (std::size_t q = 0; q < jerks.size(); ++q) {
        const double weight = nodes.weights[q];
        integral += weight * jerks[q] * jerks[q];
        const double* at = &jerk_gradients[q * parameters];
        for (std::size_t p = 0; p < parameters; ++p) integral_gradient[p] += weight * 2.0 * jerks[q] * at[p];
      }
      const double end_jerk = trajectory.derivative(j, 3, duration);
      const double rms = std::sqrt(integral / duration);
      jerk_index += rms;
      if (rms > 0.0) {
        for (int l = 0; l < intervals_; ++l) {
          const double d_integral = integral_gradient[static_cast<std::size_t>(l)] + end_jerk * end_jerk;
          jerk_index_gradient[static_cast<std::size_t>(l)] +=
              (d_integral / duration - integral / (duration * duration)) / (2.0 * rms);
        }
        jerk_index_gradient[sigma_column] +=
            integral_gradient[parameters - 1] / duration / (2.0 * rms);
      }
    }

    switch (objective_.mode) {
      case Objective::Mode::weighted:
        objective_value_ = objective_.time_weight * duration + objective_.jerk_weight * jerk_index;
        for (std::size_t p = 0; p < n; ++p) {
          objective_gradient_[p] = objective_.jerk_weight * jerk_index_gradient[p] +
                                   (p < static_cast<std::size_t>(intervals_) ? objective_.time_weight : 0.0);
        }
        break;
      case Objective::Mode::total_time:
        objective_value_ = jerk_index;
        objective_gradient_ = jerk_index_gradient;
        break;
      case Objective::Mode::min_time:
        objective_value_ = duration;
        for (int l = 0; l < intervals_; ++l) objective_gradient_[static_cast<std::size_t>(l)] = 1.0;
        break;
    }
  }

  const Task& task_;
  Objective objective_;
  OptimizeOptions options_;
  int intervals_ = 0;
  int joints_ = 0;
  int variables_ = 0;
  int peak_rows_ = 0;
  int constraints_ = 0;
  int evaluations_ = 0;
  std::vector<double> last_x_;
  double objective_value_ = 0.0;
  std::vector<double> objective_gradient_;
  std::vector<double> constraint_values_;
  std::vector<double> constraint_gradient_;
};

std::string describe(nlopt::result result) {
  switch (result) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "objective reached its stop value";
    case nlopt::FTOL_REACHED: return "objective converged (relative tolerance)";
    case nlopt::XTOL_REACHED: return "variables converged (relative tolerance)";
    case nlopt::MAXEVAL_REACHED: return "evaluation limit reached";
    case nlopt::MAXTIME_REACHED: return "time limit reached";
    case nlopt::ROUNDOFF_LIMITED: return "stopped by round-off";
    case nlopt::FORCED_STOP: return "forced stop";
    default: return "failed (" + std::to_string(static_cast<int>(result)) + ")";
  }
}

// The same problem for a representation without analytic gradients (the spline
// baselines): the variables are the intervals only, gradients central differences.
class IntervalProblem {
 public:
  IntervalProblem(const Task& task, const Objective& objective, const OptimizeOptions& options,
                  const IntervalBuilder& build)
      : task_(task), objective_(objective), options_(options), build_(build) {}

  int variables() const { return task_.knot_count() - 1; }
  int peak_rows() const { return task_.joint_count() * 3 * options_.peaks_per_constraint; }
  int constraints() const { return peak_rows() + relative_rows(variables(), 0); }
  int evaluations() const { return evaluations_; }

  double objective(const double* x, double* gradient) {
    evaluate(x);
    if (gradient != nullptr) std::copy(objective_gradient_.begin(), objective_gradient_.end(), gradient);
    return value_.objective;
  }
  void constraint_values(const double* x, double* result, double* gradient) {
    evaluate(x);
    std::copy(value_.constraints.begin(), value_.constraints.end(), result);
    if (gradient != nullptr) std::copy(jacobian_.begin(), jacobian_.end(), gradient);
  }

 private:
  struct Values {
    double objective = 0.0;
    std::vector<double> constraints;
  };

  Values values_at(const std::vector<double>& intervals) {
    ++evaluations_;
    Values v;
    v.constraints.assign(static_cast<std::size_t>(constraints()), 1e3);
    std::vector<double> unused(static_cast<std::size_t>(relative_rows(variables(), 0) * variables()));
    relative_constraints(effective(task_, options_.relative), intervals.data(), variables(), 0, variables(),
                         &v.constraints[static_cast<std::size_t>(peak_rows())], unused.data());
    const Result<std::unique_ptr<Profiles>> built = build_(intervals);
    if (!built) {
      v.objective = 1e10;
      return v;
    }
    const Profiles& profiles = **built;
    const double duration = profiles.duration();
    const double jerk_index = analyze(profiles, options_.analysis).jerk_index;
    v.objective = objective_.mode == Objective::Mode::total_time ? jerk_index
                  : objective_.mode == Objective::Mode::min_time
                      ? duration
                      : objective_.time_weight * duration + objective_.jerk_weight * jerk_index;
    std::size_t row = 0;
    for (int j = 0; j < profiles.joint_count(); ++j) {
      const JointExtrema found = joint_extrema(profiles, j, options_.analysis);
      for (int k = 1; k <= 3; ++k) {
        const double limit = planning_limit(*task_.limits, j, k);
        for (const Extremum& e : largest_extrema(found.of_order[k], options_.peaks_per_constraint)) {
          v.constraints[row++] = std::abs(e.value) / limit - 1.0;
        }
      }
    }
    return v;
  }

  void evaluate(const double* x) {
    const auto n = static_cast<std::size_t>(variables());
    if (!last_x_.empty() && std::equal(last_x_.begin(), last_x_.end(), x)) return;
    last_x_.assign(x, x + n);
    value_ = values_at(last_x_);
    objective_gradient_.assign(n, 0.0);
    jacobian_.assign(value_.constraints.size() * n, 0.0);
    for (std::size_t p = 0; p < n; ++p) {
      const double step = 1e-6 * std::max(1.0, last_x_[p]);
      std::vector<double> up = last_x_;
      std::vector<double> down = last_x_;
      up[p] += step;
      down[p] -= step;
      const Values plus = values_at(up);
      const Values minus = values_at(down);
      objective_gradient_[p] = (plus.objective - minus.objective) / (2 * step);
      for (std::size_t c = 0; c < value_.constraints.size(); ++c) {
        jacobian_[c * n + p] = (plus.constraints[c] - minus.constraints[c]) / (2 * step);
      }
    }
  }

  const Task& task_;
  Objective objective_;
  OptimizeOptions options_;
  const IntervalBuilder& build_;
  int evaluations_ = 0;
  std::vector<double> last_x_;
  Values value_;
  std::vector<double> objective_gradient_;
  std::vector<double> jacobian_;
};

struct Solved {
  std::string status;
  double objective = 0.0;
  int iterations = 0;
  bool converged = false;  // stopped on a tolerance
};

// SLSQP on any problem that gives objective(x, gradient) and constraint_values(x,
// result, jacobian); x holds the start and receives the solution.
//
// SLSQP is not scale-invariant (its first quasi-Newton model is the identity, its
// tolerances partly absolute), so it sees the variables in units of the start's mean
// interval and the objective in units of its value at the start: the same task in deg
// or rad, in s or in tenths of s, is then the same problem to the last digit that
// matters, and gives the same plan. The constraints are ratios already.
template <typename P>
Solved run_slsqp(P& problem, const Objective& objective, const OptimizeOptions& options, std::vector<double>& x,
                 const std::vector<double>& lower, const std::vector<double>& upper, std::size_t interval_count) {
  const auto variables = static_cast<unsigned>(x.size());
  struct Scaled {
    P* problem = nullptr;
    double time = 1.0;       // seconds per internal unit
    double objective = 1.0;  // objective per internal unit
    std::vector<double> point;
    double total = 0.0;      // fixed T, internal units
    unsigned intervals = 0;
    const double* unscale(const double* internal) {
      for (std::size_t p = 0; p < point.size(); ++p) point[p] = internal[p] * time;
      return point.data();
    }
  } scaled;
  scaled.problem = &problem;
  scaled.intervals = static_cast<unsigned>(interval_count);
  scaled.time = std::accumulate(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(interval_count), 0.0) /
                static_cast<double>(interval_count);
  if (!(scaled.time > 0.0) || !std::isfinite(scaled.time)) scaled.time = 1.0;
  scaled.point.resize(x.size());
  // The objective per internal unit: its largest slope at the start, so that the first
  // quasi-Newton step is about one mean interval whatever the units.
  std::vector<double> slope(x.size());
  const double at_start = problem.objective(x.data(), slope.data());
  double steepest = 0.0;
  for (const double g : slope) steepest = std::max(steepest, std::abs(g) * scaled.time);
  scaled.objective = at_start < 1e9 && steepest > 0.0 && std::isfinite(steepest) ? steepest : 1.0;
  scaled.total = objective.total_time / scaled.time;
  std::vector<double> internal(x.size());
  std::vector<double> low(x.size());
  std::vector<double> high(x.size());
  for (std::size_t p = 0; p < x.size(); ++p) {
    low[p] = lower[p] / scaled.time;
    high[p] = upper[p] / scaled.time;
    internal[p] = std::clamp(x[p] / scaled.time, low[p], high[p]);
  }

  nlopt::opt solver(nlopt::LD_SLSQP, variables);
  solver.set_lower_bounds(low);
  solver.set_upper_bounds(high);
  solver.set_min_objective(
      [](unsigned n, const double* point, double* gradient, void* data) {
        auto* s = static_cast<Scaled*>(data);
        const double value = s->problem->objective(s->unscale(point), gradient);
        if (gradient != nullptr) {
          for (unsigned p = 0; p < n; ++p) gradient[p] *= s->time / s->objective;
        }
        return value / s->objective;
      },
      &scaled);
  solver.add_inequality_mconstraint(
      [](unsigned m, double* result, unsigned n, const double* point, double* gradient, void* data) {
        auto* s = static_cast<Scaled*>(data);
        s->problem->constraint_values(s->unscale(point), result, gradient);
        if (gradient != nullptr) {
          for (std::size_t e = 0; e < static_cast<std::size_t>(m) * n; ++e) gradient[e] *= s->time;
        }
      },
      &scaled, std::vector<double>(static_cast<std::size_t>(problem.constraints()), 1e-9));
  if (objective.mode == Objective::Mode::total_time) {
    solver.add_equality_constraint(
        [](unsigned n, const double* point, double* gradient, void* data) {
          const auto* s = static_cast<const Scaled*>(data);
          if (gradient != nullptr) {
            for (unsigned p = 0; p < n; ++p) gradient[p] = p < s->intervals ? 1.0 : 0.0;
          }
          return std::accumulate(point, point + s->intervals, 0.0) - s->total;
        },
        &scaled, 1e-9);
  }
  solver.set_ftol_rel(options.relative_tolerance);
  solver.set_xtol_rel(options.relative_tolerance);
  solver.set_maxeval(options.max_evaluations);

  Solved solved;
  // SLSQP's quasi-Newton model starts as the identity and can stop on the relative
  // tolerance while it is still poor: a restart from where it stopped, with a fresh
  // model, goes on while it improves by more than the tolerance (at most a few times).
  double previous = HUGE_VAL;
  for (int run = 0; run < 4; ++run) {
    std::vector<double> trial = internal;
    double value = HUGE_VAL;
    bool stopped = false;
    try {
      const nlopt::result result = solver.optimize(trial, value);
      solved.status = describe(result);
      solved.converged = result == nlopt::SUCCESS || result == nlopt::FTOL_REACHED || result == nlopt::XTOL_REACHED;
    } catch (const nlopt::roundoff_limited&) {
      solved.status = describe(nlopt::ROUNDOFF_LIMITED);
      stopped = true;
    } catch (const std::exception& error) {
      solved.status = std::string("failed: ") + error.what();
      stopped = true;
    }
    solved.iterations += solver.get_numevals();
    if (run > 0 && !(value < previous)) break;  // a restart that did not help is dropped
    internal = trial;
    solved.objective = value * scaled.objective;
    if (stopped || !solved.converged || !(value < previous - 10.0 * options.relative_tolerance * std::abs(value))) break;
    previous = value;
  }
  // On an exception NLopt leaves the last point it tried in internal; the caller
  // certifies whatever comes back.
  for (std::size_t p = 0; p < x.size(); ++p) x[p] = internal[p] * scaled.time;
  return solved;
}

// SLSQP's equality constraint can be left unmet when it stops early; a JM at another
// T is not an answer at this one.
std::optional<Error> total_time_missed(const Objective& objective, double duration, const std::string& status) {
  if (objective.mode != Objective::Mode::total_time) return std::nullopt;
  if (std::abs(duration - objective.total_time) <= 1e-6 * objective.total_time) return std::nullopt;
  return Error{"infeasible: the optimiser (" + status + ") ended at T = " + format_number(duration) +
               " s, not the fixed " + format_number(objective.total_time) + " s",
               ErrorCode::infeasible};
}

double objective_value(const Objective& objective, double duration, double jerk_index) {
  switch (objective.mode) {
    case Objective::Mode::total_time: return jerk_index;
    case Objective::Mode::min_time: return duration;
    case Objective::Mode::weighted: break;
  }
  return objective.time_weight * duration + objective.jerk_weight * jerk_index;
}

// The time stretch that puts the binding peak exactly on its planning limit.
double stretch_to_planning_limits(const Task& task, const Metrics& metrics) {
  return stretch_to_share_of_limits(task, metrics, 1.0 - kPlanningMargin);
}

bool within_planning_limits(const Task& task, const Metrics& metrics) {
  return worst_utilisation(task, metrics).ratio() <= 1.0 - 0.5 * kPlanningMargin;
}

// The verdict's grid and refinement for the limited orders only: what fit_to_limits
// needs of a trajectory (its peaks of v, a and j), without positions.
constexpr AnalysisOptions kLimitsAnalysis{.lowest_order = 1};

// Scales c in time (both ways) until its binding limit sits on its planning limit:
// derivative k scales as 1/s^k when every interval and σ scale by s, so with null
// boundary values one step is exact and is not analysed again (its peaks are the
// analysed ones over s^k; every caller certifies what it keeps); other boundary values
// take a few. The shortest stretch that met every limit is the answer.
Result<Candidate> fit_to_limits(const Task& task, Candidate c) {
  const bool exact = task.stretches_exactly();
  std::optional<Candidate> fitted;
  double fitted_time = HUGE_VAL;
  std::optional<Error> failure;
  double previous_factor = HUGE_VAL;
  for (int round = 0; round < 24; ++round) {
    const Result<Trajectory> trajectory = interpolate(problem_for(task, c));
    if (!trajectory) {
      failure = trajectory.error();
      break;
    }
    const Metrics metrics = analyze(*trajectory, kLimitsAnalysis);
    const double factor = stretch_to_planning_limits(task, metrics);
    if (exact && factor > 1e-3 && factor < 1e3) {
      stretch(c, factor);
      return c;
    }
    // A boundary value the stretch cannot scale (a prescribed moving start) can make
    // the peaks grow with the stretch: then no stretch will do.
    if (round > 0 && !fitted && factor >= previous_factor) break;
    previous_factor = factor;
    if (within_planning_limits(task, metrics) && metrics.duration < fitted_time) {
      fitted = c;
      fitted_time = metrics.duration;
    }
    // No motion at all (every peak 0): nothing to fit.
    if (!(factor > 0.0)) return c;
    if (fitted && std::abs(factor - 1.0) < 1e-9) break;
    stretch(c, std::clamp(factor, 1e-3, 1e3));
  }
  if (fitted) return *fitted;
  if (failure) return *failure;
  const Result<Trajectory> last = interpolate(problem_for(task, c));
  if (!last) return last.error();
  const Utilisation worst = worst_utilisation(task, analyze(*last));
  return Error{"infeasible: no stretch in time meets the limits; worst is joint " +
               task.joints[static_cast<std::size_t>(worst.joint)] + " " + std::string(derivative_name(worst.order)) +
               " at " + format_number(worst.ratio() * 100.0) + "% of its limit",
               ErrorCode::infeasible};
}

void scale_to_total_time(Candidate& c, const Objective& objective) {
  if (objective.mode != Objective::Mode::total_time) return;
  stretch(c, objective.total_time / std::accumulate(c.intervals.begin(), c.intervals.end(), 0.0));
}

// Into the task's absolute bounds (never the other way round: a start outside them is
// moved, the bounds stay), σ also into the relative ones around the mean interval.
void clamp_to_bounds(const Task& task, Candidate& c, const RelativeBounds& relative = {}) {
  for (double& h : c.intervals) h = std::clamp(h, task.bounds.interval.first, task.bounds.interval.second);
  const double mean = std::accumulate(c.intervals.begin(), c.intervals.end(), 0.0) /
                      static_cast<double>(c.intervals.size());
  for (double& s : c.sigma) {
    s = std::clamp(s, relative.sigma_low * mean, relative.sigma_high * mean);
    s = std::clamp(s, task.bounds.sigma.first, task.bounds.sigma.second);
  }
}

// Uniform in [0, 1) from the generator's bits: std::uniform_real_distribution is not
// the same across standard libraries, and a seed should name the same starts anywhere.
double unit_uniform(std::mt19937_64& random) { return static_cast<double>(random() >> 11) * 0x1.0p-53; }

// A random start: every interval and σ of the first start times a log-uniform factor
// in [1/3, 3] (the box NSGA-II searches, pareto.cpp), clamped to the bounds, then fitted
// to the limits and scaled to a fixed total time like the first. A draw whose system
// cannot be solved is drawn again, a few times.
std::optional<Candidate> draw_start(const Task& task, const Objective& objective, const Candidate& first,
                                    std::mt19937_64& random) {
  const double spread = std::log(3.0);
  const auto perturb = [&](double value, const std::pair<double, double>& range) {
    return std::clamp(value * std::exp(spread * (2.0 * unit_uniform(random) - 1.0)), range.first, range.second);
  };
  for (int attempt = 0; attempt < 8; ++attempt) {
    Candidate c = first;
    for (double& h : c.intervals) h = perturb(h, task.bounds.interval);
    for (double& s : c.sigma) s = perturb(s, task.bounds.sigma);
    Result<Candidate> fitted = fit_to_limits(task, std::move(c));
    if (fitted) clamp_to_bounds(task, *fitted, effective(task, {}));
    if (!fitted) continue;
    scale_to_total_time(*fitted, objective);
    return std::move(fitted).value();
  }
  return std::nullopt;
}

// One start's end: the verified result, or why it is not one.
template <typename R>
struct Attempt {
  Result<R> result;
  bool converged = false;
  double value = HUGE_VAL;  // the objective by the full analysis, when result holds
  int evaluations = 0;
  int iterations = 0;
};

// A start's end may win only once the one verdict (safety.hpp), drawn from the full
// analysis rather than the optimiser's coarser one, finds every limit met, and the
// fixed T is kept. verdict is certify(result's trajectory, task).
template <typename R>
void conclude(Attempt<R>& attempt, R result, const Objective& objective, const SafetyReport& verdict,
              const Solved& solved, const char* method) {
  const Metrics& metrics = verdict.metrics;
  if (!verdict.safe()) {
    // An NLopt exception ("failed: …") is the solver's failure, not evidence of infeasibility.
    const bool failed = solved.status.rfind("failed", 0) == 0;
    attempt.result =
        Error{"infeasible: the optimiser (" + solved.status + ") ended with " + verdict.first_failure(),
              failed ? ErrorCode::solver_failure : ErrorCode::infeasible};
    return;
  }
  if (auto missed = total_time_missed(objective, metrics.duration, solved.status)) {
    attempt.result = *missed;
    return;
  }
  result.report.method = method;
  result.report.status = solved.status;
  result.report.evaluations = attempt.evaluations;
  result.report.iterations = solved.iterations;
  result.report.objective = solved.objective;
  attempt.value = objective_value(objective, metrics.duration, metrics.jerk_index);
  attempt.result = std::move(result);
}

// Runs solve from the first start and options.starts − 1 drawn ones, and keeps the
// best verified end (ties, within the relative tolerance: the earliest). With no
// start feasible, the first start's error is the one returned, so one start behaves
// as before multi-start existed.
template <typename R, typename Solve>
Result<R> best_of_starts(const Task& task, const Objective& objective, const OptimizeOptions& options,
                         const Candidate& first, Solve solve) {
  StartsReport starts;
  starts.starts = std::max(options.starts, 1);
  std::mt19937_64 random(options.seed);
  std::optional<R> best;
  double best_value = HUGE_VAL;
  std::optional<Error> first_error;
  int evaluations = 0;
  int iterations = 0;
  for (int k = 0; k < starts.starts; ++k) {
    const std::optional<Candidate> start =
        k == 0 ? std::optional<Candidate>(first) : draw_start(task, objective, first, random);
    if (start) {
      Attempt<R> attempt = solve(*start);
      evaluations += attempt.evaluations;
      iterations += attempt.iterations;
      if (attempt.converged) ++starts.converged;
      starts.values.push_back(attempt.result ? attempt.value : HUGE_VAL);
      if (attempt.result) {
        ++starts.feasible;
        // A later start must win by more than the solver's own tolerance: below that,
        // ends differ by where SLSQP happened to stop, not by which valley they are in.
        if (!best || attempt.value < best_value - options.relative_tolerance * std::abs(best_value)) {
          best = std::move(attempt.result).value();
          best_value = attempt.value;
          starts.best = k;
        }
      } else if (k == 0) {
        first_error = attempt.result.error();
      }
    }
    if (options.progress) options.progress(k + 1, starts.starts);
  }
  if (!best) {
    Error error = first_error.value_or(Error{"infeasible: no start met every limit", ErrorCode::infeasible});
    if (starts.starts > 1) error.message += " (none of " + std::to_string(starts.starts) + " starts met every limit)";
    return error;
  }
  if (starts.starts > 1) {
    best->report.evaluations = evaluations;
    best->report.iterations = iterations;
    best->report.status = "best of " + std::to_string(starts.starts) + " starts, start " + std::to_string(starts.best) +
                          " (" + std::to_string(starts.feasible) + " feasible, " + std::to_string(starts.converged) +
                          " converged): " + best->report.status;
  }
  best->starts = starts;
  return std::move(best).value();
}

}  // namespace

namespace {

// Where both optimisers start: a task whose limits some stretch in time can meet, and
// the feasible start (or the caller's), scaled to a fixed total time.
Result<Candidate> starting_point(const Task& task, const OptimizeOptions& options) {
  if (!task.limits) {
    return Error{task.source + ": limits: missing; the planner needs velocity, acceleration and jerk limits"};
  }
  if (auto error = hopeless(task)) return *error;
  return options.start ? Result<Candidate>(*options.start) : feasible_start(task);
}

}  // namespace

Result<OptimizedIntervals> optimize_intervals(const Task& task, const Objective& objective, const IntervalBuilder& build,
                                              const OptimizeOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  Result<Candidate> start = starting_point(task, options);
  if (!start) return start.error();
  clamp_to_bounds(task, *start, effective(task, options.relative));
  scale_to_total_time(*start, objective);
  Result<OptimizedIntervals> best =
      best_of_starts<OptimizedIntervals>(task, objective, options, *start, [&](const Candidate& initial) {
        Attempt<OptimizedIntervals> attempt{Error{}};
        std::vector<double> x = initial.intervals;
        std::vector<double> lower(x.size());
        std::vector<double> upper(x.size());
        for (std::size_t p = 0; p < x.size(); ++p) {
          lower[p] = task.bounds.interval.first;
          upper[p] = task.bounds.interval.second;
        }
        IntervalProblem problem(task, objective, options, build);
        const Solved solved = run_slsqp(problem, objective, options, x, lower, upper, x.size());
        attempt.converged = solved.converged;
        attempt.evaluations = problem.evaluations();
        attempt.iterations = solved.iterations;

        Result<std::unique_ptr<Profiles>> built = build(x);
        if (!built) {
          attempt.result = built.error();
          return attempt;
        }
        OptimizedIntervals result;
        result.intervals = x;
        result.trajectory = std::move(built).value();
        const SafetyReport verdict = certify(*result.trajectory, task);
        conclude(attempt, std::move(result), objective, verdict, solved, "slsqp (finite differences)");
        return attempt;
      });
  if (best) best->report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return best;
}

ProblemPoint evaluate_problem(const Task& task, const Objective& objective, const OptimizeOptions& options,
                              const std::vector<double>& x) {
  Problem problem(task, objective, options);
  ProblemPoint point;
  point.gradient.resize(x.size());
  point.constraints.resize(static_cast<std::size_t>(problem.constraints()));
  point.jacobian.resize(point.constraints.size() * x.size());
  point.objective = problem.objective(x.data(), point.gradient.data());
  problem.constraint_values(x.data(), point.constraints.data(), point.jacobian.data());
  return point;
}

Utilisation worst_utilisation(const Task& task, const Metrics& metrics) {
  Utilisation worst;
  if (!task.limits) return worst;
  for (int j = 0; j < static_cast<int>(metrics.joints.size()); ++j) {
    for (int k = 1; k <= 3; ++k) {
      const Utilisation u{j, k, peak_of(metrics.joints[static_cast<std::size_t>(j)], k),
                          limit_of(*task.limits, j, k)};
      if (worst.joint < 0 || u.ratio() > worst.ratio()) worst = u;
    }
  }
  return worst;
}

double stretch_to_limits(const Task& task, const Metrics& metrics) { return stretch_to_share_of_limits(task, metrics, 1.0); }

void stretch(Candidate& candidate, double factor) {
  for (double& h : candidate.intervals) h *= factor;
  for (double& s : candidate.sigma) s *= factor;
}

Result<Candidate> feasible_start(const Task& task) {
  if (!task.limits) {
    return Error{task.source + ": limits: missing; the planner needs velocity, acceleration and jerk limits"};
  }
  if (auto error = hopeless(task)) return *error;
  const int m = task.knot_count();
  const int n = task.joint_count();
  // Each interval gets the time its largest move would take at full speed; intervals
  // without motion get a tenth of the mean so that no knot pair collapses.
  Candidate c;
  for (int i = 0; i + 1 < m; ++i) {
    double needed = 0.0;
    for (int j = 0; j < n; ++j) {
      needed = std::max(needed, std::abs(task.waypoints(i + 1, j) - task.waypoints(i, j)) /
                                    task.limits->velocity[static_cast<std::size_t>(j)]);
    }
    c.intervals.push_back(needed);
  }
  const double mean = std::accumulate(c.intervals.begin(), c.intervals.end(), 0.0) / (m - 1);
  for (double& h : c.intervals) h = mean > 0.0 ? std::max(h, 0.1 * mean) : 1.0;
  // σ about half the mean interval: the PUMA optimum's ratio, and well conditioned for
  // every kernel and form (the system's conditioning depends on σ/h only). A shape
  // whose system is not solvable there tries smaller ratios before giving up.
  const double typical = std::accumulate(c.intervals.begin(), c.intervals.end(), 0.0) / (m - 1);
  std::optional<Error> first_failure;
  for (const double ratio : {0.5, 0.25, 0.125, 1.0, 0.06, 0.03}) {
    c.sigma.assign(static_cast<std::size_t>(n), ratio * typical);
    if (const Result<Trajectory> trial = interpolate(problem_for(task, c)); !trial) {
      if (!first_failure) first_failure = trial.error();
      continue;
    }
    return fit_to_limits(task, std::move(c));
  }
  return Error{first_failure->message + "; no sigma from 0.03 to 1 times the mean interval (" +
               format_number(typical) + " s) gives a solvable system",
               ErrorCode::ill_conditioned};
}

namespace {

// One SLSQP run of the RBF problem from `initial`, its end certified.
Attempt<Optimized> solve_rbf(const Task& task, const Objective& objective, const OptimizeOptions& options,
                             const Candidate& initial) {
  Attempt<Optimized> attempt{Error{}};
  Problem problem(task, objective, options);
  const auto variables = static_cast<unsigned>(problem.variables());
  std::vector<double> x = initial.intervals;
  x.insert(x.end(), initial.sigma.begin(), initial.sigma.end());
  std::vector<double> lower(variables);
  std::vector<double> upper(variables);
  for (unsigned p = 0; p < variables; ++p) {
    const auto& range = p < initial.intervals.size() ? task.bounds.interval : task.bounds.sigma;
    lower[p] = range.first;
    upper[p] = range.second;
  }

  const Solved solved = run_slsqp(problem, objective, options, x, lower, upper, initial.intervals.size());
  attempt.converged = solved.converged;
  attempt.evaluations = problem.evaluations();
  attempt.iterations = solved.iterations;
  Optimized result;
  result.parameters = Problem::candidate(task, x.data());
  Result<Trajectory> trajectory = interpolate(problem_for(task, result.parameters));
  if (!trajectory) {
    attempt.result = trajectory.error();
    return attempt;
  }
  result.trajectory = std::move(trajectory).value();
  SafetyReport verdict = certify(result.trajectory, task);
  if (objective.mode != Objective::Mode::total_time && !verdict.safe()) {
    // T is free: an end a little over a limit (SLSQP's last step, or a peak its coarser
    // analysis did not see) is stretched onto the limits rather than thrown away.
    if (const Result<Candidate> fitted = fit_to_limits(task, result.parameters)) {
      if (Result<Trajectory> refitted = interpolate(problem_for(task, *fitted))) {
        result.parameters = *fitted;
        result.trajectory = std::move(refitted).value();
        verdict = certify(result.trajectory, task);
      }
    }
  }
  conclude(attempt, std::move(result), objective, verdict, solved, "slsqp");
  return attempt;
}

// Evaluations per minimum-time SLSQP run (shortest_stretch, and the JM seeds of polish):
// the best shape a run tried is kept, so a longer run mostly zigzags at its end.
constexpr int kPolishEvaluations = 100;

// Minimum time as a problem at a fixed T. Stretching a shape by s divides its k-th
// derivative by s^k (exactly, with null end values), so the shortest stretch of a shape
// that meets its limits is z = max over joints and k of (peak/limit)^(1/k), and the
// minimum time is T·min z over the shapes at this T. SLSQP minimises z in epigraph form,
// (peak/limit)^(1/k) − z ≤ 0, every row in the same unit (a time ratio). On the random
// tasks min Σh under the peak rows stopped up to 40 % above the shortest T; this,
// with the best tried shape kept (below), lands within 0.5 % of the probes in most.
// Variables: the intervals, σ, and w = z·unit (a time, so that run_slsqp's scaling by
// the mean interval makes it z again when unit is that mean).
class ScaleProblem {
 public:
  ScaleProblem(const Task& task, const OptimizeOptions& options, double unit)
      : inner_(task, Objective{Objective::Mode::min_time, 1.0, 0.0, 0.0}, options),
        peaks_(options.peaks_per_constraint),
        peak_rows_(task.joint_count() * 3 * options.peaks_per_constraint),
        unit_(unit) {}

  int variables() const { return inner_.variables() + 1; }
  int constraints() const { return inner_.constraints(); }
  int evaluations() const { return inner_.evaluations(); }

  double objective(const double* x, double* gradient) {
    if (gradient != nullptr) {
      std::fill(gradient, gradient + variables(), 0.0);
      gradient[variables() - 1] = 1.0;
    }
    return x[variables() - 1];
  }

  // The shape's own z (w = 0 in the rows): where the start puts w.
  double scale_of(const double* x) {
    std::vector<double> values(static_cast<std::size_t>(constraints()));
    std::vector<double> point(x, x + variables());
    point.back() = 0.0;
    constraint_values(point.data(), values.data(), nullptr);
    return *std::max_element(values.begin(), values.begin() + peak_rows_);
  }

  void constraint_values(const double* x, double* result, double* gradient) {
    const auto inner = static_cast<std::size_t>(inner_.variables());
    const auto rows = static_cast<std::size_t>(constraints());
    jacobian_.resize(rows * inner);
    inner_.constraint_values(x, result, jacobian_.data());
    const double z = x[inner] / unit_;
    double shape_scale = 0.0;
    for (std::size_t r = 0; r < rows; ++r) {
      double factor = 1.0;  // d row / d inner row
      if (r < static_cast<std::size_t>(peak_rows_)) {
        const int k = static_cast<int>(r / static_cast<std::size_t>(peaks_)) % 3 + 1;
        const double ratio = result[r] + 1.0;
        if (ratio > 1e-12) {
          const double scale = std::pow(ratio, 1.0 / k);
          result[r] = scale - z;
          factor = scale / (k * ratio);
        } else {
          result[r] = -z;
          factor = 0.0;
        }
      }
      if (r < static_cast<std::size_t>(peak_rows_)) shape_scale = std::max(shape_scale, result[r] + z);
      if (gradient == nullptr) continue;
      double* out = gradient + r * (inner + 1);
      for (std::size_t p = 0; p < inner; ++p) out[p] = factor * jacobian_[r * inner + p];
      out[inner] = r < static_cast<std::size_t>(peak_rows_) ? -1.0 / unit_ : 0.0;
    }
    // Every shape SLSQP tries is a plan once stretched by its own scale, feasible for
    // SLSQP or not: the best of them is kept (SLSQP's own answer is its best feasible
    // iterate in (shape, z), often the start when it approaches from outside).
    const bool within_relative = std::all_of(result + peak_rows_, result + rows, [](double v) { return v <= 1e-9; });
    if (within_relative && shape_scale > 0.0 && shape_scale < best_scale_) {
      best_scale_ = shape_scale;
      best_.assign(x, x + inner);
    }
  }

  // The tried shape (intervals, σ) with the smallest scale; empty if none was solvable.
  const std::vector<double>& best_shape() const { return best_; }

 private:
  Problem inner_;
  int peaks_;
  int peak_rows_;
  double unit_;
  std::vector<double> jacobian_;
  std::vector<double> best_;
  double best_scale_ = HUGE_VAL;
};

// The shortest stretch of a shape at its own T (ScaleProblem), then that stretch fitted
// exactly onto the limits (fit_to_limits; iterated where end values do not scale) and
// certified.
Attempt<Optimized> shortest_stretch(const Task& task, const OptimizeOptions& options, const Candidate& initial) {
  Attempt<Optimized> attempt{Error{}};
  const double total = std::accumulate(initial.intervals.begin(), initial.intervals.end(), 0.0);
  const double unit = total / static_cast<double>(initial.intervals.size());
  ScaleProblem problem(task, options, unit);
  std::vector<double> x = initial.intervals;
  x.insert(x.end(), initial.sigma.begin(), initial.sigma.end());
  x.push_back(0.0);
  std::vector<double> lower(x.size());
  std::vector<double> upper(x.size());
  for (std::size_t p = 0; p + 1 < x.size(); ++p) {
    const auto& range = p < initial.intervals.size() ? task.bounds.interval : task.bounds.sigma;
    lower[p] = range.first;
    upper[p] = range.second;
  }
  lower.back() = 0.0;
  upper.back() = HUGE_VAL;
  x.back() = problem.scale_of(x.data()) * unit;
  const Solved solved = run_slsqp(problem, Objective{Objective::Mode::total_time, 0.0, 1.0, total}, options, x,
                                  lower, upper, initial.intervals.size());
  attempt.evaluations = problem.evaluations();
  attempt.iterations = solved.iterations;
  attempt.converged = solved.converged;
  if (!problem.best_shape().empty()) x = problem.best_shape();
  const Result<Candidate> fitted = fit_to_limits(task, Problem::candidate(task, x.data()));
  if (!fitted) {
    attempt.result = fitted.error();
    return attempt;
  }
  Result<Trajectory> trajectory = interpolate(problem_for(task, *fitted));
  if (!trajectory) {
    attempt.result = trajectory.error();
    return attempt;
  }
  Optimized result;
  result.parameters = *fitted;
  result.trajectory = std::move(trajectory).value();
  const SafetyReport verdict = certify(result.trajectory, task);
  conclude(attempt, std::move(result), Objective::min_time(), verdict, solved, "slsqp");
  return attempt;
}

// The shape SLSQP reaches minimising JM at the candidate's own T, within the limits
// or not (a seed for shortest_stretch: JM spreads the peaks and lands in other valleys).
Candidate smoothest_shape(const Task& task, const OptimizeOptions& options, const Candidate& initial, int& evaluations) {
  const double total = std::accumulate(initial.intervals.begin(), initial.intervals.end(), 0.0);
  const Objective goal{Objective::Mode::total_time, 0.0, 1.0, total};
  Problem problem(task, goal, options);
  std::vector<double> x = initial.intervals;
  x.insert(x.end(), initial.sigma.begin(), initial.sigma.end());
  std::vector<double> lower(x.size());
  std::vector<double> upper(x.size());
  for (std::size_t p = 0; p < x.size(); ++p) {
    const auto& range = p < initial.intervals.size() ? task.bounds.interval : task.bounds.sigma;
    lower[p] = range.first;
    upper[p] = range.second;
  }
  run_slsqp(problem, goal, options, x, lower, upper, initial.intervals.size());
  evaluations += problem.evaluations();
  return Problem::candidate(task, x.data());
}

// A candidate as a certified result without optimisation (a stretched or compressed plan).
std::optional<Optimized> certified(const Task& task, const Candidate& c) {
  Result<Trajectory> trajectory = interpolate(problem_for(task, c));
  if (!trajectory || !certify(*trajectory, task).safe()) return std::nullopt;
  Optimized result;
  result.parameters = c;
  result.trajectory = std::move(trajectory).value();
  return result;
}

// shortest_stretch is local, and its valleys are not JM's: minimising JM at a fixed T
// spreads the peaks over the motion, and from where it ends shortest_stretch often finds
// a shorter stretch than from where it started (on the random tasks, by up to 5 %).
// So after the starts, rounds of: JM at the current T from every start's shape (first
// round) or from the best shape (later rounds), each followed by shortest_stretch;
// the shortest certified plan wins. Stop when a round gains less than 0.1 %, after 6
// rounds, or when the rounds have spent options.polish_evaluations (a count, not a
// time, so that the answer does not depend on the machine's load). Each solve here is
// held to kPolishEvaluations: it is a seed or a step, the best shape it tried is kept,
// and the next round goes on from there. Measured on 60 random tasks (1 start): the
// first start's JM shape is what gains most often (16 of 65 runs, the best shape's 7),
// later rounds matter where end values do not scale (random-11-40); median
// evaluations 256 -> 236 -> 127 -> 138, same optimality. With 4 starts, the other
// starts' shapes too: 7 of the 10 plans that independent probes (other seeds) beat
// on 200 random tasks are no longer beaten, for about twice the evaluations.
// The first round also runs shortest_stretch directly (as the starts do) from
// starts / 4 more draws of the same stream: where the starts disagree the valleys are
// many, and a cheap extra start finds ones the starts' JM shapes miss (random-11-30:
// every start has σ above 0.5 h̄, the shortest plan is at 0.3 h̄). And the first
// start's shape gets a second JM solve at 0.99 T, a T the best plan cannot meet, where
// SLSQP must reshape rather than only smooth (the fixed-T probes' point; random-11-103:
// 10.28 -> 10.17 s). JM at 0.99 T instead of at T, or for every seed, loses as many
// tasks as it wins; in addition, for the first start only, no task becomes beaten.
void polish(const Task& task, const OptimizeOptions& options, const Candidate& origin, Optimized& best,
            int& evaluations) {
  OptimizeOptions local = options;
  local.progress = nullptr;
  local.max_evaluations = std::min(options.max_evaluations, kPolishEvaluations);
  for (int round = 0; round < 6; ++round) {
    const double T = best.trajectory.duration();
    std::optional<Optimized> next;
    // The first round from every start's shape (drawn again as best_of_starts drew
    // them: the same seed gives the same starts), later rounds from the best shape.
    // Each seed with the share of T its JM solve runs at.
    std::vector<std::pair<Candidate, double>> seeds;
    std::vector<Candidate> more_starts;
    if (round == 0) {
      seeds.emplace_back(origin, 1.0);
      std::mt19937_64 random(options.seed);
      for (int k = 1; k < options.starts + options.starts / 4; ++k) {
        if (std::optional<Candidate> drawn = draw_start(task, Objective{Objective::Mode::min_time, 1.0, 0.0, 0.0},
                                                         origin, random)) {
          if (k < options.starts) seeds.emplace_back(std::move(*drawn), 1.0);
          else more_starts.push_back(std::move(*drawn));
        }
      }
      seeds.emplace_back(origin, 0.99);
    } else {
      seeds.emplace_back(best.parameters, 1.0);
    }
    for (const auto& [from, share] : seeds) {
      if (evaluations >= options.polish_evaluations) {
        best.report.status += "; polishing stopped by its evaluation budget";
        return;
      }
      Candidate c = from;
      stretch(c, share * T / std::accumulate(c.intervals.begin(), c.intervals.end(), 0.0));
      c = smoothest_shape(task, local, c, evaluations);
      Attempt<Optimized> shorter = shortest_stretch(task, local, c);
      evaluations += shorter.evaluations;
      if (shorter.result && (!next || shorter.result->trajectory.duration() < next->trajectory.duration())) {
        next = std::move(shorter.result).value();
      }
    }
    for (const Candidate& from : more_starts) {
      if (evaluations >= options.polish_evaluations) break;
      Attempt<Optimized> shorter = shortest_stretch(task, local, from);
      evaluations += shorter.evaluations;
      if (shorter.result && (!next || shorter.result->trajectory.duration() < next->trajectory.duration())) {
        next = std::move(shorter.result).value();
      }
    }
    if (!next || !(next->trajectory.duration() < T * (1.0 - 1e-3))) return;
    next->report = best.report;
    next->starts = best.starts;
    best = std::move(*next);
  }
}

}  // namespace

Result<Optimized> optimize(const Task& task, const Objective& objective, const OptimizeOptions& options) {
  if (Result<bool> valid = validate(task); !valid) return valid.error();
  if (Result<bool> valid = validate(objective); !valid) return valid.error();
  const auto started = std::chrono::steady_clock::now();
  Result<Candidate> start = starting_point(task, options);
  if (!start) return start.error();
  clamp_to_bounds(task, *start, effective(task, options.relative));
  scale_to_total_time(*start, objective);
  // Minimum time: each start's shape at its own T, shortest stretch (ScaleProblem).
  const bool min_time = objective.mode == Objective::Mode::min_time;
  OptimizeOptions stretch_options = options;
  stretch_options.max_evaluations = std::min(options.max_evaluations, kPolishEvaluations);
  Result<Optimized> best = best_of_starts<Optimized>(task, objective, options, *start, [&](const Candidate& initial) {
    return min_time ? shortest_stretch(task, stretch_options, initial) : solve_rbf(task, objective, options, initial);
  });

  if (!best && objective.mode == Objective::Mode::total_time && !options.start) {
    // No start of SLSQP at this T met the limits. If a shorter plan exists, stretching
    // it to this T slows every derivative (by 1/s^k with null boundary values), and
    // from there SLSQP minimises JM at this T.
    // With the caller's starts: a min-time plan from fewer starts than found the T the
    // caller asks to exceed may well be longer than it (a false "infeasible").
    OptimizeOptions fastest_options = options;
    fastest_options.progress = nullptr;
    const Result<Optimized> fastest =
        optimize(task, Objective{Objective::Mode::min_time, 1.0, 0.0, 0.0}, fastest_options);
    if (fastest && fastest->trajectory.duration() <= objective.total_time) {
      Candidate c = fastest->parameters;
      stretch(c, objective.total_time / fastest->trajectory.duration());
      Attempt<Optimized> attempt = solve_rbf(task, objective, options, c);
      if (attempt.result) {
        attempt.result->report.status = "from the minimum-time plan stretched to T: " + attempt.result->report.status;
        best = std::move(attempt.result);
      } else if (std::optional<Optimized> stretched = certified(task, c)) {
        stretched->report.method = "slsqp";
        stretched->report.status = "the minimum-time plan stretched to T (SLSQP found nothing better)";
        best = std::move(*stretched);
      }
    }
  }
  // Every minimum-time plan is polished, also where every start ended on one T (to
  // 1e-5), which is no sign of one valley: random-11-221's four starts end on
  // 14.59212 s with three σ left where the first start put them, and the polish finds
  // 14.51197 s with one σ at its upper bound (the independent probes' plan). Skipping
  // it there saved 300 evaluations per such task and never cost 0.01 % on tasks 0–199.
  if (best && min_time) {
    int evaluations = 0;
    const double before = best->trajectory.duration();
    polish(task, options, *start, *best, evaluations);
    best->report.evaluations += evaluations;
    const double after = best->trajectory.duration();
    if (after < before) {
      best->report.status += "; then polished from JM shapes by " + format_number(100.0 * (1.0 - after / before)) + " %";
    }
  }
  if (best) {
    best->report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    best->report.objective = objective_value(objective, best->trajectory.duration(), analyze(best->trajectory).jerk_index);
  }
  return best;
}

}  // namespace mqrbf::planner
