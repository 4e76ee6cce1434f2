#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/LU>

#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::planner {
namespace {

// One row of the interpolation system: the functional "order-th derivative at x",
// and the value it must take.
struct Condition {
  double x;
  int point;  // index of x in System::points
  int order;
  int waypoint_row;  // ≥ 0: the value is waypoints(row, joint); < 0: a boundary value
  double boundary_value;
};

// One column: the basis function sign · φ^(order)(t − center).
struct Column {
  double center;
  int centre;  // index of center in System::centres
  int order;
  double sign;
};

// Many entries share a (point, centre) pair and differ only in derivative order, so
// the kernel is evaluated once per distinct pair, for every order at once.
struct System {
  std::vector<Condition> conditions;
  std::vector<Column> columns;
  std::vector<double> points;
  std::vector<double> centres;

  static int index_of(std::vector<double>& list, double x) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      if (list[i] == x) return static_cast<int>(i);
    }
    list.push_back(x);
    return static_cast<int>(list.size() - 1);
  }
  void add_condition(double x, int order, int waypoint_row, double value) {
    conditions.push_back({x, index_of(points, x), order, waypoint_row, value});
  }
  void add_column(double center, int order, double sign) {
    columns.push_back({center, index_of(centres, center), order, sign});
  }
};

// Rows and columns are the same for every joint; only σ and the values differ.
System assemble(const std::vector<double>& knots, const Boundary& boundary, const InterpolationSettings& settings) {
  System system;
  const std::size_t m = knots.size();
  for (std::size_t i = 0; i < m; ++i) {
    system.add_condition(knots[i], 0, static_cast<int>(i), 0.0);
    system.add_column(knots[i], 0, 1.0);
  }
  const double first_interval = knots[1] - knots[0];
  const double last_interval = knots[m - 1] - knots[m - 2];
  struct End {
    const EndConditions* conditions;
    double x;
    double inward_step;  // paper form: δh towards the interior
  };
  const End ends[] = {{&boundary.start, knots.front(), settings.delta * first_interval},
                      {&boundary.end, knots.back(), -settings.delta * last_interval}};
  for (const End& end : ends) {
    int virtual_index = 0;
    for (int k = 1; k <= 3; ++k) {
      const std::optional<double>& value = end.conditions->of_order(k);
      if (!value) {
        continue;
      }
      system.add_condition(end.x, k, -1, *value);
      if (settings.form == Form::hermite) {
        // The Hermite–Birkhoff basis function of the functional "k-th derivative at
        // x_e" is ∂^k/∂y^k φ(t − y) at y = x_e, i.e. (−1)^k φ^(k)(t − x_e); this
        // makes the matrix symmetric.
        system.add_column(end.x, k, (k % 2 == 0) ? 1.0 : -1.0);
      } else {
        // Eq. (21): virtual centres at x_1 + δh_1, x_1 + 2δh_1, … (x_m − … at the end).
        ++virtual_index;
        system.add_column(end.x + virtual_index * end.inward_step, 0, 1.0);
      }
    }
  }
  return system;
}

std::string format_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", value);
  return buffer;
}

// Systems up to this size are solved in storage on the stack: the optimiser builds
// trajectories thousands of times, and heap traffic was a third of the cost.
constexpr int kInlineSystemSize = 16;

template <int Capacity>
Result<JointTrajectory> solve_joint(const System& system, const Eigen::MatrixXd& waypoints, int joint,
                                    double sigma, const InterpolationProblem& problem) {
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, Capacity, Capacity>;
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, Capacity, 1>;
  const std::string& name = problem.joint_names[static_cast<std::size_t>(joint)];
  const Eigen::Index n = static_cast<Eigen::Index>(system.columns.size());
  const KernelShape<double> shape = make_kernel_shape(problem.settings.kernel, sigma);
  constexpr int kOrders = 2 * kMaxBasisOrder + 1;  // a derivative row times a derivative column
  const std::size_t centre_count = system.centres.size();
  thread_local std::vector<double> table;
  table.resize(system.points.size() * centre_count * kOrders);
  for (std::size_t p = 0; p < system.points.size(); ++p) {
    for (std::size_t c = 0; c < centre_count; ++c) {
      kernel_derivatives(shape, system.points[p] - system.centres[c], kOrders, &table[(p * centre_count + c) * kOrders]);
    }
  }
  Matrix a(n, n);
  Vector y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Condition& row = system.conditions[static_cast<std::size_t>(i)];
    y(i) = row.waypoint_row >= 0 ? waypoints(row.waypoint_row, joint) : row.boundary_value;
    for (Eigen::Index c = 0; c < n; ++c) {
      const Column& column = system.columns[static_cast<std::size_t>(c)];
      const auto pair = static_cast<std::size_t>(row.point) * centre_count + static_cast<std::size_t>(column.centre);
      a(i, c) = column.sign * table[pair * kOrders + static_cast<std::size_t>(row.order + column.order)];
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
                 "); change sigma or the intervals"};
  }
  const double condition = 1.0 / rcond;
  if (condition > problem.settings.max_condition) {
    return Error{"joint " + name + ": interpolation matrix is ill-conditioned (condition estimate " +
                 format_number(condition) + " > " + format_number(problem.settings.max_condition) + "; " +
                 describe() + "); try a smaller sigma, longer intervals" +
                 (problem.settings.form == Form::paper ? std::string(", or form hermite") : std::string())};
  }
  const Vector w = lu.solve(y);
  if (!w.allFinite()) {
    return Error{"joint " + name + ": interpolation weights are not finite (" + describe() + ")"};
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

}  // namespace

double Trajectory::derivative(int joint, int order, double t) const {
  const JointTrajectory& jt = joints[static_cast<std::size_t>(joint)];
  double value = 0.0;
  evaluate_basis<double>(jt.shape(kernel), jt.basis, t, order, 1, &value);
  return value;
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

Result<Trajectory> interpolate(const InterpolationProblem& problem) {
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
    Result<JointTrajectory> joint =
        system.columns.size() <= kInlineSystemSize
            ? solve_joint<kInlineSystemSize>(system, waypoints, joint_index, sigma, problem)
            : solve_joint<Eigen::Dynamic>(system, waypoints, joint_index, sigma, problem);
    if (!joint) {
      return joint.error();
    }
    trajectory.joints.push_back(std::move(joint).value());
  }
  return trajectory;
}

Result<Trajectory> interpolate(const Task& task) {
  if (task.intervals.empty()) {
    return Error{task.source + ": intervals: missing; the task gives no time intervals"};
  }
  InterpolationProblem problem;
  problem.waypoints = &task.waypoints;
  problem.intervals = task.intervals;
  problem.sigma = task.sigma;
  problem.boundary = &task.boundary;
  problem.settings = task.interpolation;
  problem.joint_names = task.joints;
  problem.units = task.units;
  return interpolate(problem);
}

}  // namespace mqrbf::planner
