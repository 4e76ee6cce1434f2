#include "mqrbf/planner/splines.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

namespace mqrbf::planner {

std::string_view to_string(SplineKind kind) { return kind == SplineKind::cubic ? "cubic spline" : "quintic spline"; }

namespace {

constexpr double kExtraKnotReach = 0.25;

// d^r/dτ^r of τ^k at τ: k!/(k−r)! τ^(k−r).
double monomial_derivative(int k, int r, double tau) {
  if (r > k) return 0.0;
  double factor = 1.0;
  for (int i = 0; i < r; ++i) factor *= k - i;
  return factor * std::pow(tau, k - r);
}

// One linear condition on the pieces: Σ_k c(piece, k) · ∂^order τ^k at τ = value.
struct Row {
  int piece;
  double tau;
  int order;
  int other_piece = -1;  // continuity: minus the same derivative of other_piece at τ = 0
  double value = 0.0;
};

}  // namespace

void SplineTrajectory::derivatives(int joint, double t, int first, int count, double* out) const {
  const auto upper = std::upper_bound(breakpoints_.begin(), breakpoints_.end(), t);
  const auto piece = static_cast<Eigen::Index>(
      std::clamp<std::ptrdiff_t>(upper - breakpoints_.begin() - 1, 0, static_cast<std::ptrdiff_t>(breakpoints_.size()) - 2));
  const Eigen::MatrixXd& c = coefficients_[static_cast<std::size_t>(joint)];
  const double tau = t - breakpoints_[static_cast<std::size_t>(piece)];
  for (int i = 0; i < count; ++i) {
    double value = 0.0;
    for (Eigen::Index k = c.cols() - 1; k >= 0; --k) {
      value += c(piece, k) * monomial_derivative(static_cast<int>(k), first + i, tau);
    }
    out[i] = value;
  }
}

Result<SplineTrajectory> interpolate_spline(SplineKind kind, const Task& task, const std::vector<double>& intervals) {
  // The end values are read per joint: shapes first, as interpolate(Task) does.
  if (Result<bool> valid = validate(task); !valid) return valid.error();
  const int degree = static_cast<int>(kind);
  const int m = task.knot_count();
  if (static_cast<int>(intervals.size()) != m - 1) return Error{"spline: wrong number of intervals"};

  SplineTrajectory spline;
  spline.kind_ = kind;
  spline.joint_names_ = task.joints;
  spline.knots_.assign(1, 0.0);
  for (double h : intervals) spline.knots_.push_back(spline.knots_.back() + h);

  // Per end: the prescribed orders, and how many extra knots or natural conditions.
  const int natural_slots = (degree - 1) / 2;
  struct End {
    std::vector<int> orders;
    int extra = 0;
    std::vector<int> natural;
  } ends[2];
  const EndConditions* conditions[2] = {&task.boundary.start, &task.boundary.end};
  for (int e = 0; e < 2; ++e) {
    for (int k = 1; k <= 3; ++k) {
      if (conditions[e]->of_order(k)) ends[e].orders.push_back(k);
    }
    const int prescribed = static_cast<int>(ends[e].orders.size());
    ends[e].extra = std::max(0, prescribed - natural_slots);
    for (int k = degree - 1; static_cast<int>(ends[e].natural.size()) + prescribed < natural_slots && k > 0; --k) {
      if (std::find(ends[e].orders.begin(), ends[e].orders.end(), k) == ends[e].orders.end()) {
        ends[e].natural.push_back(k);
      }
    }
  }

  // Breakpoints: the knots, with the extra knots spread inside the end intervals.
  std::vector<double>& breaks = spline.breakpoints_;
  std::vector<int> knot_at_break;  // waypoint index, or −1 for an extra knot
  for (int i = 0; i < m; ++i) {
    breaks.push_back(spline.knots_[static_cast<std::size_t>(i)]);
    knot_at_break.push_back(i);
    if (i == m - 1) break;
    // Extra knots sit in the quarter of the end interval next to its end knot, evenly
    // spaced: that is where they shape the boundary derivatives. (Midpoint placement
    // was tried: the quintic's minimum time on the PUMA task grows from 8.59 s to 9.30 s.)
    const double reach = kExtraKnotReach * intervals[static_cast<std::size_t>(i)];
    const auto add_extra = [&](double t) {
      breaks.push_back(t);
      knot_at_break.push_back(-1);
    };
    if (i == 0) {
      for (int x = 1; x <= ends[0].extra; ++x) add_extra(spline.knots_[0] + reach * x / ends[0].extra);
    }
    if (i == m - 2) {
      for (int x = ends[1].extra; x >= 1; --x) add_extra(spline.knots_.back() - reach * x / ends[1].extra);
    }
  }
  const int pieces = static_cast<int>(breaks.size()) - 1;
  const int unknowns = (degree + 1) * pieces;

  for (int joint = 0; joint < task.joint_count(); ++joint) {
    std::vector<Row> rows;
    const auto value = [&](int i) { return task.waypoints(i, joint); };
    rows.push_back({0, 0.0, 0, -1, value(0)});
    for (int b = 1; b < pieces; ++b) {
      const double h = breaks[static_cast<std::size_t>(b)] - breaks[static_cast<std::size_t>(b) - 1];
      if (knot_at_break[static_cast<std::size_t>(b)] >= 0) {
        const double y = value(knot_at_break[static_cast<std::size_t>(b)]);
        rows.push_back({b - 1, h, 0, -1, y});
        rows.push_back({b, 0.0, 0, -1, y});
      } else {
        rows.push_back({b - 1, h, 0, b, 0.0});
      }
      for (int k = 1; k < degree; ++k) rows.push_back({b - 1, h, k, b, 0.0});
    }
    const double last_h = breaks.back() - breaks[breaks.size() - 2];
    rows.push_back({pieces - 1, last_h, 0, -1, value(m - 1)});
    for (int e = 0; e < 2; ++e) {
      const int piece = e == 0 ? 0 : pieces - 1;
      const double tau = e == 0 ? 0.0 : last_h;
      for (int k : ends[e].orders) rows.push_back({piece, tau, k, -1, (*conditions[e]->of_order(k))[joint]});
      for (int k : ends[e].natural) rows.push_back({piece, tau, k, -1, 0.0});
    }
    if (static_cast<int>(rows.size()) != unknowns) {
      return Error{"spline: " + std::to_string(rows.size()) + " conditions for " + std::to_string(unknowns) + " unknowns"};
    }
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(unknowns, unknowns);
    Eigen::VectorXd y(unknowns);
    for (int r = 0; r < unknowns; ++r) {
      const Row& row = rows[static_cast<std::size_t>(r)];
      for (int k = 0; k <= degree; ++k) {
        a(r, row.piece * (degree + 1) + k) += monomial_derivative(k, row.order, row.tau);
        if (row.other_piece >= 0) a(r, row.other_piece * (degree + 1) + k) -= monomial_derivative(k, row.order, 0.0);
      }
      y(r) = row.value;
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(a);
    if (!lu.isInvertible()) return Error{"spline: singular system for joint " + task.joints[static_cast<std::size_t>(joint)]};
    const Eigen::VectorXd c = lu.solve(y);
    Eigen::MatrixXd coefficients(pieces, degree + 1);
    for (int p = 0; p < pieces; ++p) {
      for (int k = 0; k <= degree; ++k) coefficients(p, k) = c(p * (degree + 1) + k);
    }
    spline.coefficients_.push_back(std::move(coefficients));
  }
  return spline;
}

}  // namespace mqrbf::planner
