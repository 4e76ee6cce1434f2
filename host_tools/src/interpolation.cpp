#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/LU>

#include "kernel_sigma.hpp"
#include "mqrbf/planner/trajectory.hpp"
#include "mqrbf/planner/text_format.hpp"

namespace mqrbf::planner {
namespace {

// One row of the interpolation system: the functional "order-th derivative at x",
// and the value it must take.
struct Condition {
  double x;
  int point;  // index of x in System::points
  int order;
  int waypoint_row;  // ≥ 0: the value is waypoints(row, joint); < 0: a boundary value
  const JointValues* boundary_value;  // one per joint; the task's, which outlives the system
};

// One column: the basis function sign · φ^(order)(t − center).
struct Column {
  double center;
  int centre;  // index of center in System::centres
  int order;
  double sign;
};

// Where a point or centre sits as a function of the intervals: knot x_knot plus
// step·h_interval (the paper's virtual centres). Its derivative in h_l is
// [l < knot] + step·[l == interval].
struct Location {
  double x = 0.0;
  int knot = 0;
  double step = 0.0;
  int interval = 0;

  double derivative(int l) const { return (l < knot ? 1.0 : 0.0) + (l == interval ? step : 0.0); }
};

// Many entries share a (point, centre) pair and differ only in derivative order, so
// the kernel is evaluated once per distinct pair, for every order at once.
struct System {
  std::vector<Condition> conditions;
  std::vector<Column> columns;
  std::vector<Location> points;
  std::vector<Location> centres;

  static int index_of(std::vector<Location>& list, const Location& location) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (list[i].x == location.x) return static_cast<int>(i);
    }
    list.push_back(location);
    return static_cast<int>(list.size() - 1);
  }
  void add_condition(const Location& at, int order, int waypoint_row, const JointValues* value) {
    conditions.push_back({at.x, index_of(points, at), order, waypoint_row, value});
  }
  void add_column(const Location& at, int order, double sign) {
    columns.push_back({at.x, index_of(centres, at), order, sign});
  }
};

// Rows and columns are the same for every joint; only σ and the values differ.
System assemble(const std::vector<double>& knots, const Boundary& boundary, const InterpolationSettings& settings) {
  System system;
  const std::size_t m = knots.size();
  for (std::size_t i = 0; i < m; ++i) {
    const Location knot{knots[i], static_cast<int>(i), 0.0, 0};
    system.add_condition(knot, 0, static_cast<int>(i), nullptr);
    system.add_column(knot, 0, 1.0);
  }
  struct End {
    const EndConditions* conditions;
    int knot;
    double inward_step;  // paper form: δ, in units of the end interval, towards the interior
    int interval;
  };
  const int last = static_cast<int>(m) - 1;
  const End ends[] = {{&boundary.start, 0, settings.delta, 0}, {&boundary.end, last, -settings.delta, last - 1}};
  for (const End& end : ends) {
    int virtual_index = 0;
    for (int k = 1; k <= 3; ++k) {
      const std::optional<JointValues>& value = end.conditions->of_order(k);
      if (!value) {
        continue;
      }
      const double x = knots[static_cast<std::size_t>(end.knot)];
      const Location at_end{x, end.knot, 0.0, 0};
      system.add_condition(at_end, k, -1, &*value);
      if (settings.form == Form::hermite) {
        // The Hermite–Birkhoff basis function of the functional "k-th derivative at
        // x_e" is ∂^k/∂y^k φ(t − y) at y = x_e, i.e. (−1)^k φ^(k)(t − x_e); this
        // makes the matrix symmetric.
        system.add_column(at_end, k, (k % 2 == 0) ? 1.0 : -1.0);
      } else {
        // Eq. (21): virtual centres at x_1 + δh_1, x_1 + 2δh_1, … (x_m − … at the end).
        ++virtual_index;
        const double step = virtual_index * end.inward_step;
        const double h = knots[static_cast<std::size_t>(end.interval) + 1] - knots[static_cast<std::size_t>(end.interval)];
        system.add_column({x + step * h, end.knot, step, end.interval}, 0, 1.0);
      }
    }
  }
  return system;
}

std::string format_number(double value) {
  return significant(value, 3);
}

// ∂w/∂p = −A⁻¹·(∂A/∂p)·w for p = h_1 … h_{m−1}, σ: the values being interpolated do
// not depend on the parameters, only the matrix does.
// lu factors the equilibrated matrix D_r·A·D_c (see solve_joint), so A⁻¹·b = D_c·lu⁻¹·(D_r·b).
template <typename Lu, typename Vector>
void differentiate_weights(const System& system, const KernelShape<double>& shape, const Lu& lu, const Vector& w,
                           const Vector& row_scale, const Vector& column_scale, const std::vector<double>& table,
                           JointSensitivity& sensitivity) {
  constexpr int kOrders = 2 * kMaxBasisOrder + 2;
  const auto n = static_cast<Eigen::Index>(system.columns.size());
  const int intervals = [&] {
    int highest = 0;
    for (const Location& point : system.points) highest = std::max(highest, point.knot);
    return highest;
  }();
  const std::size_t centre_count = system.centres.size();
  const double sigma = std::sqrt(shape.sigma_sq);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, intervals + 1);
  double by_sigma[2 * kMaxBasisOrder + 1];
  for (Eigen::Index i = 0; i < n; ++i) {
    const Condition& row = system.conditions[static_cast<std::size_t>(i)];
    const Location& point = system.points[static_cast<std::size_t>(row.point)];
    for (Eigen::Index c = 0; c < n; ++c) {
      const Column& column = system.columns[static_cast<std::size_t>(c)];
      const Location& centre = system.centres[static_cast<std::size_t>(column.centre)];
      const int order = row.order + column.order;
      const auto pair = static_cast<std::size_t>(row.point) * centre_count + static_cast<std::size_t>(column.centre);
      const double slope = column.sign * table[pair * kOrders + static_cast<std::size_t>(order + 1)];
      const double wc = w(c);
      for (int l = 0; l < intervals; ++l) {
        rhs(i, l) -= slope * (point.derivative(l) - centre.derivative(l)) * wc;
      }
      kernel_sigma_derivatives(shape.type, point.x - centre.x, sigma, order + 1, by_sigma);
      rhs(i, intervals) -= column.sign * by_sigma[order] * wc;
    }
  }
  const Eigen::MatrixXd dw = column_scale.asDiagonal() * lu.solve(row_scale.asDiagonal() * rhs);
  sensitivity.weight.resize(n, intervals + 1);
  sensitivity.center.resize(n, intervals);
  for (Eigen::Index c = 0; c < n; ++c) {
    const Column& column = system.columns[static_cast<std::size_t>(c)];
    sensitivity.weight.row(c) = column.sign * dw.row(c);
    for (int l = 0; l < intervals; ++l) {
      sensitivity.center(c, l) = system.centres[static_cast<std::size_t>(column.centre)].derivative(l);
    }
  }
}

// Systems up to this size are solved in storage on the stack: the optimiser builds
// trajectories thousands of times, and heap traffic was a third of the cost.
constexpr int kInlineSystemSize = 16;

template <int Capacity>
Result<JointTrajectory> solve_joint(const System& system, const Eigen::MatrixXd& waypoints, int joint,
                                    double sigma, const InterpolationProblem& problem,
                                    JointSensitivity* sensitivity) {
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, Capacity, Capacity>;
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, Capacity, 1>;
  const std::string& name = problem.joint_names[static_cast<std::size_t>(joint)];
  const Eigen::Index n = static_cast<Eigen::Index>(system.columns.size());
  const KernelShape<double> shape = make_kernel_shape(problem.settings.kernel, sigma);
  // A derivative row times a derivative column, plus one for the sensitivities.
  constexpr int kOrders = 2 * kMaxBasisOrder + 2;
  const std::size_t centre_count = system.centres.size();
  thread_local std::vector<double> table;
  table.resize(system.points.size() * centre_count * kOrders);
  for (std::size_t p = 0; p < system.points.size(); ++p) {
    for (std::size_t c = 0; c < centre_count; ++c) {
      kernel_derivatives(shape, system.points[p].x - system.centres[c].x, kOrders,
                         &table[(p * centre_count + c) * kOrders]);
    }
  }
  // A row of derivative order k and a column of order l hold φ^(k+l), which scales as
  // σ^(1−k−l) for MQ (alike for the others): unscaled, the jerk rows and columns of the
  // Hermite form differ from the value rows by σ⁻⁶, and the condition estimate says more
  // about the unit of time than about the system. Scaling row k and column l by σ^k and
  // σ^l (D_r·A·D_c) makes every entry a function of (x − c)/σ alone: the estimate, and
  // the solve, no longer depend on the time scale of the task.
  Vector row_scale(n);
  Vector column_scale(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    row_scale(i) = std::pow(sigma, system.conditions[static_cast<std::size_t>(i)].order);
    column_scale(i) = std::pow(sigma, system.columns[static_cast<std::size_t>(i)].order);
  }
  Matrix a(n, n);
  Vector y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Condition& row = system.conditions[static_cast<std::size_t>(i)];
    y(i) = row_scale(i) * (row.waypoint_row >= 0 ? waypoints(row.waypoint_row, joint) : (*row.boundary_value)[joint]);
    for (Eigen::Index c = 0; c < n; ++c) {
      const Column& column = system.columns[static_cast<std::size_t>(c)];
      const auto pair = static_cast<std::size_t>(row.point) * centre_count + static_cast<std::size_t>(column.centre);
      a(i, c) = row_scale(i) * column_scale(c) * column.sign *
                table[pair * kOrders + static_cast<std::size_t>(row.order + column.order)];
    }
  }

  // Partial pivoting is enough here: the condition estimate, not the rank revealed by
  // full pivoting, decides whether a system is accepted.
  const Eigen::PartialPivLU<Matrix> lu(a);
  const double rcond = lu.rcond();
  const auto describe = [&] {
    return "kernel " + std::string(to_string(problem.settings.kernel)) + ", sigma " + format_number(sigma) +
           ", form " + std::string(to_string(problem.settings.form));
  };
  if (!(rcond > 0.0)) {
    return Error{"joint " + name + ": interpolation matrix is singular (" + describe() +
                 "); change sigma or the intervals",
                 ErrorCode::ill_conditioned};
  }
  const double condition = 1.0 / rcond;
  if (condition > problem.settings.max_condition) {
    return Error{"joint " + name + ": interpolation matrix is ill-conditioned (condition estimate " +
                 format_number(condition) + " > " + format_number(problem.settings.max_condition) + "; " +
                 describe() + "); try a smaller sigma, longer intervals" +
                 (problem.settings.form == Form::paper ? std::string(", or form hermite") : std::string()),
                 ErrorCode::ill_conditioned};
  }
  const Vector w = column_scale.cwiseProduct(lu.solve(y));
  if (!w.allFinite()) {
    return Error{"joint " + name + ": interpolation weights are not finite (" + describe() + ")",
                 ErrorCode::ill_conditioned};
  }

  if (sensitivity != nullptr) {
    differentiate_weights(system, shape, lu, w, row_scale, column_scale, table, *sensitivity);
  }

  JointTrajectory result;
  result.name = name;
  result.sigma = sigma;
  result.condition = condition;
  result.basis.reserve(system.columns.size());
  for (Eigen::Index c = 0; c < n; ++c) {
    const Column& column = system.columns[static_cast<std::size_t>(c)];
    result.basis.push_back({column.center, column.sign * w(c), static_cast<std::uint8_t>(column.order)});
  }
  return result;
}

// A joint asked not to move: every waypoint the same and its every prescribed end value 0.
// No finite sum of kernels is constant, and the interpolant of constant data wanders
// between the knots (by ~0.3 % of the value for MQ at σ ≈ h/2) and moves at the ends.
// One centred term of a kernel so wide (σ = 10⁶·T) that over [0, T] it is flat to 1e-13
// of its value stands still to the accuracy of double: every derivative ≲ 1e-12·q/T.
bool stands_still(const Eigen::MatrixXd& waypoints, std::size_t joint, const Boundary& boundary) {
  const auto j = static_cast<Eigen::Index>(joint);
  for (Eigen::Index i = 1; i < waypoints.rows(); ++i) {
    if (waypoints(i, j) != waypoints(0, j)) return false;
  }
  return boundary.at_rest(static_cast<int>(joint));
}

JointTrajectory still_joint(const std::string& name, KernelType kernel, double value, double duration,
                            int intervals, JointSensitivity* sensitivity) {
  JointTrajectory result;
  result.name = name;
  result.sigma = 1e6 * duration;
  result.condition = 1.0;
  double at_centre = 0.0;
  kernel_derivatives(make_kernel_shape(kernel, result.sigma), 0.0, 1, &at_centre);
  result.basis.push_back({0.5 * duration, value / at_centre, 0});
  if (sensitivity != nullptr) {
    // The centre moves with T; the weight and σ's effect on derivatives that are ~0
    // anyway are left out.
    sensitivity->weight = Eigen::MatrixXd::Zero(1, intervals + 1);
    sensitivity->center = Eigen::MatrixXd::Constant(1, intervals, 0.5);
  }
  return result;
}

}  // namespace

void Trajectory::derivatives(int joint, double t, int first, int count, double* out) const {
  const JointTrajectory& jt = joints[static_cast<std::size_t>(joint)];
  evaluate_basis<double>(jt.shape(kernel), jt.basis, t, first, count, out);
}

namespace {

constexpr std::size_t kTimeLanes = 4;
using TimeLanes = Lanes<double, kTimeLanes>;

// Times four at a time: each(t) evaluates a group (a last group short of four repeats
// its first time), then take(i, lane) reads time i's results out of their lane.
template <typename Each, typename Take>
void in_lane_groups(std::span<const double> times, Each each, Take take) {
  for (std::size_t i = 0; i < times.size(); i += kTimeLanes) {
    TimeLanes t = TimeLanes::broadcast(times[i]);
    for (std::size_t lane = 1; lane < kTimeLanes && i + lane < times.size(); ++lane) t.v[lane] = times[i + lane];
    each(t);
    for (std::size_t lane = 0; lane < kTimeLanes && i + lane < times.size(); ++lane) take(i + lane, lane);
  }
}

}  // namespace

void Trajectory::derivatives_at(int joint, std::span<const double> times, int first, int count, double* out) const {
  const JointTrajectory& jt = joints[static_cast<std::size_t>(joint)];
  const KernelShape<double> shape = jt.shape(kernel);
  const auto stride = static_cast<std::size_t>(count);
  TimeLanes values[Profiles::kMaxOrder + 1];
  const std::span<const BasisTerm<double>> terms(jt.basis);
  in_lane_groups(
      times, [&](const TimeLanes& t) { evaluate_basis(shape, terms, t, first, count, values); },
      [&](std::size_t i, std::size_t lane) {
        for (std::size_t k = 0; k < stride; ++k) out[i * stride + k] = values[k].v[lane];
      });
}

State Trajectory::at_time(double t) const {
  const auto n = static_cast<Eigen::Index>(joints.size());
  State state{Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n),
              Eigen::VectorXd::Zero(n)};
  const bool inside = t >= 0.0 && t <= duration();
  const double held = t < 0.0 ? 0.0 : duration();
  for (Eigen::Index i = 0; i < n; ++i) {
    const JointTrajectory& jt = joints[static_cast<std::size_t>(i)];
    double values[4];
    evaluate_basis<double>(jt.shape(kernel), jt.basis, inside ? t : held, 0, inside ? 4 : 1, values);
    state.q(i) = values[0];
    if (inside) {
      state.v(i) = values[1];
      state.a(i) = values[2];
      state.j(i) = values[3];
    }
  }
  return state;
}

namespace {

// q^(order)(t) and its gradient (out) at one time, or at one time per lane when Scalar
// is Lanes<double, N>.
template <KernelType K, typename Scalar>
Scalar parameter_gradient_of(const JointTrajectory& jt, const JointSensitivity& sensitivity, int order,
                             const Scalar& t, Scalar* out) {
  const KernelShape<Scalar> shape = broadcast_shape<Scalar>(make_kernel_shape(K, jt.sigma));
  const Scalar sigma = broadcast_to<Scalar>(jt.sigma);
  const auto parameters = sensitivity.weight.cols();
  const auto intervals = parameters - 1;
  for (Eigen::Index p = 0; p < parameters; ++p) out[p] = Scalar(0);
  Scalar value = Scalar(0);
  for (std::size_t c = 0; c < jt.basis.size(); ++c) {
    const BasisTerm<double>& term = jt.basis[c];
    const int k = term.order + order;
    const Scalar r = t - broadcast_to<Scalar>(term.center);
    const Scalar weight = broadcast_to<Scalar>(term.weight);
    Scalar d[kMaxKernelDerivative + 1];
    Scalar by_sigma[kMaxKernelDerivative + 1];
    kernel_derivatives_of<K>(shape, r, k + 3, d);
    sigma_derivatives_from<K>(shape, sigma, r, d, k + 1, by_sigma);
    value += weight * d[k];
    const auto row = static_cast<Eigen::Index>(c);
    for (Eigen::Index l = 0; l < intervals; ++l) {
      out[l] += broadcast_to<Scalar>(sensitivity.weight(row, l)) * d[k] -
                weight * d[k + 1] * broadcast_to<Scalar>(sensitivity.center(row, l));
    }
    out[intervals] += broadcast_to<Scalar>(sensitivity.weight(row, intervals)) * d[k] + weight * by_sigma[k];
  }
  return value;
}

template <typename Scalar>
Scalar parameter_gradient_at(const Trajectory& trajectory, const JointSensitivity& sensitivity, int joint, int order,
                             const Scalar& t, Scalar* out) {
  const JointTrajectory& jt = trajectory.joints[static_cast<std::size_t>(joint)];
  switch (trajectory.kernel) {
    case KernelType::multiquadric:
      return parameter_gradient_of<KernelType::multiquadric>(jt, sensitivity, order, t, out);
    case KernelType::gaussian: return parameter_gradient_of<KernelType::gaussian>(jt, sensitivity, order, t, out);
    case KernelType::inverse_multiquadric:
      return parameter_gradient_of<KernelType::inverse_multiquadric>(jt, sensitivity, order, t, out);
    case KernelType::inverse_quadric:
      return parameter_gradient_of<KernelType::inverse_quadric>(jt, sensitivity, order, t, out);
  }
  return Scalar(0);
}

}  // namespace

void parameter_gradients(const Trajectory& trajectory, const JointSensitivity& sensitivity, int joint, int order,
                         std::span<const double> times, double* values, double* out) {
  const auto parameters = static_cast<std::size_t>(sensitivity.weight.cols());
  std::vector<TimeLanes> gradient(parameters);
  TimeLanes value;
  in_lane_groups(
      times,
      [&](const TimeLanes& t) {
        value = parameter_gradient_at(trajectory, sensitivity, joint, order, t, gradient.data());
      },
      [&](std::size_t i, std::size_t lane) {
        values[i] = value.v[lane];
        for (std::size_t p = 0; p < parameters; ++p) out[i * parameters + p] = gradient[p].v[lane];
      });
}

Result<Trajectory> interpolate(const InterpolationProblem& problem) { return interpolate(problem, nullptr); }

Result<Trajectory> interpolate(const InterpolationProblem& problem, std::vector<JointSensitivity>* sensitivities) {
  const Eigen::MatrixXd& waypoints = *problem.waypoints;
  const auto m = static_cast<std::size_t>(waypoints.rows());
  const auto n = static_cast<std::size_t>(waypoints.cols());
  if (m < 2) {
    return Error{"interpolation needs at least two waypoints"};
  }
  if (problem.intervals.size() != m - 1 || problem.sigma.size() != n || problem.joint_names.size() != n) {
    return Error{"interpolation: " + std::to_string(m) + " waypoints need " + std::to_string(m - 1) +
                 " intervals and " + std::to_string(n) + " joints need as many sigma values and names"};
  }
  for (const EndConditions* end : {&problem.boundary->start, &problem.boundary->end}) {
    for (int k = 1; k <= 3; ++k) {
      const std::size_t given = end->of_order(k) ? end->of_order(k)->values().size() : 1;
      if (given != 1 && given != n) {
        return Error{"interpolation: an end condition has " + std::to_string(given) + " values for " +
                     std::to_string(n) + " joints (one per joint, or one for all)"};
      }
    }
  }
  Trajectory trajectory;
  trajectory.kernel = problem.settings.kernel;
  trajectory.form = problem.settings.form;
  trajectory.units = problem.units;
  trajectory.knots.assign(1, 0.0);
  for (std::size_t i = 0; i < problem.intervals.size(); ++i) {
    const double h = problem.intervals[i];
    if (!(h > 0.0) || !std::isfinite(h)) {
      return Error{"interval h_" + std::to_string(i + 1) + " = " + format_number(h) + " must be positive"};
    }
    trajectory.knots.push_back(trajectory.knots.back() + h);
  }
  const System system = assemble(trajectory.knots, *problem.boundary, problem.settings);
  for (std::size_t j = 0; j < n; ++j) {
    const double sigma = problem.sigma[j];
    if (!(sigma > 0.0) || !std::isfinite(sigma)) {
      return Error{"joint " + problem.joint_names[j] + ": sigma " + format_number(sigma) + " must be positive"};
    }
    const int joint_index = static_cast<int>(j);
    JointSensitivity* sensitivity = nullptr;
    if (sensitivities != nullptr) {
      sensitivities->resize(n);
      sensitivity = &(*sensitivities)[j];
    }
    if (stands_still(waypoints, j, *problem.boundary)) {
      trajectory.joints.push_back(still_joint(problem.joint_names[j], problem.settings.kernel,
                                              waypoints(0, static_cast<Eigen::Index>(j)), trajectory.knots.back(),
                                              static_cast<int>(m - 1), sensitivity));
      continue;
    }
    Result<JointTrajectory> joint =
        system.columns.size() <= kInlineSystemSize
            ? solve_joint<kInlineSystemSize>(system, waypoints, joint_index, sigma, problem, sensitivity)
            : solve_joint<Eigen::Dynamic>(system, waypoints, joint_index, sigma, problem, sensitivity);
    if (!joint) {
      return joint.error();
    }
    trajectory.joints.push_back(std::move(joint).value());
  }
  return trajectory;
}

Result<Trajectory> interpolate(const Task& task) {
  if (Result<bool> valid = validate(task); !valid) return valid.error();
  if (task.intervals.empty()) {
    return Error{task.source + ": intervals: missing; the task gives no time intervals"};
  }
  return interpolate(interpolation_problem(task, task.intervals, task.sigma));
}

InterpolationProblem interpolation_problem(const Task& task, std::span<const double> intervals,
                                           std::span<const double> sigma) {
  InterpolationProblem problem;
  problem.waypoints = &task.waypoints;
  problem.intervals = intervals;
  problem.sigma = sigma;
  problem.boundary = &task.boundary;
  problem.settings = task.interpolation;
  problem.joint_names = task.joints;
  problem.units = task.units;
  return problem;
}

}  // namespace mqrbf::planner
