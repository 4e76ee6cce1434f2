// The kernels' analytic derivatives against independent truth: the paper's closed
// forms (Eqs. 8–10), Table 2's definitions, and finite differences of the next-lower
// order for every order the evaluator uses.
#include "mqrbf/kernel.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace mqrbf {
namespace {

constexpr KernelType kAllKernels[] = {KernelType::multiquadric, KernelType::gaussian,
                                      KernelType::inverse_multiquadric, KernelType::inverse_quadric};

double phi(KernelType type, double r, double sigma) {
  const double u = r * r + sigma * sigma;
  switch (type) {
    case KernelType::multiquadric: return std::sqrt(u);
    case KernelType::gaussian: return std::exp(-r * r / (2 * sigma * sigma));
    case KernelType::inverse_multiquadric: return 1 / std::sqrt(u);
    case KernelType::inverse_quadric: return 1 / u;
  }
  return 0;
}

TEST(Kernel, ValuesMatchTable2) {
  for (KernelType type : kAllKernels) {
    for (double r : {-3.0, -0.4, 0.0, 0.7, 5.0}) {
      double d[1];
      kernel_derivatives(make_kernel_shape(type, 1.3), r, 1, d);
      EXPECT_NEAR(d[0], phi(type, r, 1.3), 1e-15) << static_cast<int>(type) << " r=" << r;
    }
  }
}

TEST(Kernel, MultiquadricMatchesPaperEquations8To10) {
  const double sigma = 1.5;
  for (double r : {-4.0, -1.0, 0.0, 0.3, 2.0, 9.0}) {
    double d[4];
    kernel_derivatives(make_kernel_shape(KernelType::multiquadric, sigma), r, 4, d);
    const double f = std::sqrt(r * r + sigma * sigma);
    EXPECT_NEAR(d[1], r / f, 1e-15);                                        // Eq. (8)
    EXPECT_NEAR(d[2], (1 - r * r / (f * f)) / f, 1e-15);                    // Eq. (9)
    EXPECT_NEAR(d[3], (3 * r * r * r / (f * f) - 3 * r) / (f * f * f), 1e-14);  // Eq. (10)
  }
}

// Central differences of order k−1 approximate order k with error O(step²·φ^(k+2)).
TEST(Kernel, EveryOrderIsTheDerivativeOfTheOrderBelow) {
  const double step = 1e-5;
  for (KernelType type : kAllKernels) {
    for (double sigma : {0.5, 1.0, 1.8}) {
      const KernelShape<double> shape = make_kernel_shape(type, sigma);
      for (double r : {-2.5, -0.6, 0.0, 0.25, 1.1, 3.7}) {
        double d[kMaxKernelDerivative + 1]{};
        double up[kMaxKernelDerivative + 1]{};
        double down[kMaxKernelDerivative + 1]{};
        kernel_derivatives(shape, r, kMaxKernelDerivative + 1, d);
        kernel_derivatives(shape, r + step, kMaxKernelDerivative + 1, up);
        kernel_derivatives(shape, r - step, kMaxKernelDerivative + 1, down);
        for (int k = 1; k <= kMaxKernelDerivative; ++k) {
          const double numeric = (up[k - 1] - down[k - 1]) / (2 * step);
          const double scale = std::max({std::abs(d[k]), std::abs(d[k - 1]), 1.0});
          EXPECT_NEAR(d[k], numeric, 1e-6 * scale)
              << "kernel " << static_cast<int>(type) << " sigma " << sigma << " r " << r << " order " << k;
        }
      }
    }
  }
}

// Parity: φ is even, so φ^(k)(−r) = (−1)^k φ^(k)(r). The Hermite form's symmetry relies on it.
TEST(Kernel, DerivativesHaveTheParityOfTheirOrder) {
  for (KernelType type : kAllKernels) {
    const KernelShape<double> shape = make_kernel_shape(type, 1.2);
    double plus[kMaxKernelDerivative + 1]{};
    double minus[kMaxKernelDerivative + 1]{};
    kernel_derivatives(shape, 0.9, kMaxKernelDerivative + 1, plus);
    kernel_derivatives(shape, -0.9, kMaxKernelDerivative + 1, minus);
    for (int k = 0; k <= kMaxKernelDerivative; ++k) {
      EXPECT_NEAR(minus[k], (k % 2 == 0 ? 1 : -1) * plus[k], 1e-12 * std::max(1.0, std::abs(plus[k])));
    }
  }
}

// The recurrence in float stays close to double far from the centre, where the
// closed forms of the multiquadric cancel catastrophically.
TEST(Kernel, FloatRecurrenceTracksDoubleFarFromTheCentre) {
  for (KernelType type : kAllKernels) {
    for (double r : {0.5, 4.0, 12.0}) {
      double d[kMaxKernelDerivative + 1];
      float f[kMaxKernelDerivative + 1];
      kernel_derivatives(make_kernel_shape(type, 1.5), r, kMaxKernelDerivative + 1, d);
      kernel_derivatives(make_kernel_shape(type, 1.5f), static_cast<float>(r), kMaxKernelDerivative + 1, f);
      for (int k = 0; k <= kMaxKernelDerivative; ++k) {
        EXPECT_NEAR(static_cast<double>(f[k]), d[k], 2e-5 * std::abs(d[k]) + 1e-30)
            << "kernel " << static_cast<int>(type) << " r " << r << " order " << k;
      }
    }
  }
}

}  // namespace
}  // namespace mqrbf
