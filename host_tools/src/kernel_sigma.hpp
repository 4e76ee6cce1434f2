#pragma once
// ∂/∂σ of a kernel's r-derivatives, for the optimiser's analytic gradients. Each
// kernel's σ-derivative is itself a kernel expression, computed from the kernel's own terms:
//   MQ:  ∂σ √u      = σ·u^{−1/2}        = σ·IMQ
//   IMQ: ∂σ u^{−1/2} = −σ·u^{−3/2}       = −MQ''/σ       (MQ'' = σ²·u^{−3/2})
//   IQ:  ∂σ u^{−1}   = −2σ·u^{−2}        = −2σ·IQ²      (Leibniz for its r-derivatives)
//   Ga:  ∂σ e^{−r²/2σ²} = (r²/σ³)·Ga     = σ·Ga'' + Ga/σ

#include "mqrbf/kernel.hpp"

namespace mqrbf::planner {

// out[k] = ∂/∂σ φ^(k)(r), k = 0 … count−1, for the kernel K known at compile time, from
// d[0 … count+1] = φ^(0 … count+1)(r) of the same kernel and σ, which the caller has
// computed anyway: the σ-derivatives then cost no square root or exp of their own (the
// companion of MQ and IMQ shares u = r² + σ², and so its 1/√u). count + 1 ≤ kMaxKernelDerivative.
template <KernelType K, typename Scalar>
MQRBF_ALWAYS_INLINE void sigma_derivatives_from(const KernelShape<Scalar>& shape, const Scalar& sigma, const Scalar& r,
                                                const Scalar* d, int count, Scalar* out) {
  if constexpr (K == KernelType::multiquadric) {
    // IMQ's r-derivatives from g = 1/√u = 1/φ, by IMQ's own recurrence (kernel.hpp).
    const Scalar g = Scalar(1) / d[0];
    const Scalar inv_u = g * g;
    Scalar imq[kMaxKernelDerivative + 1];
    imq[0] = g;
    if (count > 1) imq[1] = -r * g * inv_u;
    detail::power_recurrence(-1, r, inv_u, 0, count, imq);
    for (int k = 0; k < count; ++k) out[k] = sigma * imq[k];
  } else if constexpr (K == KernelType::inverse_multiquadric) {
    // MQ^(k+2), from MQ'' = σ²·u^{−3/2} = σ²·g·inv_u with g = φ.
    const Scalar g = d[0];
    const Scalar inv_u = g * g;
    Scalar mq[kMaxKernelDerivative + 3];
    mq[2] = shape.sigma_sq * g * inv_u;
    if (count > 1) mq[3] = Scalar(-3) * r * mq[2] * inv_u;
    detail::power_recurrence(-3, r, inv_u, 2, count + 2, mq);
    for (int k = 0; k < count; ++k) out[k] = -mq[k + 2] / sigma;
  } else if constexpr (K == KernelType::inverse_quadric) {
    int binomial[kMaxKernelDerivative + 1];
    for (int k = 0; k < count; ++k) {
      // Row k of Pascal's triangle, built in place.
      binomial[k] = 1;
      for (int i = k - 1; i > 0; --i) binomial[i] += binomial[i - 1];
      Scalar square = Scalar(0);
      for (int i = 0; i <= k; ++i) square += Scalar(binomial[i]) * d[i] * d[k - i];
      out[k] = Scalar(-2) * sigma * square;
    }
  } else {
    static_assert(K == KernelType::gaussian);
    for (int k = 0; k < count; ++k) out[k] = sigma * d[k + 2] + d[k] / sigma;
  }
}

// The same for the kernel named at run time, computing the r-derivatives it needs.
inline void kernel_sigma_derivatives(KernelType type, double r, double sigma, int count, double* out) {
  const KernelShape<double> shape = make_kernel_shape(type, sigma);
  double d[kMaxKernelDerivative + 1];
  const auto with = [&]<KernelType K>() {
    kernel_derivatives_of<K>(shape, r, count + 2, d);
    sigma_derivatives_from<K>(shape, sigma, r, d, count, out);
  };
  switch (type) {
    case KernelType::multiquadric: return with.template operator()<KernelType::multiquadric>();
    case KernelType::gaussian: return with.template operator()<KernelType::gaussian>();
    case KernelType::inverse_multiquadric: return with.template operator()<KernelType::inverse_multiquadric>();
    case KernelType::inverse_quadric: return with.template operator()<KernelType::inverse_quadric>();
  }
}

}  // namespace mqrbf::planner
