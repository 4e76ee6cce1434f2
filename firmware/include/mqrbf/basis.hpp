#pragma once
// A joint's trajectory is a weighted sum of kernel derivatives:
//   q(t) = Σ_j weight_j · φ^(order_j)(t − center_j)
// Order 0 terms are the plain RBF centres (both forms); order k > 0 terms are the
// Hermite form's boundary-condition terms, with their (−1)^k sign folded into the weight.
//
// accumulate_term is the one place where a term is evaluated: evaluate_basis (the
// planner and analysis, one joint at a time, any derivative range) and the controller's
// Evaluator (evaluator.hpp: every joint at once, on Lanes of the target's scalar type)
// both call it, with the same kernel_derivatives underneath.

#include <cstdint>
#include <span>

#include "mqrbf/kernel.hpp"
#include "mqrbf/lanes.hpp"

namespace mqrbf {

// The highest derivative order a stored basis term may have (a jerk condition).
inline constexpr int kMaxBasisOrder = 3;

template <typename Scalar>
struct BasisTerm {
  Scalar center{};
  Scalar weight{};
  std::uint8_t order = 0;
};

// out[i] += weight · φ^(lowest + i)(r) for i = 0 … count−1, for the kernel K.
// lowest is the term's order plus the first derivative wanted. With constant lowest and
// count (the evaluator's case) every branch folds away.
// Requires lowest + count − 1 ≤ kMaxKernelDerivative.
template <KernelType K, typename Scalar>
MQRBF_ALWAYS_INLINE constexpr void accumulate_term(const KernelShape<Scalar>& shape, Scalar r, const Scalar& weight, int lowest, int count,
                               Scalar* out) {
  Scalar d[kMaxKernelDerivative + 1];  // kernel_derivatives_of writes the lowest + count used
  kernel_derivatives_of<K>(shape, r, lowest + count, d);
#pragma GCC unroll 4
  for (int i = 0; i < count; ++i) {
    out[i] += weight * d[lowest + i];
  }
}

// One shape in every lane (see broadcast_to).
template <typename Lane, typename Scalar>
MQRBF_ALWAYS_INLINE constexpr KernelShape<Lane> broadcast_shape(const KernelShape<Scalar>& shape) {
  return {shape.type, broadcast_to<Lane>(shape.sigma_sq), broadcast_to<Lane>(shape.inv_sigma_sq),
          broadcast_to<Lane>(shape.half_inv_sigma_sq)};
}

namespace detail {

template <KernelType K, typename Scalar>
constexpr void evaluate_basis_of(const KernelShape<Scalar>& shape, std::span<const BasisTerm<Scalar>> terms, Scalar t,
                                 int first, int count, Scalar* out) {
  for (const BasisTerm<Scalar>& term : terms) {
    accumulate_term<K>(shape, t - term.center, term.weight, term.order + first, count, out);
  }
}

template <KernelType K, typename Scalar, int N>
constexpr void evaluate_basis_at_lanes_of(const KernelShape<Lanes<Scalar, N>>& shape,
                                          std::span<const BasisTerm<Scalar>> terms, const Lanes<Scalar, N>& t,
                                          int first, int count, Lanes<Scalar, N>* out) {
  using Lane = Lanes<Scalar, N>;
  for (const BasisTerm<Scalar>& term : terms) {
    accumulate_term<K>(shape, t - Lane::broadcast(term.center), Lane::broadcast(term.weight), term.order + first,
                       count, out);
  }
}

}  // namespace detail

// out[i] = q^(first + i)(t) for i = 0 … count−1.
// Requires kMaxBasisOrder + first + count − 1 ≤ kMaxKernelDerivative.
template <typename Scalar>
constexpr void evaluate_basis(const KernelShape<Scalar>& shape, std::span<const BasisTerm<Scalar>> terms,
                              Scalar t, int first, int count, Scalar* out) {
  static_assert(kMaxBasisOrder <= kMaxKernelDerivative);
  for (int i = 0; i < count; ++i) {
    out[i] = Scalar(0);
  }
  switch (shape.type) {
    case KernelType::multiquadric:
      detail::evaluate_basis_of<KernelType::multiquadric>(shape, terms, t, first, count, out);
      return;
    case KernelType::gaussian:
      detail::evaluate_basis_of<KernelType::gaussian>(shape, terms, t, first, count, out);
      return;
    case KernelType::inverse_multiquadric:
      detail::evaluate_basis_of<KernelType::inverse_multiquadric>(shape, terms, t, first, count, out);
      return;
    case KernelType::inverse_quadric:
      detail::evaluate_basis_of<KernelType::inverse_quadric>(shape, terms, t, first, count, out);
      return;
  }
}

// The same at N times at once, one per lane: out[i] holds q^(first + i) at each. The
// planner scans its analysis grid this way, N grid points per pass over the terms (SIMD
// where the target has it), with the same accumulate_term.
template <typename Scalar, int N>
constexpr void evaluate_basis(const KernelShape<Scalar>& shape, std::span<const BasisTerm<Scalar>> terms,
                              const Lanes<Scalar, N>& t, int first, int count, Lanes<Scalar, N>* out) {
  using Lane = Lanes<Scalar, N>;
  const KernelShape<Lane> lanes = broadcast_shape<Lane>(shape);
  for (int i = 0; i < count; ++i) {
    out[i] = Lane(0);
  }
  switch (shape.type) {
    case KernelType::multiquadric:
      detail::evaluate_basis_at_lanes_of<KernelType::multiquadric>(lanes, terms, t, first, count, out);
      return;
    case KernelType::gaussian:
      detail::evaluate_basis_at_lanes_of<KernelType::gaussian>(lanes, terms, t, first, count, out);
      return;
    case KernelType::inverse_multiquadric:
      detail::evaluate_basis_at_lanes_of<KernelType::inverse_multiquadric>(lanes, terms, t, first, count, out);
      return;
    case KernelType::inverse_quadric:
      detail::evaluate_basis_at_lanes_of<KernelType::inverse_quadric>(lanes, terms, t, first, count, out);
      return;
  }
}

}  // namespace mqrbf
