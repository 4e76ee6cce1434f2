#include "mqrbf/planner/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <utility>

#include "mqrbf/planner/escape.hpp"

namespace mqrbf::planner {
namespace {

// The grid on which the sign changes of one joint's derivatives are bracketed (see
// AnalysisOptions): knots included, so that a root at a knot is never straddled by two
// cells in an unlucky way.
std::vector<double> analysis_grid(const Profiles& trajectory, int joint, const AnalysisOptions& options) {
  // Beyond this a σ far below the intervals is better refused than searched.
  constexpr double kMostPerInterval = 4096.0;
  std::vector<double> grid;
  const double scale = trajectory.feature_scale(joint);
  const std::vector<double>& knots = trajectory.knot_times();
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    const double a = knots[i];
    const double h = knots[i + 1] - a;
    const double by_scale = std::ceil(std::min(options.samples_per_sigma * h / scale, kMostPerInterval));
    const int per_interval = std::max({options.samples_per_interval, 2, std::isfinite(by_scale) ? static_cast<int>(by_scale) : 2});
    for (int s = 0; s < per_interval; ++s) {
      grid.push_back(a + h * s / per_interval);
    }
  }
  grid.push_back(trajectory.duration());
  return grid;
}

// Where the cubic Hermite interpolant of f on [a, b] (values fa, fb of opposite signs,
// slopes da, db) is zero: the scan's own values locate a root to O(h⁴), so that Newton
// on the trajectory starts next to it. Safeguarded Newton on the cubic, in θ ∈ [0, 1].
double cubic_root_guess(double a, double b, double fa, double fb, double da, double db) {
  const double h = b - a;
  const double ma = h * da;
  const double mb = h * db;
  double lo = 0.0;
  double hi = 1.0;
  double theta = fa / (fa - fb);  // the chord's root
  for (int iteration = 0; iteration < 12; ++iteration) {
    const double t2 = theta * theta;
    const double t3 = t2 * theta;
    const double p = fa * (2 * t3 - 3 * t2 + 1) + ma * (t3 - 2 * t2 + theta) + fb * (3 * t2 - 2 * t3) + mb * (t3 - t2);
    const double slope = (fa - fb) * (6 * t2 - 6 * theta) + ma * (3 * t2 - 4 * theta + 1) + mb * (3 * t2 - 2 * theta);
    if ((p > 0.0) == (fa > 0.0)) {
      lo = theta;
    } else {
      hi = theta;
    }
    const double next = slope != 0.0 ? theta - p / slope : 0.5 * (lo + hi);
    const double bounded = next > lo && next < hi ? next : 0.5 * (lo + hi);
    if (std::abs(bounded - theta) <= 1e-12) break;
    theta = bounded;
  }
  return a + h * theta;
}

// The extremum of q^(order−1) where q^(order) changes sign in [a, b]: Newton on
// q^(order+1) from x, falling back to bisection whenever a step leaves the bracket.
// Newton approaches the root from one side, so the bracket need not shrink to the
// tolerance: a step below it, or a local quadratic whose peak is within peak_tolerance
// of the true one (AnalysisOptions), ends the search at that quadratic's peak; and a
// value within rounding of 0 ends it where it is (at an end prescribed as 0, a robot at
// rest, rounding gives q^(order) a random sign, and the "root" there is noise).
// The quadratic's peak is off by |q^(order+2)|·|step|³/6; third bounds q^(order+2)
// on [a, b] (from the scan's slopes), with a factor 2 of margin.
Extremum refine_extremum(const Profiles& trajectory, int joint, int order, double a, double b, double fa, double x,
                         double rounding, double peak_tolerance, double third) {
  const double tolerance = 1e-13 * std::max(1.0, trajectory.duration());
  double f[3];  // q^(order−1), q^(order), q^(order+1) at x
  if (!(x > a && x < b)) x = 0.5 * (a + b);
  for (int iteration = 0; iteration < 100; ++iteration) {
    trajectory.derivatives(joint, x, order - 1, 3, f);
    if (std::abs(f[1]) <= rounding || b - a <= tolerance) break;
    if ((f[1] > 0.0) == (fa > 0.0)) {
      a = x;
      fa = f[1];
    } else {
      b = x;
    }
    if (f[2] != 0.0) {
      const double step = f[1] / f[2];
      const double newton = x - step;
      const double correction = 0.5 * f[1] * step;
      const double model_error = third * std::abs(step * step * step) / 3.0;
      if ((std::abs(step) <= tolerance || model_error <= peak_tolerance * std::abs(f[0])) && newton >= a &&
          newton <= b) {
        return {newton, f[0] - correction};
      }
      if (newton > a && newton < b) {
        x = newton;
        continue;
      }
    }
    x = 0.5 * (a + b);
  }
  return {x, f[0]};
}

// The cubic Hermite interpolant on [a, b] (values fa, fb, slopes da, db) at x.
double cubic_hermite(double a, double b, double fa, double fb, double da, double db, double x) {
  const double h = b - a;
  const double theta = (x - a) / h;
  const double t2 = theta * theta;
  const double t3 = t2 * theta;
  return fa * (2 * t3 - 3 * t2 + 1) + h * da * (t3 - 2 * t2 + theta) + fb * (3 * t2 - 2 * t3) + h * db * (t3 - t2);
}

// Each sign change of q^(order) on the grid (values; slopes holds q^(order+1) there,
// lower q^(order−1)), appended to extrema (of q^(order−1); it holds the start, and
// end_value is q^(order−1)(T)) in increasing time.
// With refine_largest > 0 only the extrema whose value, read off the scan's cubic
// Hermite of q^(order−1), could be among the refine_largest largest (ends included) are
// refined; the others keep that estimate and the cubic root's time. A search constrains
// its few largest peaks and needs no more; the verdict refines every one.
void append_sign_changes(const Profiles& trajectory, int joint, int order, const std::vector<double>& grid,
                         const std::vector<double>& lower, const std::vector<double>& values,
                         const std::vector<double>& slopes, double end_value, const AnalysisOptions& options,
                         std::vector<Extremum>& extrema) {
  double largest = 0.0;
  for (const double v : values) largest = std::max(largest, std::abs(v));
  const double rounding = 1e-13 * largest;
  struct Found {
    std::size_t cell;
    Extremum estimate;  // exact where q^(order) is 0 on the grid
    bool bracketed;
  };
  std::vector<Found> found;
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    const double fa = values[i];
    const double fb = values[i + 1];
    if (fa == 0.0) {
      if (i > 0) found.push_back({i, {grid[i], trajectory.derivative(joint, order - 1, grid[i])}, false});
    } else if ((fa > 0.0) != (fb > 0.0) && fb != 0.0) {
      const double guess = cubic_root_guess(grid[i], grid[i + 1], fa, fb, slopes[i], slopes[i + 1]);
      found.push_back({i, {guess, cubic_hermite(grid[i], grid[i + 1], lower[i], lower[i + 1], fa, fb, guess)}, true});
    }
  }
  double threshold = 0.0;
  const auto wanted = static_cast<std::size_t>(std::max(options.refine_largest, 0));
  if (wanted > 0 && found.size() + 2 > wanted) {
    std::vector<double> sizes{std::abs(extrema.back().value), std::abs(end_value)};
    for (const Found& f : found) sizes.push_back(std::abs(f.estimate.value));
    std::nth_element(sizes.begin(), sizes.begin() + static_cast<std::ptrdiff_t>(wanted - 1), sizes.end(),
                     std::greater<>());
    // The estimate is off by O(cell⁴) of the kernel's scale: a fifth is margin enough.
    threshold = 0.8 * sizes[wanted - 1];
  }
  for (const Found& f : found) {
    if (!f.bracketed || std::abs(f.estimate.value) < threshold) {
      extrema.push_back(f.estimate);
    } else {
      const double third = std::abs(slopes[f.cell + 1] - slopes[f.cell]) / (grid[f.cell + 1] - grid[f.cell]);
      extrema.push_back(refine_extremum(trajectory, joint, order, grid[f.cell], grid[f.cell + 1], values[f.cell],
                                        f.estimate.time, rounding, options.peak_tolerance, third));
    }
  }
}

// Extrema of the orders from lowest to kHighestAnalysedOrder; lower orders are left empty.
JointExtrema locate_extrema(const Profiles& trajectory, int joint, const std::vector<double>& grid, int lowest,
                            const AnalysisOptions& options) {
  // q^(lowest) … q^(5) on the grid, one evaluation per grid point: q^(k+1) brackets
  // the extrema of q^(k), q^(k+2) starts their refinement next to them, and q^(k)
  // estimates their values.
  constexpr int kOrders = kHighestAnalysedOrder + 3;
  const int count = kOrders - lowest;
  std::vector<double> scan(grid.size() * static_cast<std::size_t>(count));
  trajectory.derivatives_at(joint, grid, lowest, count, scan.data());
  std::vector<double> values[kOrders];
  for (int k = lowest; k < kOrders; ++k) {
    values[k].resize(grid.size());
    for (std::size_t i = 0; i < grid.size(); ++i) {
      values[k][i] = scan[i * static_cast<std::size_t>(count) + static_cast<std::size_t>(k - lowest)];
    }
  }
  JointExtrema result;
  const double end = trajectory.duration();
  for (int k = lowest; k <= kHighestAnalysedOrder; ++k) {
    std::vector<Extremum>& list = result.of_order[k];
    // The ends are grid points: the scan has their values (the same sums, lane by lane).
    list.push_back({0.0, values[k].front()});
    const Extremum last{end, values[k].back()};
    append_sign_changes(trajectory, joint, k + 1, grid, values[k], values[k + 1], values[k + 2], last.value, options,
                        list);
    list.push_back(last);
    if (k > trajectory.continuity()) {
      // A jump is an extremum the next derivative cannot reveal: take both sides.
      const double before = 1e-9 * std::max(1.0, end);
      const std::vector<double> breaks = trajectory.breakpoint_times();
      for (std::size_t b = 1; b + 1 < breaks.size(); ++b) {
        list.push_back({breaks[b] - before, trajectory.derivative(joint, k, breaks[b] - before)});
        list.push_back({breaks[b], trajectory.derivative(joint, k, breaks[b])});
      }
      std::sort(list.begin(), list.end(), [](const Extremum& a, const Extremum& b) { return a.time < b.time; });
    }
  }
  return result;
}

Peak peak_of(const std::vector<Extremum>& list) {
  Peak peak;
  for (const Extremum& e : list) {
    if (std::abs(e.value) > peak.value) {
      peak = {std::abs(e.value), e.time};
    }
  }
  return peak;
}

// ∫|q^(k)| dt: q^(k) keeps its sign between consecutive extrema of q^(k−1), so the
// integral is the total variation of q^(k−1) over them — exact, no quadrature.
double total_variation(const std::vector<Extremum>& extrema_of_lower_order) {
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < extrema_of_lower_order.size(); ++i) {
    sum += std::abs(extrema_of_lower_order[i + 1].value - extrema_of_lower_order[i].value);
  }
  return sum;
}

QuadratureRule compute_gauss_legendre(int n) {
  // Newton on the Legendre polynomial P_n from Chebyshev-like initial guesses.
  QuadratureRule rule;
  rule.nodes.resize(static_cast<std::size_t>(n));
  rule.weights.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    double x = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double derivative = 1.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1.0;
      double p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      // p1 = P_n(x), p0 = P_{n−1}(x)
      derivative = n * (x * p1 - p0) / (x * x - 1.0);
      const double step = p1 / derivative;
      x -= step;
      if (std::abs(step) < 1e-16) {
        break;
      }
    }
    rule.nodes[static_cast<std::size_t>(i)] = x;
    rule.weights[static_cast<std::size_t>(i)] = 2.0 / ((1.0 - x * x) * derivative * derivative);
  }
  return rule;
}

}  // namespace

const QuadratureRule& gauss_legendre_rule(int n) {
  n = std::max(n, 1);
  static std::mutex mutex;
  static std::map<int, QuadratureRule> rules;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = rules.find(n);
  if (it == rules.end()) {
    it = rules.emplace(n, compute_gauss_legendre(n)).first;
  }
  return it->second;
}

QuadratureNodes jerk_quadrature(const std::vector<double>& knots, int pieces) {
  pieces = std::max(pieces, 1);
  const QuadratureRule& rule = gauss_legendre_rule(8);
  QuadratureNodes nodes;
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    const double width = (knots[i + 1] - knots[i]) / pieces;
    for (int piece = 0; piece < pieces; ++piece) {
      const double mid = knots[i] + (piece + 0.5) * width;
      for (std::size_t q = 0; q < rule.nodes.size(); ++q) {
        nodes.times.push_back(mid + 0.5 * width * rule.nodes[q]);
        nodes.weights.push_back(0.5 * width * rule.weights[q]);
      }
    }
  }
  return nodes;
}

JointExtrema joint_extrema(const Profiles& trajectory, int joint, const AnalysisOptions& options) {
  return locate_extrema(trajectory, joint, analysis_grid(trajectory, joint, options),
                        std::clamp(options.lowest_order, 0, kHighestAnalysedOrder), options);
}

Result<bool> check_finite(const Metrics& metrics) {
  for (const JointMetrics& m : metrics.joints) {
    const std::pair<const char*, double> values[] = {
        {"q_max", m.position.value},    {"v_max", m.velocity.value},          {"a_max", m.acceleration.value},
        {"j_max", m.jerk.value},        {"v_mean", m.velocity_mean},          {"a_mean", m.acceleration_mean},
        {"j_mean", m.jerk_mean},        {"j_rms", m.jerk_rms}};
    for (const auto& [metric, value] : values) {
      if (!std::isfinite(value)) {
        return Error{"joint " + escape::for_message(m.name) + ": " + metric + " is " + (std::isnan(value) ? "nan" : "inf") +
                     ", not a finite number (values this large overflow double)"};
      }
    }
  }
  if (!std::isfinite(metrics.jerk_index)) {
    return Error{"JM is " + std::string(std::isnan(metrics.jerk_index) ? "nan" : "inf") +
                 ", not a finite number (values this large overflow double)"};
  }
  return true;
}

Metrics analyze(const Trajectory& trajectory, const AnalysisOptions& options) {
  Metrics metrics = analyze(static_cast<const Profiles&>(trajectory), options);
  for (std::size_t j = 0; j < metrics.joints.size(); ++j) {
    metrics.joints[j].sigma = trajectory.joints[j].sigma;
    metrics.joints[j].condition = trajectory.joints[j].condition;
  }
  return metrics;
}

Metrics analyze(const Profiles& trajectory, const AnalysisOptions& options) {
  Metrics metrics;
  metrics.duration = trajectory.duration();
  const double duration = metrics.duration;
  const QuadratureNodes nodes = jerk_quadrature(trajectory.knot_times(), options.quadrature_pieces);
  std::vector<double> jerks(nodes.times.size());
  for (int joint = 0; joint < trajectory.joint_count(); ++joint) {
    const JointExtrema found = joint_extrema(trajectory, joint, options);
    JointMetrics m;
    m.name = std::string(trajectory.joint_name(joint));
    m.position = peak_of(found.of_order[0]);
    m.velocity = peak_of(found.of_order[1]);
    m.acceleration = peak_of(found.of_order[2]);
    m.jerk = peak_of(found.of_order[3]);
    m.velocity_mean = total_variation(found.of_order[0]) / duration;
    m.acceleration_mean = total_variation(found.of_order[1]) / duration;
    m.jerk_mean = total_variation(found.of_order[2]) / duration;

    double jerk_squared = 0.0;
    trajectory.derivatives_at(joint, nodes.times, 3, 1, jerks.data());
    for (std::size_t q = 0; q < jerks.size(); ++q) jerk_squared += nodes.weights[q] * jerks[q] * jerks[q];
    m.jerk_rms = std::sqrt(jerk_squared / duration);
    metrics.jerk_index += m.jerk_rms;
    metrics.joints.push_back(std::move(m));
  }
  return metrics;
}

}  // namespace mqrbf::planner
