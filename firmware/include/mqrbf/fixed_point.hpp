#pragma once
// Fixed-point numbers for the controller: Q-format on int32 (64-bit intermediates) and
// on int64 (128-bit intermediates, done with 32-bit pieces where the compiler has no
// 128-bit integer, as on a Cortex-M4), with the square root, reciprocal square root,
// reciprocal and exponential the kernels need. Pure integer arithmetic: no FPU, no
// tables beyond the 24-word seed of the reciprocal square root and exp's 31 Taylor
// coefficients, no heap, no data-dependent loops (every iteration count is a
// compile-time constant).
//
//   Fixed<std::int32_t, F>  (alias Q32<F>): value = raw · 2^−F, I = 31 − F integer bits
//   Fixed<std::int64_t, F>  (alias Q64<F>): value = raw · 2^−F, I = 63 − F integer bits
//
// Written "q<I>.<F>" (sign bit not counted): q16.15 is Q32<15>, q31.32 is Q64<32>.
//
// Rounding and overflow, for every operation:
//   - results are rounded to nearest, never truncated (ties: × rounds up, toward +∞;
//     ÷ and the rest round away from zero);
//   - a result beyond the range SATURATES to ±max() (raw ±(2^(W−1) − 1)); the most
//     negative raw value −2^(W−1) is never produced, so negation never overflows;
//   - x / 0 gives +max() for x ≥ 0 and −max() otherwise; rsqrt(x ≤ 0) gives max();
//     sqrt(x ≤ 0) gives 0; exp saturates to max() or underflows to 0.
// Accuracy: +, −, ×, ÷ and reciprocal are the exact result correctly rounded (½ ulp,
// ulp = 2^−F). sqrt and rsqrt add the Newton iteration's relative error, below
// 2^−(W−3) (it shows only where the result fills the whole word); exp is within an ulp.
// There is no undefined behaviour: no signed overflow, no shift by the width or more.
// Saturation is silent, like a float's overflow to infinity; the host's `mqrbf verify`
// (which evaluates with this very type) is what tells whether a trajectory fits a format.

#include <bit>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "mqrbf/scalar_math.hpp"

namespace mqrbf {

namespace fixed_detail {

struct U128 {
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
};

// Where the compiler has 128-bit integers (x86-64, AArch64) they are used; elsewhere
// (a Cortex-M4) 64-bit pieces. MQRBF_FIXED_NO_INT128 forces the latter, so that the
// host's tests run the target's code path too (tests/firmware).
#if defined(__SIZEOF_INT128__) && !defined(MQRBF_FIXED_NO_INT128)
#define MQRBF_FIXED_HAS_INT128 1
__extension__ typedef unsigned __int128 native_u128;
#else
#define MQRBF_FIXED_HAS_INT128 0
#endif

// a · b, exact.
constexpr U128 mul_wide(std::uint64_t a, std::uint64_t b) {
#if MQRBF_FIXED_HAS_INT128
  const native_u128 p = static_cast<native_u128>(a) * b;
  return {static_cast<std::uint64_t>(p >> 64), static_cast<std::uint64_t>(p)};
#else
  const std::uint64_t a_lo = a & 0xFFFFFFFFu;
  const std::uint64_t a_hi = a >> 32;
  const std::uint64_t b_lo = b & 0xFFFFFFFFu;
  const std::uint64_t b_hi = b >> 32;
  const std::uint64_t ll = a_lo * b_lo;
  const std::uint64_t lh = a_lo * b_hi;
  const std::uint64_t hl = a_hi * b_lo;
  const std::uint64_t hh = a_hi * b_hi;
  const std::uint64_t mid = (ll >> 32) + (lh & 0xFFFFFFFFu) + (hl & 0xFFFFFFFFu);
  return {hh + (lh >> 32) + (hl >> 32) + (mid >> 32), (mid << 32) | (ll & 0xFFFFFFFFu)};
#endif
}

// v >> s rounded to nearest (ties up), 0 ≤ s ≤ 127; overflow is set if the result
// does not fit in 64 bits. v must be below 2^127 (every caller's is below 2^126).
constexpr std::uint64_t shift_right_round(U128 v, int s, bool& overflow) {
  if (s == 0) {
    overflow = v.hi != 0;
    return v.lo;
  }
  // Add 2^(s−1).
  if (s - 1 < 64) {
    const std::uint64_t add = std::uint64_t{1} << (s - 1);
    const std::uint64_t lo = v.lo + add;
    v.hi += lo < v.lo ? 1u : 0u;
    v.lo = lo;
  } else {
    v.hi += std::uint64_t{1} << (s - 1 - 64);
  }
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
  if (s < 64) {
    lo = (v.lo >> s) | (v.hi << (64 - s));
    hi = v.hi >> s;
  } else {
    lo = v.hi >> (s - 64);
  }
  overflow = hi != 0;
  return lo;
}

// (a · b) >> s, rounded; a · b must fit in 2·W bits and the result in 64 bits.
// The 32-bit variant needs a single 32×32→64 multiply (one UMULL on a Cortex-M4).
template <int W>
constexpr std::uint64_t mul_shift(std::uint64_t a, std::uint64_t b, int s) {
  if constexpr (W == 32) {
    const std::uint64_t p = a * b;
    return s == 0 ? p : (p + (std::uint64_t{1} << (s - 1))) >> s;
  } else {
    bool overflow = false;
    return shift_right_round(mul_wide(a, b), s, overflow);
  }
}

// num / den rounded to nearest, for a 128-bit num and a 64-bit den > 0; overflow set
// when the quotient does not fit in 64 bits.
constexpr std::uint64_t divide_round(U128 num, std::uint64_t den, bool& overflow) {
  // num + den/2, then floor division.
  const std::uint64_t half = den >> 1;
  const std::uint64_t lo = num.lo + half;
  num.hi += lo < num.lo ? 1u : 0u;
  num.lo = lo;
  if (num.hi >= den) {
    overflow = true;
    return 0;
  }
  overflow = false;
#if MQRBF_FIXED_HAS_INT128
  const native_u128 n = (static_cast<native_u128>(num.hi) << 64) | num.lo;
  return static_cast<std::uint64_t>(n / den);
#else
  // Restoring division, one quotient bit per step: 64 steps, always.
  std::uint64_t rem = num.hi;
  std::uint64_t quotient = 0;
  for (int bit = 63; bit >= 0; --bit) {
    const bool carry = (rem >> 63) != 0;
    rem = (rem << 1) | ((num.lo >> bit) & 1u);
    quotient <<= 1;
    if (carry || rem >= den) {
      rem -= den;
      quotient |= 1u;
    }
  }
  return quotient;
#endif
}

// The Newton iteration's first guess: on each of the twelve quarter-intervals
// [(i + 4)/4, (i + 5)/4) of [1, 4), the line c0 − c1·(m − (i + 4)/4) closest to 1/√m in
// relative error (equioscillating: below 2^−8.7). c0 has 31 fraction bits, c1 32.
// A line rather than a constant (≥ 4 bits) saves a Newton step in every format.
struct RsqrtSeed {
  std::uint32_t c0;
  std::uint32_t c1;
};
inline constexpr RsqrtSeed kRsqrtSeed[12] = {
    {2142477380u, 1809498841u}, {1917777285u, 1336753223u}, {1751461120u, 1039385689u}, {1621988829u, 838057665u},
    {1517513118u, 694304237u},  {1430911002u, 587437067u},  {1357609705u, 505437124u},  {1294521873u, 440892322u},
    {1239477968u, 389008446u},  {1190902980u, 346561231u},  {1147622202u, 311310581u},  {1108739291u, 281656709u}};

// (a · b) >> s rounded, for a 32×32 → 64 product whose result fits in 32 bits: one UMULL
// (with its rounding constant folded in) on a Cortex-M4, where a 64-bit operand
// would cost three multiplies.
constexpr std::uint32_t mul_shift32(std::uint32_t a, std::uint32_t b, int s) {
  return static_cast<std::uint32_t>((static_cast<std::uint64_t>(a) * b + (std::uint64_t{1} << (s - 1))) >> s);
}

// One Newton step y ← y·(3 − m·y²)/2 for 1/√m: m in [2^(W−2), 2^W) (W−2 fraction
// bits), y with W−1 fraction bits. From any y > 0 the result is at most 1/√m (up to
// its rounding): the iterates approach from below and the relative error e becomes
// about 1.5·e².
template <int W>
constexpr std::uint64_t rsqrt_newton_step(std::uint64_t m, std::uint64_t y) {
  if constexpr (W == 32) {
    const auto m32 = static_cast<std::uint32_t>(m);
    const auto y32 = static_cast<std::uint32_t>(y);
    const std::uint32_t y2 = mul_shift32(y32, y32, 31);  // y², 31 fraction bits
    const std::uint32_t my2 = mul_shift32(m32, y2, 31);  // m·y², 30 fraction bits
    constexpr std::uint32_t three = std::uint32_t{3} << 30;
    const std::uint32_t t = my2 < three ? three - my2 : 0;
    return mul_shift32(y32, t, 31);  // y·t/2, 31 fraction bits
  } else {
    const std::uint64_t y2 = mul_shift<W>(y, y, W - 1);
    const std::uint64_t my2 = mul_shift<W>(m, y2, W - 1);
    const std::uint64_t three = std::uint64_t{3} << (W - 2);
    const std::uint64_t t = my2 < three ? three - my2 : 0;
    return mul_shift<W>(y, t, W - 1);
  }
}

// For m in [2^(W−2), 2^W) (a value in [1, 4) with W−2 fraction bits), returns
// 1/√m with W−1 fraction bits. The linear seed (8.7 bits), then two Newton steps in
// 32-bit arithmetic (32 bits, less their rounding: 30); for W = 64 two more steps in
// 64-bit arithmetic from there (the first sees m cut to 32 bits: 2^−58, then 2^−62).
// Relative error below 2^−(W−3) either way. Against Newton from a constant guess (three
// and four steps): seven 32×32 multiplies instead of nine on 64-bit operands for
// W = 32; for W = 64 six 64×64 → 128 products instead of twelve.
template <int W>
constexpr std::uint64_t rsqrt_normalized(std::uint64_t m) {
  const auto m32 = static_cast<std::uint32_t>(m >> (W - 32));  // 30 fraction bits
  const RsqrtSeed seed = kRsqrtSeed[(m32 >> 28) - 4];
  const std::uint32_t dm = m32 & ((std::uint32_t{1} << 28) - 1u);  // m − (i + 4)/4, < 2^28
  std::uint64_t y = seed.c0 - mul_shift32(seed.c1, dm, 31);      // 31 fraction bits
  y = rsqrt_newton_step<32>(m32, y);
  y = rsqrt_newton_step<32>(m32, y);
  if constexpr (W == 64) {
    y <<= 32;
    y = rsqrt_newton_step<64>(m, y);
    y = rsqrt_newton_step<64>(m, y);
  }
  return y;
}

// The evaluator's 1/√m (fixed_evaluation, evaluator.hpp): m in [2^30, 2^32) (30
// fraction bits), 1/√m with 31 fraction bits from one Newton step instead of two. Its
// seed, on each of the 48 sixteenth-intervals [(i + 16)/16, (i + 17)/16) of [1, 4), is
// the parabola c0 − c1·d + c2·d² (d = m − (i + 16)/16) through 1/√m at the interval's
// three Chebyshev nodes: relative error below 2^−18.7, so that the step's own error
// (1.5·e² < 2^−36) is far below its rounding. Measured over every 101st m: within
// 1.25 units of 2^−31 of 1/√m, as rsqrt_normalized<32> (1.42), but on other m; the Fixed
// functions keep rsqrt_normalized, whose results their ulp bounds were measured on.
// c0 has 31 fraction bits, c1 and c2 32.
struct RsqrtQuadraticSeed {
  std::uint32_t c0;
  std::uint32_t c1;
  std::uint32_t c2;
};
inline constexpr RsqrtQuadraticSeed kRsqrtQuadraticSeed[48] = {
    {2147478923u, 2144753734u, 1492105010u}, {2083361316u, 1958596426u, 1287923003u}, {2024663844u, 1797881074u, 1120818514u},
    {1970663527u, 1657994325u, 982563763u}, {1920765569u, 1535344945u, 867057202u}, {1874475545u, 1427100129u, 769703409u},
    {1831378625u, 1330998576u, 686992660u}, {1791123819u, 1245215661u, 616210315u}, {1753411883u, 1168264638u, 555232409u},
    {1717985899u, 1098923215u, 502379558u}, {1684623883u, 1036178259u, 456311026u}, {1653132901u, 979183667u, 415946883u},
    {1623344361u, 927227903u, 380410105u}, {1595110198u, 879708743u, 348983008u}, {1568299771u, 836113425u, 321074135u},
    {1542797312u, 796002935u, 296192833u}, {1518499815u, 758999440u, 273929561u}, {1495315288u, 724776189u, 253940506u},
    {1473161277u, 693049312u, 235935470u}, {1451963635u, 663571147u, 219668265u}, {1431655476u, 636124742u, 204929035u},
    {1412176285u, 610519334u, 191538085u}, {1393471157u, 586586581u, 179340891u}, {1375490149u, 564177429u, 168204033u},
    {1358187713u, 543159473u, 158011876u}, {1341522215u, 523414743u, 148663831u}, {1325455514u, 504837823u, 140072098u},
    {1309952588u, 487334262u, 132159785u}, {1294981220u, 470819204u, 124859343u}, {1280511711u, 455216228u, 118111253u},
    {1266516636u, 440456345u, 111862923u}, {1252970622u, 426477132u, 106067756u}, {1239850156u, 413221985u, 100684353u},
    {1227133414u, 400639469u, 95675848u}, {1214800108u, 388682753u, 91009331u}, {1202831347u, 377309115u, 86655354u},
    {1191209520u, 366479513u, 82587510u}, {1179918184u, 356158202u, 78782068u}, {1168941967u, 346312398u, 75217660u},
    {1158266478u, 336911991u, 71875008u}, {1147878231u, 327929275u, 68736682u}, {1137764573u, 319338723u, 65786902u},
    {1127913615u, 311116778u, 63011348u}, {1118314178u, 303241672u, 60397011u}, {1108955738u, 295693263u, 57932047u},
    {1099828378u, 288452886u, 55605659u}, {1090922740u, 281503229u, 53407991u}, {1082229992u, 274828207u, 51330028u}};
constexpr std::uint32_t rsqrt_one_step(std::uint32_t m) {
  const RsqrtQuadraticSeed seed = kRsqrtQuadraticSeed[(m >> 26) - 16];
  const std::uint32_t dm = m & ((std::uint32_t{1} << 26) - 1u);          // m − (i + 16)/16, < 2^26
  const std::uint32_t slope = seed.c1 - mul_shift32(seed.c2, dm, 30);  // c1 − c2·d > 0, 32 fraction bits
  const std::uint32_t y = seed.c0 - mul_shift32(slope, dm, 31);        // 31 fraction bits
  return static_cast<std::uint32_t>(rsqrt_newton_step<32>(m, y));
}

inline constexpr std::uint64_t kLog2eQ61 = 0x2e2a8eca5705fc2fu;  // log2(e) · 2^61
inline constexpr std::uint64_t kLn2Q64 = 0xb17217f7d1cf79acu;    // ln(2) · 2^64

// 1/k! for k = 0 … N − 1, rounded, with Q fraction bits: exp's Taylor coefficients,
// computed by the compiler so that the polynomial needs no division at run time.
template <typename U, int Q, int N>
struct InverseFactorials {
  static_assert(Q < 64);
  static constexpr int kCount = N;
  U c[static_cast<std::size_t>(N)]{};
  constexpr InverseFactorials() {
    std::uint64_t factorial = 1;
    for (int k = 0; k < N; ++k) {
      if (k > 0) factorial *= static_cast<std::uint64_t>(k);
      bool overflow = false;
      c[k] = static_cast<U>(divide_round({0, std::uint64_t{1} << Q}, factorial, overflow));
    }
  }
};
// 11 terms for int32: ln2^11 / 11! < 2^−32; 20 for int64: ln2^20 / 20! < 2^−71.
inline constexpr InverseFactorials<std::uint32_t, 31, 11> kInverseFactorialQ31{};
inline constexpr InverseFactorials<std::uint64_t, 62, 20> kInverseFactorialQ62{};

}  // namespace fixed_detail

template <typename Storage, int F>
class Fixed {
  static_assert(std::is_same_v<Storage, std::int32_t> || std::is_same_v<Storage, std::int64_t>,
                "Fixed stores int32 or int64");

 public:
  using storage_type = Storage;
  using unsigned_type = std::make_unsigned_t<Storage>;
  static constexpr int kBits = std::numeric_limits<Storage>::digits + 1;  // W
  static constexpr int kFractionBits = F;
  static constexpr int kIntegerBits = kBits - 1 - F;
  static_assert(F >= 1 && F <= kBits - 2, "between 1 and W − 2 fraction bits");
  static constexpr Storage kMaxRaw = std::numeric_limits<Storage>::max();

  constexpr Fixed() = default;
  // Exact for integers in range; saturates beyond. Explicit, as the kernels write Scalar(3).
  constexpr explicit Fixed(int value) : raw_(from_magnitude(value < 0, magnitude_of(static_cast<Storage>(value)), F).raw_) {}

  static constexpr Fixed from_raw(Storage raw) {
    Fixed f;
    f.raw_ = raw;
    return f;
  }
  // Round to nearest; saturates; NaN gives 0. For the host and for tests (uses double).
  static constexpr Fixed from_double(double x) {
    if (!(x == x)) return Fixed();
    const double scaled = x * kScale;
    if (scaled >= static_cast<double>(kMaxRaw)) return max();
    if (scaled <= -static_cast<double>(kMaxRaw)) return lowest();
    const double rounded = scaled < 0 ? -static_cast<double>(static_cast<Storage>(-scaled + 0.5))
                                      : static_cast<double>(static_cast<Storage>(scaled + 0.5));
    return from_raw(static_cast<Storage>(rounded));
  }
  constexpr double to_double() const { return static_cast<double>(raw_) / kScale; }
  constexpr Storage raw() const { return raw_; }

  static constexpr Fixed max() { return from_raw(kMaxRaw); }
  static constexpr Fixed lowest() { return from_raw(-kMaxRaw); }
  static constexpr Fixed epsilon() { return from_raw(1); }
  static constexpr Fixed one() { return from_raw(Storage{1} << F); }

  friend constexpr Fixed operator+(Fixed a, Fixed b) {
    Storage sum = 0;
    if (__builtin_add_overflow(a.raw_, b.raw_, &sum) || sum == std::numeric_limits<Storage>::min()) {
      return a.raw_ < 0 ? lowest() : max();
    }
    return from_raw(sum);
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) {
    Storage difference = 0;
    if (__builtin_sub_overflow(a.raw_, b.raw_, &difference) ||
        difference == std::numeric_limits<Storage>::min()) {
      return a.raw_ < 0 ? lowest() : max();
    }
    return from_raw(difference);
  }
  friend constexpr Fixed operator-(Fixed a) {
    return a.raw_ == std::numeric_limits<Storage>::min() ? max() : from_raw(static_cast<Storage>(-a.raw_));
  }
  // The product in a wider integer, + half an ulp, arithmetic shift (ties round up),
  // then a clamp: no branch on the signs, one multiply instruction on the target
  // (SMLAL for int32, the rounding constant its accumulator; for int64 where the
  // compiler has 128-bit integers).
  friend constexpr Fixed operator*(Fixed a, Fixed b) {
    if constexpr (kBits == 32) {
      // The shifted product fits in 32 bits iff the bits above its sign bit, the top
      // 33 − F bits of p, all equal that sign bit: one compare of two 32-bit words
      // instead of a 64-bit clamp at both ends (10 instructions instead of 14 on a
      // Cortex-M4, where these products are most of the kernel). −2^31 joins the
      // overflows, so the clamp is to ±max() as before.
      const std::int64_t p = static_cast<std::int64_t>(a.raw_) * b.raw_ + (std::int64_t{1} << (F - 1));
      const auto hi = static_cast<std::int32_t>(p >> 32);
      const auto r = static_cast<std::int32_t>((static_cast<std::uint32_t>(p) >> F) | (static_cast<std::uint32_t>(hi) << (32 - F)));
      if ((hi >> (F - 1)) != (r >> 31) || r == std::numeric_limits<std::int32_t>::min()) [[unlikely]] {
        return hi < 0 ? lowest() : max();
      }
      return from_raw(r);
    } else {
#if MQRBF_FIXED_HAS_INT128
      __extension__ typedef __int128 wide;
      const wide p = (static_cast<wide>(a.raw_) * b.raw_ + (wide{1} << (F - 1))) >> F;
      return from_raw(static_cast<Storage>(p > kMaxRaw ? kMaxRaw : p < -kMaxRaw ? -kMaxRaw : p));
#else
      // The same from 32-bit pieces: the unsigned 64×64 → 128 product of the two's
      // complement words, less b·2^64 if a < 0 and a·2^64 if b < 0, is the signed
      // product; then + half an ulp, the shift, and the Q32 case's fit test on the
      // top word. No branch on the signs (four UMULLs and the carries on a Cortex-M4).
      const auto ua = static_cast<std::uint64_t>(a.raw_);
      const auto ub = static_cast<std::uint64_t>(b.raw_);
      fixed_detail::U128 p = fixed_detail::mul_wide(ua, ub);
      p.hi -= (a.raw_ < 0 ? ub : 0u) + (b.raw_ < 0 ? ua : 0u);
      const std::uint64_t lo = p.lo + (std::uint64_t{1} << (F - 1));
      p.hi += lo < p.lo ? 1u : 0u;
      const auto hi = static_cast<std::int64_t>(p.hi);
      const auto r = static_cast<std::int64_t>((lo >> F) | (p.hi << (64 - F)));
      if ((hi >> (F - 1)) != (r >> 63) || r == std::numeric_limits<std::int64_t>::min()) [[unlikely]] {
        return hi < 0 ? lowest() : max();
      }
      return from_raw(r);
#endif
    }
  }
  friend constexpr Fixed operator/(Fixed a, Fixed b) {
    const bool negative = (a.raw_ < 0) != (b.raw_ < 0);
    if (b.raw_ == 0) return a.raw_ < 0 ? lowest() : max();
    const std::uint64_t num = magnitude_of(a.raw_);
    const std::uint64_t den = magnitude_of(b.raw_);
    std::uint64_t magnitude = 0;
    if constexpr (kBits == 32) {
      magnitude = ((num << F) + (den >> 1)) / den;  // |a| < 2^31, F ≤ 30: below 2^62
    } else {
      const fixed_detail::U128 shifted{num >> (64 - F), num << F};
      bool overflow = false;
      magnitude = fixed_detail::divide_round(shifted, den, overflow);
      if (overflow) return negative ? lowest() : max();
    }
    return from_magnitude(negative, magnitude, 0);
  }
  constexpr Fixed& operator+=(Fixed b) { return *this = *this + b; }
  constexpr Fixed& operator-=(Fixed b) { return *this = *this - b; }
  constexpr Fixed& operator*=(Fixed b) { return *this = *this * b; }

  friend constexpr bool operator==(Fixed a, Fixed b) { return a.raw_ == b.raw_; }
  friend constexpr auto operator<=>(Fixed a, Fixed b) { return a.raw_ <=> b.raw_; }

  // |raw| as an unsigned number (2^(W−1) for the most negative raw: no overflow).
  static constexpr std::uint64_t magnitude_of(Storage raw) {
    return raw < 0 ? static_cast<std::uint64_t>(-(static_cast<std::int64_t>(raw) + 1)) + 1u
                   : static_cast<std::uint64_t>(raw);
  }
  // ±(v · 2^k) rounded and saturated, for any v < 2^64 and any k.
  static constexpr Fixed from_magnitude(bool negative, std::uint64_t v, int k) {
    constexpr auto limit = static_cast<std::uint64_t>(kMaxRaw);
    std::uint64_t r = 0;
    if (k >= 0) {
      if (v != 0 && (k >= 63 || v > (limit >> k))) return negative ? lowest() : max();
      r = v << k;
    } else {
      const int s = -k;
      r = s >= 65 ? 0 : s == 64 ? (v >> 63) : (v >> s) + ((v >> (s - 1)) & 1u);
      if (r > limit) return negative ? lowest() : max();
    }
    const auto raw = static_cast<Storage>(r);
    return from_raw(negative ? static_cast<Storage>(-raw) : raw);
  }

 private:
  static constexpr double kScale = static_cast<double>(std::uint64_t{1} << F);
  Storage raw_ = 0;
};

template <int F>
using Q32 = Fixed<std::int32_t, F>;
template <int F>
using Q64 = Fixed<std::int64_t, F>;

template <typename T>
inline constexpr bool is_fixed_point_v = false;
template <typename S, int F>
inline constexpr bool is_fixed_point_v<Fixed<S, F>> = true;

namespace fixed_detail {

// x = m · 2^E with m in [2^(W−2), 2^W) read with W−2 fraction bits ([1, 4)), E even.
template <typename S, int F>
struct Normalized {
  std::uint64_t m;
  int half_exponent;  // E / 2
};

template <typename S, int F>
constexpr Normalized<S, F> normalize(Fixed<S, F> x) {
  constexpr int W = Fixed<S, F>::kBits;
  const auto raw = static_cast<std::uint64_t>(x.raw());  // > 0
  const auto n = static_cast<int>(std::bit_width(raw));  // 1 … W − 1
  int s = W - n;                                          // ≥ 1
  int e = W - 2 - s - F;
  if (e % 2 != 0) {
    --s;
    ++e;
  }
  return {raw << s, e / 2};
}

}  // namespace fixed_detail

// 1/√x; x ≤ 0 gives max().
template <typename S, int F>
constexpr Fixed<S, F> rsqrt(Fixed<S, F> x) {
  using T = Fixed<S, F>;
  if (x.raw() <= 0) return T::max();
  const auto [m, half_e] = fixed_detail::normalize(x);
  const std::uint64_t y = fixed_detail::rsqrt_normalized<T::kBits>(m);  // W−1 fraction bits
  return T::from_magnitude(false, y, F - (T::kBits - 1) - half_e);
}

// √x; x ≤ 0 gives 0.
template <typename S, int F>
constexpr Fixed<S, F> sqrt(Fixed<S, F> x) {
  using T = Fixed<S, F>;
  if (x.raw() <= 0) return T();
  constexpr int W = T::kBits;
  const auto [m, half_e] = fixed_detail::normalize(x);
  const std::uint64_t y = fixed_detail::rsqrt_normalized<W>(m);
  const std::uint64_t root = fixed_detail::mul_shift<W>(m, y, W - 1);  // √m, W−2 fraction bits
  return T::from_magnitude(false, root, F - (W - 2) + half_e);
}

// {sqrt(x), rsqrt(x)}, the very same values, from one normalisation and one Newton
// iteration: the multiquadric kernel needs both, and the iteration is most of the cost.
template <typename S, int F>
MQRBF_ALWAYS_INLINE constexpr RootPair<Fixed<S, F>> sqrt_and_rsqrt(Fixed<S, F> x) {
  using T = Fixed<S, F>;
  if (x.raw() <= 0) return {T(), T::max()};
  constexpr int W = T::kBits;
  const auto [m, half_e] = fixed_detail::normalize(x);
  const std::uint64_t y = fixed_detail::rsqrt_normalized<W>(m);
  const std::uint64_t root = fixed_detail::mul_shift<W>(m, y, W - 1);
  return {T::from_magnitude(false, root, F - (W - 2) + half_e), T::from_magnitude(false, y, F - (W - 1) - half_e)};
}

// 1/x, correctly rounded (it is 1 / x); x = 0 gives max().
template <typename S, int F>
constexpr Fixed<S, F> reciprocal(Fixed<S, F> x) {
  return Fixed<S, F>::one() / x;
}

// 1/x for the kernels' inner loop: the square of the Newton reciprocal square root,
// multiplies only, where reciprocal() divides (a library call of hundreds of cycles on a
// Cortex-M). Relative error below 2^−(W−4) before the final rounding; x ≤ 0 gives max().
template <typename S, int F>
constexpr Fixed<S, F> inverse(Fixed<S, F> x) {
  using T = Fixed<S, F>;
  if (x.raw() <= 0) return T::max();
  constexpr int W = T::kBits;
  const auto [m, half_e] = fixed_detail::normalize(x);
  const std::uint64_t y = fixed_detail::rsqrt_normalized<W>(m);      // W−1 fraction bits
  const std::uint64_t y2 = fixed_detail::mul_shift<W>(y, y, W - 1);  // 1/m, W−1 fraction bits
  return T::from_magnitude(false, y2, F - (W - 1) - 2 * half_e);
}

template <typename S, int F>
constexpr Fixed<S, F> abs(Fixed<S, F> x) {
  return x.raw() < 0 ? -x : x;
}

// e^x: x·log2(e) = n + f (f in [0, 1)), 2^f = e^(f·ln 2) by its Taylor polynomial in
// Horner form, then a shift by n. The coefficients 1/k! are compile-time constants, so
// the polynomial is multiplies and adds only (no division: on a Cortex-M a 64-bit one
// is a library call of hundreds of cycles). int32: 11 terms with 31 fraction bits in
// 32×32-bit products, relative error below 2^−30; int64: 20 terms with 62 fraction
// bits, a few units of 2^−60. Either way within an ulp after the final rounding.
template <typename S, int F>
constexpr Fixed<S, F> exp(Fixed<S, F> x) {
  using T = Fixed<S, F>;
  constexpr int kQ = 56;  // fraction bits of x·log2(e)
  const bool negative = x.raw() < 0;
  const std::uint64_t magnitude = T::magnitude_of(x.raw());
  if ((magnitude >> F) >= 64) {
    return negative ? T() : T::max();  // e^−64 < 2^−92: below any resolution; e^64 > any max
  }
  bool overflow = false;
  // |x|·log2(e) with kQ fraction bits: below 92.4 · 2^56 < 2^63.
  const auto y_magnitude =
      static_cast<std::int64_t>(fixed_detail::shift_right_round(fixed_detail::mul_wide(magnitude, fixed_detail::kLog2eQ61),
                                                                F + 61 - kQ, overflow));
  const std::int64_t y = negative ? -y_magnitude : y_magnitude;
  const std::int64_t n = y >> kQ;  // floor (arithmetic shift)
  const std::uint64_t f = (static_cast<std::uint64_t>(y) & ((std::uint64_t{1} << kQ) - 1u)) << (64 - kQ);  // 64 bits
  const std::uint64_t g = fixed_detail::mul_wide(f, fixed_detail::kLn2Q64).hi;  // f·ln 2 < ln 2, 64 fraction bits
  if constexpr (T::kBits == 32) {
    constexpr auto& c = fixed_detail::kInverseFactorialQ31.c;
    constexpr int kTerms = fixed_detail::kInverseFactorialQ31.kCount;
    const auto g32 = static_cast<std::uint32_t>((g >> 32) + ((g >> 31) & 1u));  // < 2^32: ln 2 · 2^32 + 1
    std::uint32_t sum = c[kTerms - 1];
    for (int k = kTerms - 1; k-- > 0;) {
      sum = c[k] + static_cast<std::uint32_t>((static_cast<std::uint64_t>(g32) * sum + (std::uint64_t{1} << 31)) >> 32);
    }
    return T::from_magnitude(false, sum, static_cast<int>(n) + F - 31);
  } else {
    constexpr auto& c = fixed_detail::kInverseFactorialQ62.c;
    constexpr int kTerms = fixed_detail::kInverseFactorialQ62.kCount;
    std::uint64_t sum = c[kTerms - 1];
    for (int k = kTerms - 1; k-- > 0;) {
      sum = c[k] + fixed_detail::shift_right_round(fixed_detail::mul_wide(g, sum), 64, overflow);
    }
    return T::from_magnitude(false, sum, static_cast<int>(n) + F - 62);
  }
}

template <typename S, int F>
constexpr double to_double(Fixed<S, F> x) {
  return x.to_double();
}

}  // namespace mqrbf
