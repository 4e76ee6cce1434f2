#pragma once
// The few elementary functions the kernels need, as overloads per scalar type.
// A new scalar (the fixed-point types) adds its own overloads in its own header;
// kernel code calls these unqualified so that overload resolution picks the right one.

#include <cmath>

namespace mqrbf {

inline float rsqrt(float x) { return 1.0f / std::sqrt(x); }
inline double rsqrt(double x) { return 1.0 / std::sqrt(x); }

inline float exp(float x) { return std::exp(x); }
inline double exp(double x) { return std::exp(x); }

}  // namespace mqrbf
