#pragma once
// ∂/∂σ of a kernel's r-derivatives, for the optimiser's analytic gradients. Each
// kernel's σ-derivative is itself a kernel expression, so it reuses kernel_derivatives:
//   MQ:  ∂σ √u      = σ·u^{−1/2}        = σ·IMQ
//   IMQ: ∂σ u^{−1/2} = −σ·u^{−3/2}       = −MQ''/σ       (MQ'' = σ²·u^{−3/2})
//   IQ:  ∂σ u^{−1}   = −2σ·u^{−2}        = −2σ·IQ²      (Leibniz for its r-derivatives)
//   Ga:  ∂σ e^{−r²/2σ²} = (r²/σ³)·Ga     = σ·Ga'' + Ga/σ

#include "mqrbf/kernel.hpp"

namespace mqrbf::planner {

// ∂/∂σ φ^(k)(r) for one kernel and σ; the companion kernel's shape is made once, as
// the optimiser evaluates it at every term of every quadrature node.
class SigmaDerivatives {
 public:
  SigmaDerivatives(KernelType type, double sigma)
      : type_(type), sigma_(sigma), companion_(make_kernel_shape(companion(type), sigma)) {}

  // out[k] = ∂/∂σ φ^(k)(r), k = 0 … count−1, count ≤ kMaxKernelDerivative − 1.
  void operator()(double r, int count, double* out) const {
    double d[kMaxKernelDerivative + 1];
    switch (type_) {
      case KernelType::multiquadric:
        kernel_derivatives_of<KernelType::inverse_multiquadric>(companion_, r, count, d);
        for (int k = 0; k < count; ++k) out[k] = sigma_ * d[k];
        return;
      case KernelType::inverse_multiquadric:
        kernel_derivatives_of<KernelType::multiquadric>(companion_, r, count + 2, d);
        for (int k = 0; k < count; ++k) out[k] = -d[k + 2] / sigma_;
        return;
      case KernelType::inverse_quadric: {
        kernel_derivatives_of<KernelType::inverse_quadric>(companion_, r, count, d);
        double binomial[kMaxKernelDerivative + 1];
        for (int k = 0; k < count; ++k) {
          // Row k of Pascal's triangle, built in place.
          binomial[k] = 1.0;
          for (int i = k - 1; i > 0; --i) binomial[i] += binomial[i - 1];
          double square = 0.0;
          for (int i = 0; i <= k; ++i) square += binomial[i] * d[i] * d[k - i];
          out[k] = -2.0 * sigma_ * square;
        }
        return;
      }
      case KernelType::gaussian:
        kernel_derivatives_of<KernelType::gaussian>(companion_, r, count + 2, d);
        for (int k = 0; k < count; ++k) out[k] = sigma_ * d[k + 2] + d[k] / sigma_;
        return;
    }
  }

 private:
  static constexpr KernelType companion(KernelType type) {
    switch (type) {
      case KernelType::multiquadric: return KernelType::inverse_multiquadric;
      case KernelType::inverse_multiquadric: return KernelType::multiquadric;
      default: return type;
    }
  }

  KernelType type_;
  double sigma_;
  KernelShape<double> companion_;
};

}  // namespace mqrbf::planner
