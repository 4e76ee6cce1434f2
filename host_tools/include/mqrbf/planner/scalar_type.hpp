#pragma once
// From a number format chosen at run time (a blob's header, --scalar) to the C++ type
// the firmware's templates are instantiated with. Each fixed-point format is one more
// instantiation of every template it reaches (about 4 s of compile time for the
// evaluator alone), so the host covers a useful set rather than all 30 + 62, and only
// blob_evaluator.cpp instantiates them: q3.28 … q23.8 and q7.56 … q47.16 in steps of
// 4. The firmware itself takes any F.

#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>

#include "mqrbf/fixed_point.hpp"
#include "mqrbf/planner/export.hpp"

namespace mqrbf::planner {

inline constexpr int kMinFraction32 = 8;
inline constexpr int kMaxFraction32 = 28;
inline constexpr int kMinFraction64 = 16;
inline constexpr int kMaxFraction64 = 56;
inline constexpr int kStep64 = 4;

constexpr bool host_supports(ScalarFormat format, int fraction_bits) {
  if (format == ScalarFormat::q32) return fraction_bits >= kMinFraction32 && fraction_bits <= kMaxFraction32;
  if (format == ScalarFormat::q64) {
    return fraction_bits >= kMinFraction64 && fraction_bits <= kMaxFraction64 && fraction_bits % kStep64 == 0;
  }
  return fraction_bits == 0;
}

// "q<I>.<F>" of a fixed-point format of `bits` bits, I = bits − 1 − F (to_string of
// ScalarChoice lives in mqrbf_export; the planner library names formats with this).
inline std::string fixed_point_name(int bits, int fraction_bits) {
  return "q" + std::to_string(bits - 1 - fraction_bits) + "." + std::to_string(fraction_bits);
}

// "double, float, q3.28 … q23.8, q7.56 … q47.16 (F a multiple of 4)", for a message
// refusing a format outside host_supports.
inline std::string host_scalar_formats() {
  return "double, float, " + fixed_point_name(32, kMaxFraction32) + " … " + fixed_point_name(32, kMinFraction32) +
         ", " + fixed_point_name(64, kMaxFraction64) + " … " + fixed_point_name(64, kMinFraction64) +
         " (F a multiple of " + std::to_string(kStep64) + ")";
}

namespace detail {
// Fixed<Storage, kFirst + kStep·i> for the i whose F is fraction_bits.
template <typename Storage, int kFirst, int kStep, typename Fn, int... I>
auto dispatch_fixed(int fraction_bits, Fn& fn, std::integer_sequence<int, I...>) {
  using R = decltype(fn(std::type_identity<Fixed<Storage, kFirst>>{}));
  R result{};
  ((fraction_bits == kFirst + kStep * I ? (result = fn(std::type_identity<Fixed<Storage, kFirst + kStep * I>>{}), true)
                                        : false) ||
   ...);
  return result;
}
}  // namespace detail

// fn(std::type_identity<Scalar>{}) for the format's C++ type; every instantiation must
// return the same type R. A format the host does not cover returns R{} (check
// host_supports first where R{} is a valid answer).
template <typename Fn>
auto with_scalar_type(ScalarChoice scalar, Fn&& fn) {
  switch (scalar.format) {
    case ScalarFormat::f32: return fn(std::type_identity<float>{});
    case ScalarFormat::q32:
      return detail::dispatch_fixed<std::int32_t, kMinFraction32, 1>(
          scalar.fraction_bits, fn, std::make_integer_sequence<int, kMaxFraction32 - kMinFraction32 + 1>{});
    case ScalarFormat::q64:
      return detail::dispatch_fixed<std::int64_t, kMinFraction64, kStep64>(
          scalar.fraction_bits, fn, std::make_integer_sequence<int, (kMaxFraction64 - kMinFraction64) / kStep64 + 1>{});
    case ScalarFormat::f64: break;
  }
  return fn(std::type_identity<double>{});
}

}  // namespace mqrbf::planner
