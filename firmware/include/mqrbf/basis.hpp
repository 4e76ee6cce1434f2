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

// One shape in every lane (see broadcast_to; itself when Lane is Scalar).
template <typename Lane, typename Scalar>
MQRBF_ALWAYS_INLINE constexpr KernelShape<Lane> broadcast_shape(const KernelShape<Scalar>& shape) {
  return {shape.type, broadcast_to<Lane>(shape.sigma_sq), broadcast_to<Lane>(shape.inv_sigma_sq),
          broadcast_to<Lane>(shape.half_inv_sigma_sq)};
}

namespace detail {

// The terms' sum for the kernel K, the shape already in the lane type (see evaluate_basis).
template <KernelType K, typename Scalar, typename Lane>
constexpr void evaluate_basis_of(const KernelShape<Lane>& shape, std::span<const BasisTerm<Scalar>> terms,
                                 const Lane& t, int first, int count, Lane* out) {
  for (const BasisTerm<Scalar>& term : terms) {
    accumulate_term<K>(shape, t - broadcast_to<Lane>(term.center), broadcast_to<Lane>(term.weight),
                       term.order + first, count, out);
  }
}

}  // namespace detail

// out[i] = q^(first + i)(t) for i = 0 … count−1. Lane is Scalar (one time) or
// Lanes<Scalar, N> (N times at once, one per lane: the planner scans its analysis grid
// this way, SIMD where the target has it); either way the same accumulate_term.
// Requires kMaxBasisOrder + first + count − 1 ≤ kMaxKernelDerivative.
template <typename Scalar, typename Lane>
constexpr void evaluate_basis(const KernelShape<Scalar>& shape, std::span<const BasisTerm<Scalar>> terms,
                              const Lane& t, int first, int count, Lane* out) {
  static_assert(kMaxBasisOrder <= kMaxKernelDerivative);
  const KernelShape<Lane> lanes = broadcast_shape<Lane>(shape);
  for (int i = 0; i < count; ++i) {
    out[i] = Lane(0);
  }
  switch (shape.type) {
    case KernelType::multiquadric:
      detail::evaluate_basis_of<KernelType::multiquadric>(lanes, terms, t, first, count, out);
      return;
    case KernelType::gaussian:
      detail::evaluate_basis_of<KernelType::gaussian>(lanes, terms, t, first, count, out);
      return;
    case KernelType::inverse_multiquadric:
      detail::evaluate_basis_of<KernelType::inverse_multiquadric>(lanes, terms, t, first, count, out);
      return;
    case KernelType::inverse_quadric:
      detail::evaluate_basis_of<KernelType::inverse_quadric>(lanes, terms, t, first, count, out);
      return;
  }
}

}  // namespace mqrbf
