#pragma once
// ∂/∂σ of a kernel's r-derivatives, for the optimiser's analytic gradients. Each
// kernel's σ-derivative is itself a kernel expression, so it reuses kernel_derivatives:
//   MQ:  ∂σ √u      = σ·u^{−1/2}        = σ·IMQ
//   IMQ: ∂σ u^{−1/2} = −σ·u^{−3/2}       = −MQ''/σ       (MQ'' = σ²·u^{−3/2})
//   IQ:  ∂σ u^{−1}   = −2σ·u^{−2}        = −2σ·IQ²      (Leibniz for its r-derivatives)
//   Ga:  ∂σ e^{−r²/2σ²} = (r²/σ³)·Ga     = σ·Ga'' + Ga/σ

#include "mqrbf/kernel.hpp"

namespace mqrbf::planner {

// out[k] = ∂/∂σ φ^(k)(r), k = 0 … count−1, count ≤ kMaxKernelDerivative − 1.
inline void kernel_sigma_derivatives(KernelType type, double r, double sigma, int count, double* out) {
  double d[kMaxKernelDerivative + 1];
  switch (type) {
    case KernelType::multiquadric:
      kernel_derivatives(make_kernel_shape(KernelType::inverse_multiquadric, sigma), r, count, d);
      for (int k = 0; k < count; ++k) out[k] = sigma * d[k];
      return;
    case KernelType::inverse_multiquadric:
      kernel_derivatives(make_kernel_shape(KernelType::multiquadric, sigma), r, count + 2, d);
      for (int k = 0; k < count; ++k) out[k] = -d[k + 2] / sigma;
      return;
    case KernelType::inverse_quadric: {
      kernel_derivatives(make_kernel_shape(KernelType::inverse_quadric, sigma), r, count, d);
      double binomial[kMaxKernelDerivative + 1];
      for (int k = 0; k < count; ++k) {
        // Row k of Pascal's triangle, built in place.
        binomial[k] = 1.0;
        for (int i = k - 1; i > 0; --i) binomial[i] += binomial[i - 1];
        double square = 0.0;
        for (int i = 0; i <= k; ++i) square += binomial[i] * d[i] * d[k - i];
        out[k] = -2.0 * sigma * square;
      }
      return;
    }
    case KernelType::gaussian:
      kernel_derivatives(make_kernel_shape(KernelType::gaussian, sigma), r, count + 2, d);
      for (int k = 0; k < count; ++k) out[k] = sigma * d[k + 2] + d[k] / sigma;
      return;
  }
}

}  // namespace mqrbf::planner
