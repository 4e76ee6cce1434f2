#pragma once
// Evaluator<Scalar>: the controller's trajectory evaluation, over a parsed blob.
//
//   mqrbf::Evaluator<float> e;                        // or double, Q32<F>, Q64<F>
//   mqrbf::Status s = e.init(view, 1'000'000);        // blob parsed by parse_blob; period 1 ms
//   mqrbf::Setpoints<float> out;
//   e.sample(tick, out);                              // t = tick × period, exact in integers
//   out.q[j], out.v[j], out.a[j], out.j[j]            // q, q', q'', q''' of joint j
//
// - init() checks that the blob's kernel is compiled into this build
//   (kernel_not_compiled_in otherwise: config.hpp), that its stored number format is
//   Scalar's (scalar_mismatch otherwise: a float target runs a float blob, verified as
//   such by the host) and that the period is positive; it precomputes σ² and 1/σ² per
//   joint (32-bit fixed point: σ² exact and its exponent, and which row orders occur)
//   and the end states.
// - Only the kernels compiled in are instantiated (one evaluation loop each), and
//   Evaluator<Scalar> of a number format left out of the build does not compile.
// - sample() reads the blob's numbers in place (no copy, no allocation, no exception),
//   in a loop over the basis rows and the groups of four joints only: its run time does
//   not depend on t or on the numbers (32-bit fixed point's, on which rows share a
//   centre: fixed once per blob by init). Time is tick × period in integer nanoseconds, so
//   rounding never accumulates over a long run; it is converted to Scalar once per call.
// - Outside [0, T] it holds the end state: the position at the nearer end, zero
//   velocity, acceleration and jerk. It never extrapolates.
// - Joints ≥ joint_count() read zero.
//
// The arithmetic is basis.hpp's accumulate_term on Lanes<Scalar, 4> (four joints at a
// time), the very routine the host planner evaluates with; 32-bit fixed point evaluates
// the power kernels (MQ, IMQ, IQ) on raw words instead, joint by joint
// (fixed_evaluation below: no saturation or rounding inside a term, no division).
// Either way the host's verify runs this very code on the blob it exports.

#include <array>
#include <bit>
#include <cstddef>
#include <type_traits>
#include <cstdint>
#include <cstring>
#include <limits>

#include "mqrbf/basis.hpp"
#include "mqrbf/blob.hpp"
#include "mqrbf/fixed_point.hpp"
#include "mqrbf/kernel.hpp"
#include "mqrbf/lanes.hpp"
#include "mqrbf/status.hpp"

namespace mqrbf {

// The blob format that holds a scalar type's numbers.
template <typename Scalar>
struct ScalarTraits;
template <>
struct ScalarTraits<double> {
  static constexpr ScalarFormat format = ScalarFormat::f64;
  static constexpr int fraction_bits = 0;
};
template <>
struct ScalarTraits<float> {
  static constexpr ScalarFormat format = ScalarFormat::f32;
  static constexpr int fraction_bits = 0;
};
template <int F>
struct ScalarTraits<Fixed<std::int32_t, F>> {
  static constexpr ScalarFormat format = ScalarFormat::q32;
  static constexpr int fraction_bits = F;
};
template <int F>
struct ScalarTraits<Fixed<std::int64_t, F>> {
  static constexpr ScalarFormat format = ScalarFormat::q64;
  static constexpr int fraction_bits = F;
};

constexpr double to_double(double x) { return x; }
constexpr double to_double(float x) { return static_cast<double>(x); }

template <typename Scalar>
struct Setpoints {
  std::array<Scalar, kMaxJoints> q{};  // position
  std::array<Scalar, kMaxJoints> v{};  // velocity
  std::array<Scalar, kMaxJoints> a{};  // acceleration
  std::array<Scalar, kMaxJoints> j{};  // jerk
};

// t_ns nanoseconds in seconds, as Scalar: one correctly rounded conversion for double,
// two roundings for float, round-to-nearest for fixed point (saturating).
template <typename Scalar>
constexpr Scalar seconds_from_ns(std::int64_t t_ns) {
  if constexpr (is_fixed_point_v<Scalar>) {
    // t · 2^F = t_ns · (2^92 / 10^9) / 2^(92 − F): one 64×64 multiply, exact to ≪ 1 ulp.
    constexpr int F = Scalar::kFractionBits;
    constexpr std::uint64_t kScale = [] {
      bool overflow = false;
      return fixed_detail::divide_round({std::uint64_t{1} << 28, 0}, 1'000'000'000u, overflow);
    }();
    bool overflow = false;
    const bool negative = t_ns < 0;
    const std::uint64_t magnitude =
        negative ? static_cast<std::uint64_t>(-(t_ns + 1)) + 1u : static_cast<std::uint64_t>(t_ns);
    const std::uint64_t raw = fixed_detail::shift_right_round(fixed_detail::mul_wide(magnitude, kScale), 92 - F, overflow);
    if (overflow) return negative ? Scalar::lowest() : Scalar::max();
    return Scalar::from_magnitude(negative, raw, 0);
  } else {
    return static_cast<Scalar>(t_ns) / Scalar(1'000'000'000);
  }
}

namespace fixed_evaluation {

// The power kernels (u^p, u = r² + σ²: MQ, IMQ, IQ) in 32-bit fixed point, as the
// evaluator's inner loop runs them: integer arithmetic on the raw words, where the
// Fixed operators would clamp and round every product (those checks were 90 % of the
// instructions on a Cortex-M4). Per term:
//   - u exactly, in 64 bits (2F fraction bits), normalised to u = M · 4^E (M in [1, 4));
//   - Y = 1/√M by fixed_point.hpp's rsqrt_one_step (a quadratic seed, one Newton step of
//     32×32-bit multiplies), so that g = 1/√u = Y · 2^(F−E) with no division anywhere;
//   - the dimensionless s = r·g (|s| < 1) and h = σ²/u = 1 − s²; every derivative is
//     φ^(k) = D_k(s) · g^(k−2p), where D_{k+1} = 2(p−k)·s·D_k + k(2p−k+1)·D_{k−1}
//     (kernel.hpp's recurrence divided by g^(k+1−2p)), a polynomial in s with integer
//     coefficients, bounded (|D_6| ≤ 45, 720, 5040 for MQ, IMQ, IQ), each held with
//     as many fraction bits as its bound leaves;
//   - g in the joint's own scale, G = g · 2^(E₀−F) ≤ 1 with E₀ the exponent of σ² (u ≥ σ²)
//     or F where σ ≥ 1,
//     so that w · D_k · G^(k−2p) is one 32×32 → 64 multiply-accumulate (SMLAL) into a sum
//     per row order and derivative, scaled by 2^((k−2p)(F−E₀)) once per joint at the end.
//     Each term is thus exact to 2^−26 of its largest value (at r = 0) or of 1·|w|;
//   - the multiquadric's value √u grows with r instead: it is M·Y · 2^(E−F), shifted
//     into a sum with 8 fraction bits more than the format term by term.
// Every sum is rounded and saturated once per output. The multiquadric keeps kernel.hpp's
// precautions: √u from M·Y rather than u·g, and the recurrence from D_2 = h with
// p = −3/2 (1 − s² is exact to 2^−30, not a difference of nearly equal products of the
// result's size).
struct PowerKernel {
  int twice_p;   // 2p of the recurrence
  int base;      // the recurrence starts from D_base (= h for MQ, 1 otherwise)
  int g_offset;  // φ^(k) = D_k · g^(k + g_offset)
  // ⌈log2 max |D_k|⌉ over |s| ≤ 1 for k = 0 … 6 (max |D_k|: MQ 1, 1, 1, 1.15, 3, 9.9,
  // 45; IMQ k!; IQ (k+1)!): D_k is held with kDBits − that many fraction bits.
  int magnitude_bits[7];
};
template <KernelType K>
constexpr PowerKernel kPower = K == KernelType::multiquadric           ? PowerKernel{-3, 2, -1, {0, 0, 0, 1, 2, 4, 6}}
                               : K == KernelType::inverse_multiquadric ? PowerKernel{-1, 0, 1, {0, 0, 1, 3, 5, 7, 10}}
                                                                       : PowerKernel{-2, 0, 2, {0, 1, 3, 5, 7, 10, 13}};
// |D_k · G^m| ≤ 2^26 in its format and |w| < 2^31: each product is below 2^57 and 32 of
// them (kMaxTermsPerJoint) below 2^62, so the sums cannot overflow.
inline constexpr int kDBits = 26;
static_assert(kMaxTermsPerJoint <= 32);
constexpr int d_bits(const PowerKernel& p, int k) { return kDBits - p.magnitude_bits[k]; }

// Each of the recurrence's two products, |2(p−j)·s·D_k| and |j(2p−j+1)·D_{k−1}|, stays
// below 2^30 in D_{k+1}'s format.
constexpr bool recurrence_fits(const PowerKernel& p) {
  for (int k = p.base; k < 6; ++k) {
    const int j = k - p.base;
    const int a = p.twice_p - 2 * j;
    const int b = j * (p.twice_p - j + 1);
    const int room = 30 - kDBits + p.magnitude_bits[k + 1];
    if (((a < 0 ? -a : a) << p.magnitude_bits[k]) >= (1 << room)) return false;
    if (j > 0 && ((b < 0 ? -b : b) << p.magnitude_bits[k - 1]) >= (1 << room)) return false;
  }
  return true;
}
static_assert(recurrence_fits(kPower<KernelType::multiquadric>));
static_assert(recurrence_fits(kPower<KernelType::inverse_multiquadric>));
static_assert(recurrence_fits(kPower<KernelType::inverse_quadric>));

inline constexpr int kAccumulatorBits = 8;  // fraction bits beyond the format's in the value sums
// Terms are kept below 2^56 (in accumulator units), so that 32 of them cannot overflow
// int64; a term that large is 2^17 times beyond any Q32 format's range, and the sum
// saturates anyway.
inline constexpr int kSafeShift = 6;

// p · 2^−n rounded to nearest, for |p| < 2^62; kept within ±2^56.
MQRBF_ALWAYS_INLINE constexpr std::int64_t scaled_term(std::int64_t p, int n) {
  if (n >= kSafeShift) [[likely]] {
    n = n < 62 ? n : 62;  // |p| · 2^−62 < 1: rounds to −1, 0 or 1 as it should
    // (p + 2^(n−1)) >> n without the 64-bit constant: one variable shift, not two.
    return ((p >> (n - 1)) + 1) >> 1;
  }
  constexpr std::int64_t kLimit = std::int64_t{1} << 56;
  std::int64_t v = 0;
  if (n > 0) {
    v = (p + (std::int64_t{1} << (n - 1))) >> n;
  } else {
    const int k = -n < 56 ? -n : 56;
    v = p > (kLimit >> k) ? kLimit : p < -(kLimit >> k) ? -kLimit : p * (std::int64_t{1} << k);
  }
  return v > kLimit ? kLimit : v < -kLimit ? -kLimit : v;
}

// a · b, 32 × 32 → 64 bits. GCC loses the sign extension of some operands it knows to
// be non-negative and multiplies 64 × 64 bits (UMULL and two MLAs); on Arm one SMULL.
MQRBF_ALWAYS_INLINE constexpr std::int64_t wide_mul(std::int32_t a, std::int32_t b) {
#if defined(__arm__) && defined(__thumb2__)
  if (!std::is_constant_evaluated()) {
    std::uint32_t lo = 0;
    std::int32_t hi = 0;
    asm("smull %0, %1, %2, %3" : "=r"(lo), "=r"(hi) : "r"(a), "r"(b));
    return static_cast<std::int64_t>((static_cast<std::uint64_t>(static_cast<std::uint32_t>(hi)) << 32) | lo);
  }
#endif
  return static_cast<std::int64_t>(a) * b;
}

// (a · b) >> s rounded, for products whose result fits in 32 bits.
MQRBF_ALWAYS_INLINE constexpr std::int32_t mul_round(std::int32_t a, std::int32_t b, int s) {
  return static_cast<std::int32_t>((wide_mul(a, b) + (std::int64_t{1} << (s - 1))) >> s);
}

// u = M · 4^E for u ≥ 1: E, and M · 2^30 in [2^30, 2^32).
struct Normalized {
  std::uint32_t m;
  int e;
};
// The top 32 bits of u · 4^(16−e) with u in [4^(e−1), 4^e), on 32-bit words: a 64-bit
// variable shift is a dozen instructions on a Cortex-M.
MQRBF_ALWAYS_INLINE constexpr Normalized normalize(std::uint64_t u) {
  const auto hi = static_cast<std::uint32_t>(u >> 32);
  const auto lo = static_cast<std::uint32_t>(u);
  if (hi != 0) [[likely]] {
    const int e = (65 - std::countl_zero(hi)) / 2;  // 17 … 32
    const int a = 64 - 2 * e;                       // 0 … 30
    return {(hi << a) | ((lo >> 1) >> (31 - a)), e - 1};
  }
  const int e = (33 - std::countl_zero(lo)) / 2;  // 1 … 16 (u ≥ 1)
  return {lo << (32 - 2 * e), e - 1};
}

// One joint's sums: the value sum of the multiquadric (kAccumulatorBits more fraction
// bits than the format) and, per row order and derivative, Σ w · D_k · G^(k−2p).
struct Sums {
  std::int64_t value = 0;
  std::int64_t term[4][4]{};  // [row order][derivative]
};

// Rows that share a centre (Hermite's boundary rows: orders 0 … 3 at t = 0 and at T)
// share u, g, s, the D_k and the powers of G: a group evaluates them once, up to
// D_(Highest+3), and adds w_o · φ^(o + i)(t − c), i = 0 … 3, for each order o in
// orders, for kernel K in Q32<F> raw words; w[o] is the weight of the group's row of
// order o, e0 is E₀ of the joint's σ². Every sum gets the very terms a row on its own
// would add.
template <KernelType K, int Highest, int F>
MQRBF_ALWAYS_INLINE void accumulate_power_group(std::int32_t t, std::int32_t c, const std::int32_t* w, unsigned orders,
                                                std::uint64_t sigma_sq, int e0, Sums& sums) {
  constexpr PowerKernel P = kPower<K>;
  constexpr int kHighest = Highest + 3;
  std::int32_t r = 0;
  if (__builtin_sub_overflow(t, c, &r)) r = t < 0 ? -std::numeric_limits<std::int32_t>::max() : std::numeric_limits<std::int32_t>::max();
  // r² ≤ 2^62 and σ² < 2^62, so u < 2^63; σ > 0 (init), so u ≥ 1.
  const std::uint64_t u = static_cast<std::uint64_t>(static_cast<std::int64_t>(r) * r) + sigma_sq;
  const auto [m, E] = normalize(u);
  const std::uint64_t y_wide = fixed_detail::rsqrt_one_step(m);  // Y · 2^31, in (2^30, 2^31]
  const auto y = static_cast<std::int32_t>(y_wide < 0x7FFFFFFFu ? y_wide : 0x7FFFFFFFu);
  // s = r·g = r·Y·2^(−31−E), with 30 fraction bits: |s| < 1. |r| < 2^(E+1), so for
  // E ≤ 30 r·2^(30−E) is exact in 32 bits and s one rounded 32×32 product.
  const auto s = E <= 30 ? mul_round(r * (std::int32_t{1} << (30 - E)), y, 31)
                         : static_cast<std::int32_t>(((wide_mul(r, y) >> E) + 1) >> 1);

  std::int32_t d[static_cast<std::size_t>(kHighest + 1)]{};  // D_k with d_bits(P, k) fraction bits
  if constexpr (P.base == 2) {
    constexpr int kDown = 30 - kDBits;
    const std::int32_t h = (std::int32_t{1} << 30) - mul_round(s, s, 30);  // 1 − s², 30 fraction bits
    d[1] = (s + (1 << (kDown - 1))) >> kDown;
    d[2] = (h + (1 << (kDown - 1))) >> kDown;
  } else {
    d[0] = std::int32_t{1} << d_bits(P, 0);
  }
#pragma GCC unroll 8
  for (int k = P.base; k < kHighest; ++k) {
    const int j = k - P.base;
    const std::int32_t a = mul_round(s, d[k], 30 + d_bits(P, k) - d_bits(P, k + 1)) * (P.twice_p - 2 * j);
    if (j == 0) {
      d[k + 1] = a;
    } else {
      const int down = d_bits(P, k - 1) - d_bits(P, k + 1);
      std::int32_t b = d[k - 1] * (j * (P.twice_p - j + 1));  // below 2^30 (recurrence_fits)
      if (down > 0) b = (b + (1 << (down - 1))) >> down;
      d[k + 1] = a + b;
    }
  }

  if constexpr (K == KernelType::multiquadric) {
    if ((orders & 1u) != 0) {
      // √u = √M · 2^(E−F), √M = M·Y with 30 fraction bits.
      const std::uint64_t root_wide = (static_cast<std::uint64_t>(m) * static_cast<std::uint32_t>(y) + (1u << 30)) >> 31;
      const auto root = static_cast<std::int32_t>(root_wide < 0x7FFFFFFFu ? root_wide : 0x7FFFFFFFu);
      sums.value += scaled_term(wide_mul(w[0], root), 30 + F - E - kAccumulatorBits);
    }
  }

  // G = Y · 2^(E₀−E) with 31 fraction bits (E ≥ E₀ as u ≥ σ²), and its powers.
  const int shift = E - e0;
  const std::int32_t g = shift < 31 ? static_cast<std::int32_t>((static_cast<std::uint32_t>(y) + ((1u << shift) >> 1)) >> shift) : 0;
  constexpr int kTopPower = kHighest + P.g_offset;
  std::int32_t g_power[static_cast<std::size_t>(kTopPower > 1 ? kTopPower + 1 : 2)]{};
  g_power[1] = g;
#pragma GCC unroll 8
  for (int i = 2; i <= kTopPower; ++i) g_power[i] = mul_round(g_power[i - 1], g, 31);

  // D_k · G^(k + g_offset), the same for every order that needs it.
  std::int32_t product[static_cast<std::size_t>(kHighest + 1)]{};
#pragma GCC unroll 8
  for (int k = 0; k <= kHighest; ++k) {
    const int power = k + P.g_offset;
    if (power >= 0) product[k] = power == 0 ? d[k] : mul_round(d[k], g_power[power], 31);
  }
#pragma GCC unroll 4
  for (int order = 0; order <= Highest; ++order) {
    if (((orders >> order) & 1u) == 0) continue;
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) {
      const int k = order + i;
      if (k + P.g_offset < 0) continue;  // the value, above
      sums.term[order][i] += wide_mul(w[order], product[k]);
    }
  }
}

// A joint's four outputs from its sums: Q32 raw words, rounded and saturated.
// orders: bit o set if the blob has rows of order o (the other sums are zero).
// kUnitScale: E₀ = F (σ ≥ 1, see init), so that every shift is a constant.
template <KernelType K, int F, bool kUnitScale>
MQRBF_ALWAYS_INLINE void finish_with(const Sums& sums, int e0, unsigned orders, std::int32_t* out) {
  constexpr PowerKernel P = kPower<K>;
  constexpr std::int64_t kMax = std::numeric_limits<std::int32_t>::max();
  const int delta = kUnitScale ? 0 : e0 - F;
#pragma GCC unroll 4
  for (int i = 0; i < 4; ++i) {
    std::int64_t total = i == 0 ? sums.value : 0;  // each part below 2^56: no overflow
#pragma GCC unroll 4
    for (int order = 0; order < 4; ++order) {
      const int k = order + i;
      const int power = k + P.g_offset;
      if (power < 0 || ((orders >> order) & 1u) == 0) continue;
      // Σ w·D_k·G^power has F + d_bits fraction bits in units of 2^(power·(F−E₀)).
      total += scaled_term(sums.term[order][i], d_bits(P, k) + power * delta - kAccumulatorBits);
    }
    const std::int64_t v = (total + (std::int64_t{1} << (kAccumulatorBits - 1))) >> kAccumulatorBits;
    out[i] = static_cast<std::int32_t>(v > kMax ? kMax : v < -kMax ? -kMax : v);
  }
}

template <KernelType K, int F>
MQRBF_ALWAYS_INLINE void finish(const Sums& sums, int e0, unsigned orders, std::int32_t* out) {
  if (e0 == F) {
    finish_with<K, F, true>(sums, e0, orders, out);
  } else {
    finish_with<K, F, false>(sums, e0, orders, out);
  }
}

}  // namespace fixed_evaluation

template <typename Scalar>
class Evaluator {
 public:
  static constexpr int kLanes = static_cast<int>(kBlobLaneGroup);
  static constexpr std::size_t kMaxGroups = (kMaxJoints + kBlobLaneGroup - 1) / kBlobLaneGroup;
  using Lane = Lanes<Scalar, kLanes>;
  // 32-bit fixed point evaluates the power kernels joint by joint on raw words
  // (fixed_evaluation above); everything else runs accumulate_term on Lanes.
  static constexpr bool kRawFixed = [] {
    if constexpr (is_fixed_point_v<Scalar>) return Scalar::kBits == 32;
    return false;
  }();
  static_assert(scalar_format_compiled_in(ScalarTraits<Scalar>::format),
                "this number format is not compiled into this build (MQRBF_CONFIG_SCALAR_FORMATS, config.hpp)");

  Status init(const BlobView& blob, std::int64_t period_ns) {
    ready_ = false;
    if (blob.data == nullptr || blob.joint_count == 0 || blob.joint_count > kMaxJoints ||
        blob.lane_stride > kMaxJoints || blob.row_count > kMaxTermsPerJoint) {
      return StatusCode::invalid_argument;  // not a view parse_blob filled
    }
    // parse_blob refuses such a blob already; a view filled otherwise must not reach
    // evaluate(), which has no code for the kernel.
    if (!kernel_compiled_in(blob.kernel)) {
      return StatusCode::kernel_not_compiled_in;
    }
    if (blob.scalar != ScalarTraits<Scalar>::format ||
        blob.fraction_bits != ScalarTraits<Scalar>::fraction_bits) {
      return StatusCode::scalar_mismatch;
    }
    if (period_ns <= 0) {
      return StatusCode::invalid_argument;
    }
    view_ = blob;
    period_ns_ = period_ns;
    groups_ = static_cast<std::size_t>(blob.lane_stride) / kBlobLaneGroup;
    for (std::size_t g = 0; g < groups_; ++g) {
      const Lane sigma = load(blob.layout.sigma, g * kBlobLaneGroup);
      shapes_[g] = make_kernel_shape<Lane>(blob.kernel, sigma);
    }
    if constexpr (kRawFixed) {
      row_orders_ = 0;
      for (std::size_t row = 0; row < blob.row_count; ++row) row_orders_ |= 1u << (blob.order(row) & 3u);
      group_rows(blob);
      for (std::size_t joint = 0; joint < blob.joint_count; ++joint) {
        const std::int32_t sigma = load(blob.layout.sigma, joint).v[0].raw();
        if (sigma <= 0) return StatusCode::invalid_argument;  // parse_blob: σ > 0
        sigma_sq_[joint] = static_cast<std::uint64_t>(static_cast<std::int64_t>(sigma) * sigma);
        // G ≤ 1 needs E₀ ≤ the exponent of σ²; for σ ≥ 1 the unit scale (E₀ = F) is
        // that, and it makes finish()'s shifts constants.
        const int e0 = fixed_evaluation::normalize(sigma_sq_[joint]).e;
        sigma_exponent_[joint] = e0 < Scalar::kFractionBits ? e0 : Scalar::kFractionBits;
      }
    }
    ready_ = true;
    Setpoints<Scalar> state;
    evaluate(seconds_from_ns<Scalar>(0), state);
    start_q_ = state.q;
    evaluate(seconds_from_ns<Scalar>(static_cast<std::int64_t>(blob.duration_ns)), state);
    end_q_ = state.q;
    return Status::Ok();
  }

  bool ready() const { return ready_; }
  std::uint16_t joint_count() const { return view_.joint_count; }
  std::int64_t period_ns() const { return period_ns_; }
  std::int64_t duration_ns() const { return static_cast<std::int64_t>(view_.duration_ns); }
  const BlobView& view() const { return view_; }

  // The time of a tick, exact: tick × period in nanoseconds.
  std::int64_t time_ns(std::uint32_t tick) const { return static_cast<std::int64_t>(tick) * period_ns_; }

  void sample(std::uint32_t tick, Setpoints<Scalar>& out) const { sample_at_ns(time_ns(tick), out); }

  // Any time in nanoseconds (the host's verifier uses it; the control loop uses sample).
  void sample_at_ns(std::int64_t t_ns, Setpoints<Scalar>& out) const {
    if (!ready_) {
      out = Setpoints<Scalar>{};
      return;
    }
    if (t_ns < 0 || t_ns > duration_ns()) {
      hold(t_ns < 0 ? start_q_ : end_q_, out);
      return;
    }
    evaluate(seconds_from_ns<Scalar>(t_ns), out);
  }

 private:
  // 32-bit fixed point: rows of one centre (group_rows).
  struct RowGroup {
    std::uint8_t row[4];  // the group's row of order o, if bit o of orders is set
    std::uint8_t orders;
    std::uint8_t highest;
  };
  static_assert(kMaxTermsPerJoint <= 255);

  MQRBF_ALWAYS_INLINE Lane load(std::size_t offset, std::size_t index) const {
    Lane lane;
    std::memcpy(lane.v, view_.data + offset + index * sizeof(Scalar), sizeof lane.v);
    return lane;
  }

  // 32-bit fixed point: rows whose centres are the same in every joint, at most one of
  // each order, form a group that evaluates the kernel once (accumulate_power_group).
  void group_rows(const BlobView& blob) {
    group_count_ = 0;
    for (std::size_t row = 0; row < blob.row_count; ++row) {
      const auto order = static_cast<unsigned>(blob.order(row) & 3u);
      std::size_t index = 0;
      for (; index < group_count_; ++index) {
        RowGroup& group = row_groups_[index];
        if (((unsigned{group.orders} >> order) & 1u) != 0) continue;
        bool same = true;
        for (std::size_t joint = 0; joint < blob.joint_count && same; ++joint) {
          same = load_raw(blob.layout.centers, group.row[group.highest] * blob.lane_stride + joint) ==
                 load_raw(blob.layout.centers, row * blob.lane_stride + joint);
        }
        if (same) break;
      }
      if (index == group_count_) row_groups_[group_count_++] = RowGroup{{}, 0, static_cast<std::uint8_t>(order)};
      RowGroup& group = row_groups_[index];
      group.row[order] = static_cast<std::uint8_t>(row);
      group.orders = static_cast<std::uint8_t>(group.orders | (1u << order));
      if (order > group.highest) group.highest = static_cast<std::uint8_t>(order);
    }
  }

  static void hold(const std::array<Scalar, kMaxJoints>& q, Setpoints<Scalar>& out) {
    out.q = q;
    out.v = {};
    out.a = {};
    out.j = {};
  }

  void evaluate(Scalar t, Setpoints<Scalar>& out) const {
    switch (view_.kernel) {
      case KernelType::multiquadric: evaluate_if_compiled_in<KernelType::multiquadric>(t, out); return;
      case KernelType::gaussian: evaluate_if_compiled_in<KernelType::gaussian>(t, out); return;
      case KernelType::inverse_multiquadric: evaluate_if_compiled_in<KernelType::inverse_multiquadric>(t, out); return;
      case KernelType::inverse_quadric: evaluate_if_compiled_in<KernelType::inverse_quadric>(t, out); return;
    }
  }

  // A kernel left out of the build costs no code; init() keeps its blobs from here,
  // and zeros are written should one arrive anyway, never another kernel's values.
  template <KernelType K>
  MQRBF_ALWAYS_INLINE void evaluate_if_compiled_in(Scalar t, Setpoints<Scalar>& out) const {
    if constexpr (!kernel_compiled_in(K)) {
      out = Setpoints<Scalar>{};
    } else if constexpr (kRawFixed && K != KernelType::gaussian) {
      evaluate_raw_fixed<K>(t, out);
    } else {
      evaluate_with<K>(t, out);
    }
  }

  // One row's contribution to q … q''' of one group of four joints; the order is a
  // compile-time constant in each case, so accumulate_term folds to straight-line code.
  template <KernelType K>
  MQRBF_ALWAYS_INLINE static void accumulate_row(std::uint8_t order, const KernelShape<Lane>& shape, const Lane& r, const Lane& w,
                             Lane* acc) {
    switch (order) {
      case 0: accumulate_term<K>(shape, r, w, 0, 4, acc); return;
      case 1: accumulate_term<K>(shape, r, w, 1, 4, acc); return;
      case 2: accumulate_term<K>(shape, r, w, 2, 4, acc); return;
      default: accumulate_term<K>(shape, r, w, 3, 4, acc); return;  // parse_blob: order ≤ 3
    }
  }

  MQRBF_ALWAYS_INLINE std::int32_t load_raw(std::size_t offset, std::size_t index) const {
    std::int32_t raw = 0;
    std::memcpy(&raw, view_.data + offset + index * sizeof raw, sizeof raw);
    return raw;
  }

  // The weights and the centre of a group's rows in one joint; Highest is its highest order.
  template <KernelType K, int Highest>
  MQRBF_ALWAYS_INLINE void accumulate_group(std::int32_t time, const RowGroup& group, std::size_t joint, std::uint64_t sigma_sq,
                                            int e0, fixed_evaluation::Sums& sums) const {
    const std::size_t stride = view_.lane_stride;
    std::int32_t w[4]{};
#pragma GCC unroll 4
    for (int order = 0; order <= Highest; ++order) {
      if (((unsigned{group.orders} >> order) & 1u) != 0) {
        w[order] = load_raw(view_.layout.weights, group.row[order] * stride + joint);
      }
    }
    const std::int32_t c = load_raw(view_.layout.centers, group.row[Highest] * stride + joint);
    fixed_evaluation::accumulate_power_group<K, Highest, Scalar::kFractionBits>(time, c, w, group.orders, sigma_sq, e0, sums);
  }

  // Joint by joint: a scalar target has no lanes to fill, so the padding joints of the
  // last group cost nothing.
  template <KernelType K>
  void evaluate_raw_fixed(Scalar t, Setpoints<Scalar>& out) const {
    constexpr int F = Scalar::kFractionBits;
    const std::int32_t time = t.raw();
    for (std::size_t joint = 0; joint < view_.joint_count; ++joint) {
      fixed_evaluation::Sums sums;
      const std::uint64_t sigma_sq = sigma_sq_[joint];
      const int e0 = sigma_exponent_[joint];
      for (std::size_t index = 0; index < group_count_; ++index) {
        const RowGroup& group = row_groups_[index];
        switch (group.highest) {
          case 0: accumulate_group<K, 0>(time, group, joint, sigma_sq, e0, sums); break;
          case 1: accumulate_group<K, 1>(time, group, joint, sigma_sq, e0, sums); break;
          case 2: accumulate_group<K, 2>(time, group, joint, sigma_sq, e0, sums); break;
          default: accumulate_group<K, 3>(time, group, joint, sigma_sq, e0, sums); break;
        }
      }
      std::int32_t raw[4];
      fixed_evaluation::finish<K, F>(sums, e0, row_orders_, raw);
      out.q[joint] = Scalar::from_raw(raw[0]);
      out.v[joint] = Scalar::from_raw(raw[1]);
      out.a[joint] = Scalar::from_raw(raw[2]);
      out.j[joint] = Scalar::from_raw(raw[3]);
    }
    for (std::size_t joint = view_.joint_count; joint < kMaxJoints; ++joint) {
      out.q[joint] = out.v[joint] = out.a[joint] = out.j[joint] = Scalar(0);
    }
  }

  template <KernelType K>
  void evaluate_with(Scalar t, Setpoints<Scalar>& out) const {
    const Lane time = Lane::broadcast(t);
    const std::size_t stride = view_.lane_stride;
    for (std::size_t g = 0; g < groups_; ++g) {
      Lane acc[4]{};
      const std::size_t lane = g * kBlobLaneGroup;
      for (std::size_t row = 0; row < view_.row_count; ++row) {
        const Lane r = time - load(view_.layout.centers, row * stride + lane);
        const Lane w = load(view_.layout.weights, row * stride + lane);
        accumulate_row<K>(view_.order(row), shapes_[g], r, w, acc);
      }
      for (int i = 0; i < kLanes; ++i) {
        const std::size_t joint = lane + static_cast<std::size_t>(i);
        const bool real = joint < view_.joint_count;
        out.q[joint] = real ? acc[0].v[i] : Scalar(0);
        out.v[joint] = real ? acc[1].v[i] : Scalar(0);
        out.a[joint] = real ? acc[2].v[i] : Scalar(0);
        out.j[joint] = real ? acc[3].v[i] : Scalar(0);
      }
    }
    for (std::size_t joint = groups_ * kBlobLaneGroup; joint < kMaxJoints; ++joint) {
      out.q[joint] = out.v[joint] = out.a[joint] = out.j[joint] = Scalar(0);
    }
  }

  BlobView view_{};
  std::int64_t period_ns_ = 0;
  std::size_t groups_ = 0;
  KernelShape<Lane> shapes_[kMaxGroups]{};
  // 32-bit fixed point: σ² of each joint's raw σ, exact, and its exponent E₀ (σ² = M · 4^E₀).
  std::uint64_t sigma_sq_[kMaxJoints]{};
  int sigma_exponent_[kMaxJoints]{};
  unsigned row_orders_ = 0;  // bit o: the blob has rows of order o
  RowGroup row_groups_[kMaxTermsPerJoint]{};
  std::size_t group_count_ = 0;
  std::array<Scalar, kMaxJoints> start_q_{};
  std::array<Scalar, kMaxJoints> end_q_{};
  bool ready_ = false;
};

}  // namespace mqrbf
