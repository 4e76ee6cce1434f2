#pragma once
// ∂/∂σ of a kernel's r-derivatives, for the optimiser's analytic gradients. Each
// kernel's σ-derivative is itself a kernel expression, so it reuses kernel_derivatives:
//   MQ:  ∂σ √u      = σ·u^{−1/2}        = σ·IMQ
//   IMQ: ∂σ u^{−1/2} = −σ·u^{−3/2}       = −MQ''/σ       (MQ'' = σ²·u^{−3/2})
//   IQ:  ∂σ u^{−1}   = −2σ·u^{−2}        = −2σ·IQ²      (Leibniz for its r-derivatives)
//   Ga:  ∂σ e^{−r²/2σ²} = (r²/σ³)·Ga     = σ·Ga'' + Ga/σ

#include "mqrbf/kernel.hpp"

namespace mqrbf::planner {

// The kernel whose r-derivatives give K's σ-derivatives (see above).
constexpr KernelType sigma_companion(KernelType type) {
  switch (type) {
    case KernelType::multiquadric: return KernelType::inverse_multiquadric;
    case KernelType::inverse_multiquadric: return KernelType::multiquadric;
    default: return type;
  }
}

// out[k] = ∂/∂σ φ^(k)(r), k = 0 … count−1, count ≤ kMaxKernelDerivative − 1, for the
// kernel K known at compile time; companion = make_kernel_shape(sigma_companion(K), σ).
template <KernelType K>
MQRBF_ALWAYS_INLINE void sigma_derivatives_of(const KernelShape<double>& companion, double sigma, double r, int count,
                                              double* out) {
  double d[kMaxKernelDerivative + 1];
  if constexpr (K == KernelType::multiquadric) {
    kernel_derivatives_of<KernelType::inverse_multiquadric>(companion, r, count, d);
    for (int k = 0; k < count; ++k) out[k] = sigma * d[k];
  } else if constexpr (K == KernelType::inverse_multiquadric) {
    kernel_derivatives_of<KernelType::multiquadric>(companion, r, count + 2, d);
    for (int k = 0; k < count; ++k) out[k] = -d[k + 2] / sigma;
  } else if constexpr (K == KernelType::inverse_quadric) {
    kernel_derivatives_of<KernelType::inverse_quadric>(companion, r, count, d);
    double binomial[kMaxKernelDerivative + 1];
    for (int k = 0; k < count; ++k) {
      // Row k of Pascal's triangle, built in place.
      binomial[k] = 1.0;
      for (int i = k - 1; i > 0; --i) binomial[i] += binomial[i - 1];
      double square = 0.0;
      for (int i = 0; i <= k; ++i) square += binomial[i] * d[i] * d[k - i];
      out[k] = -2.0 * sigma * square;
    }
  } else {
    static_assert(K == KernelType::gaussian);
    kernel_derivatives_of<KernelType::gaussian>(companion, r, count + 2, d);
    for (int k = 0; k < count; ++k) out[k] = sigma * d[k + 2] + d[k] / sigma;
  }
}

// The same for the kernel named at run time.
inline void kernel_sigma_derivatives(KernelType type, double r, double sigma, int count, double* out) {
  const KernelShape<double> companion = make_kernel_shape(sigma_companion(type), sigma);
  switch (type) {
    case KernelType::multiquadric: return sigma_derivatives_of<KernelType::multiquadric>(companion, sigma, r, count, out);
    case KernelType::gaussian: return sigma_derivatives_of<KernelType::gaussian>(companion, sigma, r, count, out);
    case KernelType::inverse_multiquadric:
      return sigma_derivatives_of<KernelType::inverse_multiquadric>(companion, sigma, r, count, out);
    case KernelType::inverse_quadric:
      return sigma_derivatives_of<KernelType::inverse_quadric>(companion, sigma, r, count, out);
  }
}

}  // namespace mqrbf::planner
