#pragma once
// A joint's trajectory is a weighted sum of kernel derivatives:
//   q(t) = Σ_j weight_j · φ^(order_j)(t − center_j)
// Order 0 terms are the plain RBF centres (both forms); order k > 0 terms are the
// Hermite form's boundary-condition terms, with their (−1)^k sign folded into the weight.
// This is the one place where a trajectory is evaluated: the planner, the verifier and
// the controller all call evaluate_basis.

#include <cstdint>
#include <span>

#include "mqrbf/kernel.hpp"

namespace mqrbf {

// The highest derivative order a stored basis term may have (a jerk condition).
inline constexpr int kMaxBasisOrder = 3;

template <typename Scalar>
struct BasisTerm {
  Scalar center{};
  Scalar weight{};
  std::uint8_t order = 0;
};

// out[i] = q^(first + i)(t) for i = 0 … count−1.
// Requires kMaxBasisOrder + first + count − 1 ≤ kMaxKernelDerivative.
template <typename Scalar>
constexpr void evaluate_basis(const KernelShape<Scalar>& shape, std::span<const BasisTerm<Scalar>> terms,
                              Scalar t, int first, int count, Scalar* out) {
  static_assert(kMaxBasisOrder <= kMaxKernelDerivative);
  for (int i = 0; i < count; ++i) {
    out[i] = Scalar(0);
  }
  Scalar d[kMaxKernelDerivative + 1]{};
  for (const BasisTerm<Scalar>& term : terms) {
    const int lowest = term.order + first;
    kernel_derivatives(shape, t - term.center, lowest + count, d);
    for (int i = 0; i < count; ++i) {
      out[i] += term.weight * d[lowest + i];
    }
  }
}

}  // namespace mqrbf
