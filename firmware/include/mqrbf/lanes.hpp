#pragma once
// Lanes<T, N>: N values of a scalar type operated on together, element by element.
// The evaluator runs the kernel recurrence on one Lanes per group of four joints, so
// the compiler emits SIMD instructions (SSE on x86-64: one float register holds four
// joints) and a scalar target simply gets four unrolled copies. Lanes<T, N> is itself a
// scalar type for kernel_derivatives: it has Lanes(int), + − × ÷, unary −, rsqrt, sqrt, inverse and exp.

#include <cstddef>

#include "mqrbf/scalar_math.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mqrbf {

template <typename T, int N>
struct Lanes {
  // Not zeroed by default: every operation writes all lanes, and the planner's arrays of
  // derivatives on Lanes were a third of its gradient's time in zeroing. Lanes x{} is 0.
  T v[static_cast<std::size_t>(N)];

  constexpr Lanes() = default;
  MQRBF_ALWAYS_INLINE constexpr explicit Lanes(int x) {
    for (int i = 0; i < N; ++i) v[i] = T(x);
  }
  MQRBF_ALWAYS_INLINE static constexpr Lanes broadcast(T x) {
    Lanes r;
    for (int i = 0; i < N; ++i) r.v[i] = x;
    return r;
  }

  MQRBF_ALWAYS_INLINE friend constexpr Lanes operator+(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int i = 0; i < N; ++i) r.v[i] = a.v[i] + b.v[i];
    return r;
  }
  MQRBF_ALWAYS_INLINE friend constexpr Lanes operator-(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int i = 0; i < N; ++i) r.v[i] = a.v[i] - b.v[i];
    return r;
  }
  MQRBF_ALWAYS_INLINE friend constexpr Lanes operator*(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int i = 0; i < N; ++i) r.v[i] = a.v[i] * b.v[i];
    return r;
  }
  MQRBF_ALWAYS_INLINE friend constexpr Lanes operator/(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int i = 0; i < N; ++i) r.v[i] = a.v[i] / b.v[i];
    return r;
  }
  MQRBF_ALWAYS_INLINE friend constexpr Lanes operator-(const Lanes& a) {
    Lanes r;
    for (int i = 0; i < N; ++i) r.v[i] = -a.v[i];
    return r;
  }
  MQRBF_ALWAYS_INLINE constexpr Lanes& operator+=(const Lanes& b) { return *this = *this + b; }
};

// x in every lane of S, or x itself when S is a plain scalar type: code templated on
// its lane type then reads the same for one value and for N.
template <typename S, typename T>
MQRBF_ALWAYS_INLINE constexpr S broadcast_to(const T& x) {
  if constexpr (requires { S::broadcast(x); }) {
    return S::broadcast(x);
  } else {
    return S(x);
  }
}

template <typename T, int N>
MQRBF_ALWAYS_INLINE constexpr Lanes<T, N> rsqrt(const Lanes<T, N>& x) {
  Lanes<T, N> r;
  for (int i = 0; i < N; ++i) r.v[i] = rsqrt(x.v[i]);
  return r;
}

template <typename T, int N>
MQRBF_ALWAYS_INLINE constexpr Lanes<T, N> sqrt(const Lanes<T, N>& x) {
  Lanes<T, N> r;
  for (int i = 0; i < N; ++i) r.v[i] = sqrt(x.v[i]);
  return r;
}

// Lane by lane, so that a scalar's own pair (fixed point: one Newton iteration for
// both) is kept.
template <typename T, int N>
MQRBF_ALWAYS_INLINE constexpr RootPair<Lanes<T, N>> sqrt_and_rsqrt(const Lanes<T, N>& x) {
  RootPair<Lanes<T, N>> r{};
  for (int i = 0; i < N; ++i) {
    const RootPair<T> p = sqrt_and_rsqrt(x.v[i]);
    r.root.v[i] = p.root;
    r.inverse.v[i] = p.inverse;
  }
  return r;
}

template <typename T, int N>
MQRBF_ALWAYS_INLINE constexpr Lanes<T, N> inverse(const Lanes<T, N>& x) {
  Lanes<T, N> r;
  for (int i = 0; i < N; ++i) r.v[i] = inverse(x.v[i]);
  return r;
}

template <typename T, int N>
MQRBF_ALWAYS_INLINE constexpr Lanes<T, N> exp(const Lanes<T, N>& x) {
  Lanes<T, N> r;
  for (int i = 0; i < N; ++i) r.v[i] = exp(x.v[i]);
  return r;
}

#if defined(__SSE2__)
// std::sqrt may set errno, which keeps the compiler from vectorising it; the SSE
// instructions give the same correctly rounded results, four (two) at a time.
MQRBF_ALWAYS_INLINE Lanes<float, 4> rsqrt(const Lanes<float, 4>& x) {
  Lanes<float, 4> r;
  _mm_storeu_ps(r.v, _mm_div_ps(_mm_set1_ps(1.0f), _mm_sqrt_ps(_mm_loadu_ps(x.v))));
  return r;
}
MQRBF_ALWAYS_INLINE Lanes<float, 4> sqrt(const Lanes<float, 4>& x) {
  Lanes<float, 4> r;
  _mm_storeu_ps(r.v, _mm_sqrt_ps(_mm_loadu_ps(x.v)));
  return r;
}
MQRBF_ALWAYS_INLINE Lanes<double, 4> sqrt(const Lanes<double, 4>& x) {
  Lanes<double, 4> r;
  _mm_storeu_pd(r.v, _mm_sqrt_pd(_mm_loadu_pd(x.v)));
  _mm_storeu_pd(r.v + 2, _mm_sqrt_pd(_mm_loadu_pd(x.v + 2)));
  return r;
}
MQRBF_ALWAYS_INLINE Lanes<double, 4> rsqrt(const Lanes<double, 4>& x) {
  Lanes<double, 4> r;
  const __m128d one = _mm_set1_pd(1.0);
  _mm_storeu_pd(r.v, _mm_div_pd(one, _mm_sqrt_pd(_mm_loadu_pd(x.v))));
  _mm_storeu_pd(r.v + 2, _mm_div_pd(one, _mm_sqrt_pd(_mm_loadu_pd(x.v + 2))));
  return r;
}
// The SSE sqrt and rsqrt above, four at a time, rather than lane by lane.
MQRBF_ALWAYS_INLINE RootPair<Lanes<float, 4>> sqrt_and_rsqrt(const Lanes<float, 4>& x) { return {sqrt(x), rsqrt(x)}; }
MQRBF_ALWAYS_INLINE RootPair<Lanes<double, 4>> sqrt_and_rsqrt(const Lanes<double, 4>& x) { return {sqrt(x), rsqrt(x)}; }
#endif

}  // namespace mqrbf
