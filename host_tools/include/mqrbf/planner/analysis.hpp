#pragma once
// Kinematic analysis of a trajectory, exact rather than sampled: peaks are located as
// roots of the next derivative (bracketed on a grid, refined by safeguarded Newton),
// mean |q^(k)| comes from the values of q^(k−1) between the roots of q^(k), and the
// jerk integral uses Gauss–Legendre quadrature per interval.

#include <cstddef>
#include <string>
#include <vector>

#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::planner {

// A local extremum of one derivative of one joint (value signed), or an end point.
struct Extremum {
  double time = 0.0;
  double value = 0.0;
};

// The largest |q^(k)| over [0, T] and where it occurs.
struct Peak {
  double value = 0.0;  // |q^(k)| at the peak
  double time = 0.0;
};

struct JointMetrics {
  std::string name;
  double sigma = 0.0;
  Peak position, velocity, acceleration, jerk;
  double velocity_mean = 0.0;      // (1/T) ∫ |q'| dt
  double acceleration_mean = 0.0;  // (1/T) ∫ |q''| dt
  double jerk_mean = 0.0;          // (1/T) ∫ |q'''| dt
  double jerk_rms = 0.0;           // √((1/T) ∫ q'''² dt)
  double condition = 0.0;

  // Derivative order k (0 = position … 3 = jerk).
  const Peak& peak_of_order(int k) const {
    return k == 0 ? position : k == 1 ? velocity : k == 2 ? acceleration : jerk;
  }
};

struct Metrics {
  double duration = 0.0;
  double jerk_index = 0.0;  // JM of Eq. (3): Σ_j jerk_rms_j
  std::vector<JointMetrics> joints;
};

struct AnalysisOptions {
  // Grid on which sign changes of q^(k+1) are bracketed, per joint: at least this many
  // points per knot interval, and per σ of the joint's kernel. A kernel changes shape
  // over about σ; the highest derivative searched (φ^(7), a jerk term's jerk peak) has
  // its sign changes at least σ/3 apart, so 12 points per σ bracket each one alone.
  // A grid tied to σ rather than to the intervals stays right when σ ≪ h.
  int samples_per_interval = 32;
  int quadrature_pieces = 8;  // Gauss–Legendre: pieces of 8 nodes per knot interval
  int samples_per_sigma = 12;
  // Extrema of lower orders are not searched (a search that constrains v, a and j only);
  // their lists stay empty, and their peaks and means read 0.
  int lowest_order = 0;
  // Refinement of an extremum ends where the peak of the local quadratic (from q^(k),
  // q^(k+1), q^(k+2) at the last point) is within this share of the true value, its
  // error |q^(k+3)|·|step|³/6 bounded from the scan, and in any case at a step below
  // 1e-13·max(1 s, T). A search needs its peaks to ~1e-12 of themselves, not their
  // times to 1e-13 s, and is spared most of its Newton steps; 0 (the verdict) refines
  // to the step.
  double peak_tolerance = 0.0;
  // Refine only the extrema of each order that may be among this many largest (by the
  // grid scan's estimate, a fifth of margin); the rest keep the estimate. 0: every one,
  // as the verdict and the means (total variation) need.
  int refine_largest = 0;
};

inline constexpr int kHighestAnalysedOrder = 3;  // jerk

// Every local extremum of q^(k) of one joint on [0, T], k = options.lowest_order … 3,
// with both end points, in increasing time.
struct JointExtrema {
  std::vector<Extremum> of_order[kHighestAnalysedOrder + 1];
};
JointExtrema joint_extrema(const Profiles& trajectory, int joint, const AnalysisOptions& options = {});

Metrics analyze(const Profiles& trajectory, const AnalysisOptions& options = {});
// The same, with each joint's sigma and condition estimate filled in.
Metrics analyze(const Trajectory& trajectory, const AnalysisOptions& options = {});

// Fails on the first metric that is not a finite number, naming the joint and the metric
// as the tables do (q_max … j_rms, JM): values near 1e300 overflow double, and a peak,
// mean or JM of inf or NaN says nothing about the trajectory.
Result<bool> check_finite(const Metrics& metrics);

// n-point Gauss–Legendre nodes and weights on [−1, 1], computed once per n.
struct QuadratureRule {
  std::vector<double> nodes;
  std::vector<double> weights;
};
const QuadratureRule& gauss_legendre_rule(int n);

// The nodes and weights of the JM integral ∫ (q‴)² dt: `pieces` pieces of the 8-point
// rule per knot interval (AnalysisOptions::quadrature_pieces), the same for every joint.
struct QuadratureNodes {
  std::vector<double> times;
  std::vector<double> weights;
};
QuadratureNodes jerk_quadrature(const std::vector<double>& knots, int pieces);

// ∫ f(t) dt over [a, b] with the n-point Gauss–Legendre rule.
template <typename F>
double integrate_gauss_legendre(double a, double b, int n, F&& f) {
  const QuadratureRule& rule = gauss_legendre_rule(n);
  const double half = 0.5 * (b - a);
  const double mid = 0.5 * (a + b);
  double sum = 0.0;
  for (std::size_t i = 0; i < rule.nodes.size(); ++i) {
    sum += rule.weights[i] * f(mid + half * rule.nodes[i]);
  }
  return half * sum;
}

}  // namespace mqrbf::planner
