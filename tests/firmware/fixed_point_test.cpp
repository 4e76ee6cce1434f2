// Fixed point against double: every operation is the exact result rounded to the
// format's resolution, and saturates at the range (fixed_point.hpp states the rules).
#include "mqrbf/fixed_point.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace mqrbf {
namespace {

static_assert(Q32<15>(2).raw() == 65536);
static_assert(Q32<15>::kIntegerBits == 16);
static_assert(Q64<32>::kIntegerBits == 31);
static_assert((Q32<15>(3) * Q32<15>(-2)).raw() == -6 * 32768);  // constexpr all the way
static_assert(rsqrt(Q32<16>(4)).raw() == 32768);

// The operations of one format, checked on random operands against the exact result
// of the operands as stored (so the only error is the final rounding).
template <typename Q>
void check_arithmetic(double range, std::uint32_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> value(-range, range);
  const double ulp = std::ldexp(1.0, -Q::kFractionBits);
  const double max = Q::max().to_double();
  for (int i = 0; i < 2000; ++i) {
    const Q a = Q::from_double(value(random));
    const Q b = Q::from_double(value(random));
    const double x = a.to_double();
    const double y = b.to_double();
    EXPECT_NEAR((a + b).to_double(), x + y, 0.0) << x << " + " << y;
    EXPECT_NEAR((a - b).to_double(), x - y, 0.0) << x << " - " << y;
    if (std::abs(x * y) < max) {
      EXPECT_NEAR((a * b).to_double(), x * y, 0.5 * ulp + std::abs(x * y) * 3e-16) << x << " * " << y;
    }
    if (y != 0.0 && std::abs(x / y) < max) {
      EXPECT_NEAR((a / b).to_double(), x / y, 0.5 * ulp + std::abs(x / y) * 3e-16) << x << " / " << y;
    }
  }
}

TEST(FixedPoint, ArithmeticIsExactlyRounded) {
  check_arithmetic<Q32<15>>(180.0, 1);
  check_arithmetic<Q32<21>>(30.0, 2);
  check_arithmetic<Q32<28>>(2.0, 3);
  check_arithmetic<Q64<32>>(3e4, 4);
  check_arithmetic<Q64<56>>(20.0, 5);
}

// rsqrt and sqrt over many octaves: the result rounded to the format, plus the Newton
// iteration's relative error of a few units of 2^−(W−1) (which matters only where the
// result uses every bit of the word), plus double's own error.
template <typename Q>
void check_roots(double lo, double hi) {
  const double ulp = std::ldexp(1.0, -Q::kFractionBits);
  const double newton = std::ldexp(1.0, -(Q::kBits - 3)) + 3e-16;
  const double max = Q::max().to_double();
  for (double x = lo; x < hi; x *= 1.0137) {
    const Q q = Q::from_double(x);
    const double exact = q.to_double();
    const double r = 1.0 / std::sqrt(exact);
    if (r < max) {
      EXPECT_NEAR(rsqrt(q).to_double(), r, 0.5 * ulp + r * newton) << x;
    } else {
      EXPECT_EQ(rsqrt(q), Q::max()) << x;
    }
    EXPECT_NEAR(sqrt(q).to_double(), std::sqrt(exact), 0.5 * ulp + std::sqrt(exact) * newton) << x;
    if (1.0 / exact < max) {
      EXPECT_NEAR(reciprocal(q).to_double(), 1.0 / exact, 0.5 * ulp + 3e-16 / exact) << x;  // exactly rounded
    }
  }
}

TEST(FixedPoint, SquareRootsOverTheRange) {
  check_roots<Q32<15>>(1e-3, 6e4);
  check_roots<Q32<21>>(1e-5, 1000.0);
  check_roots<Q32<28>>(1e-7, 7.0);
  check_roots<Q64<32>>(1e-8, 2e9);
  check_roots<Q64<56>>(1e-15, 120.0);
}

// sqrt and rsqrt measured in ulp of the format against long double (64 significant
// bits on x86-64: the exact stored value and a correctly rounded root, for Q64 too):
// the edges (the smallest and largest raw value, every power of two and its
// neighbours, so every power of 4 and every normalisation shift), then 200000 raw
// values of uniformly random bit length. The bound is the final rounding's ½ ulp plus
// the stated Newton error, 2^−(W−3) relative. sqrt_and_rsqrt must give the same two
// values exactly.
template <typename Q>
void check_roots_in_ulp(double max_sqrt_ulp, double max_rsqrt_ulp) {
  static_assert(std::numeric_limits<long double>::digits >= 64, "the reference needs 64-bit significands");
  using S = typename Q::storage_type;
  std::vector<S> raws = {1, 2, 3, Q::kMaxRaw, Q::kMaxRaw - 1};
  for (int k = 1; k < Q::kBits - 1; ++k) {
    const S power = S{1} << k;
    raws.insert(raws.end(), {power - 1, power, power + 1});
  }
  std::mt19937_64 random(11);
  for (int i = 0; i < 200000; ++i) {
    const int bits = 1 + static_cast<int>(random() % static_cast<std::uint64_t>(Q::kBits - 1));
    const auto raw = static_cast<S>(random() & ((std::uint64_t{1} << bits) - 1u));
    raws.push_back(raw > 0 ? raw : S{1});
  }
  const long double scale = std::ldexp(1.0L, Q::kFractionBits);
  const long double newton = std::ldexp(1.0L, -(Q::kBits - 3));
  const auto max_raw = static_cast<long double>(Q::kMaxRaw);
  double worst_sqrt = 0.0;
  double worst_rsqrt = 0.0;
  for (const S raw : raws) {
    const Q x = Q::from_raw(raw);
    const long double value = static_cast<long double>(raw) / scale;
    const long double root = std::sqrt(value) * scale;  // in ulp
    const long double inverse = std::min(scale / std::sqrt(value), max_raw);
    const auto sqrt_error = static_cast<double>(std::fabs(static_cast<long double>(sqrt(x).raw()) - root));
    const auto rsqrt_error = static_cast<double>(std::fabs(static_cast<long double>(rsqrt(x).raw()) - inverse));
    EXPECT_LE(sqrt_error, 0.5 + static_cast<double>(root * newton)) << "sqrt of raw " << raw;
    EXPECT_LE(rsqrt_error, 0.5 + static_cast<double>(inverse * newton)) << "rsqrt of raw " << raw;
    worst_sqrt = std::max(worst_sqrt, sqrt_error);
    worst_rsqrt = std::max(worst_rsqrt, rsqrt_error);
    const RootPair<Q> both = sqrt_and_rsqrt(x);
    EXPECT_EQ(both.root, sqrt(x)) << raw;
    EXPECT_EQ(both.inverse, rsqrt(x)) << raw;
  }
  EXPECT_LE(worst_sqrt, max_sqrt_ulp);
  EXPECT_LE(worst_rsqrt, max_rsqrt_ulp);
  // Zero and negative arguments, for the pair as for each.
  for (const Q x : {Q(0), Q(-4), Q::lowest()}) {
    EXPECT_EQ(sqrt_and_rsqrt(x).root, Q(0));
    EXPECT_EQ(sqrt_and_rsqrt(x).inverse, Q::max());
  }
  // Powers of 4 have exact roots: the iteration must land on them.
  for (int k = -Q::kFractionBits / 2; 2 * k < Q::kIntegerBits; ++k) {
    const Q x = Q::from_raw(S{1} << (Q::kFractionBits + 2 * k));
    EXPECT_EQ(sqrt(x), Q::from_raw(S{1} << (Q::kFractionBits + k))) << "4^" << k;
    if (Q::kFractionBits - k >= 0 && Q::kFractionBits - k < Q::kBits - 1) {
      EXPECT_EQ(rsqrt(x), Q::from_raw(S{1} << (Q::kFractionBits - k))) << "4^" << k;
    }
  }
}

// The measured worst cases, rounded up, as bounds (0.5 would be correct rounding): in
// the evaluator's formats (q10.21, q31.32) below an ulp; the Newton error shows only
// where the result fills nearly the whole word (q1.30's √x near 1, q2.61). Before the
// linear seed (a constant one and a Newton step more) they were 0.57/4.0 ulp for q10.21,
// 1.25/4.5 for q3.28, 3.1/45 for q7.56 and 11.5/45 for q2.61.
TEST(FixedPoint, SquareRootsInUlpAgainstLongDouble) {
  check_roots_in_ulp<Q32<21>>(0.6, 0.9);
  check_roots_in_ulp<Q32<15>>(0.51, 0.51);
  check_roots_in_ulp<Q32<28>>(1.2, 1.4);
  check_roots_in_ulp<Q32<30>>(1.7, 1.3);
  check_roots_in_ulp<Q32<1>>(0.51, 0.51);
  check_roots_in_ulp<Q64<32>>(0.51, 0.51);
  check_roots_in_ulp<Q64<40>>(0.51, 0.55);
  check_roots_in_ulp<Q64<56>>(0.65, 1.5);
  check_roots_in_ulp<Q64<61>>(1.75, 1.5);
}

TEST(FixedPoint, ExponentialOfTheGaussianArgument) {
  const double ulp32 = std::ldexp(1.0, -20);
  const double ulp64 = std::ldexp(1.0, -40);
  for (double x = -30.0; x <= 5.0; x += 0.0173) {
    EXPECT_NEAR(exp(Q32<20>::from_double(x)).to_double(), std::exp(Q32<20>::from_double(x).to_double()),
                ulp32 + 2e-9 * std::exp(x))
        << x;
    EXPECT_NEAR(exp(Q64<40>::from_double(x)).to_double(), std::exp(Q64<40>::from_double(x).to_double()),
                ulp64 + 1e-15 * std::exp(x))
        << x;
  }
  EXPECT_EQ(exp(Q32<20>(0)), Q32<20>(1));
  EXPECT_EQ(exp(Q32<20>(-100)).raw(), 0);
  EXPECT_EQ(exp(Q32<20>(100)), Q32<20>::max());
}

template <typename Q>
void check_saturation() {
  const Q max = Q::max();
  const Q lowest = Q::lowest();
  const Q eps = Q::epsilon();
  EXPECT_EQ(lowest.raw(), -max.raw());
  EXPECT_EQ(max + eps, max);
  EXPECT_EQ(lowest - eps, lowest);
  EXPECT_EQ(-lowest, max);
  EXPECT_EQ(max * Q(2), max);
  EXPECT_EQ(max * Q(-2), lowest);
  EXPECT_EQ(Q(1) / Q(0), max);
  EXPECT_EQ(Q(-1) / Q(0), lowest);
  EXPECT_EQ(Q(0) / Q(0), max);
  EXPECT_EQ(max / eps, max);
  EXPECT_EQ(rsqrt(Q(0)), max);
  EXPECT_EQ(rsqrt(Q(-4)), max);
  EXPECT_EQ(sqrt(Q(-4)), Q(0));
  EXPECT_EQ(Q::from_double(1e30), max);
  EXPECT_EQ(Q::from_double(-1e30), lowest);
  EXPECT_EQ(Q::from_double(std::nan("")), Q(0));
  // The most negative raw value is never produced, and negating it saturates.
  const Q most_negative = Q::from_raw(std::numeric_limits<typename Q::storage_type>::min());
  EXPECT_EQ(-most_negative, max);
  EXPECT_EQ(most_negative - eps, lowest);
  // Integers beyond the range saturate too.
  EXPECT_EQ(Q(1 << 30), Q::kIntegerBits > 30 ? Q::from_raw(typename Q::storage_type{1} << 30 << Q::kFractionBits) : max);
}

TEST(FixedPoint, SaturatesInsteadOfOverflowing) {
  check_saturation<Q32<15>>();
  check_saturation<Q32<28>>();
  check_saturation<Q64<32>>();
  check_saturation<Q64<60>>();
}

TEST(FixedPoint, RoundsToNearest) {
  using Q = Q32<4>;  // resolution 1/16
  EXPECT_EQ((Q::from_raw(1) * Q::from_raw(8)).raw(), 1);    // 1/16 · 1/2 = 1/32: a tie, rounded up
  EXPECT_EQ((Q::from_raw(1) * Q::from_raw(7)).raw(), 0);    // 7/256 < 1/32
  EXPECT_EQ((Q::from_raw(-1) * Q::from_raw(8)).raw(), 0);   // −1/32: a tie, rounded up
  EXPECT_EQ((Q::from_raw(-1) * Q::from_raw(9)).raw(), -1);  // −9/256 rounds to −1/16
  using R = Q64<4>;  // the 64-bit product rounds the same way
  EXPECT_EQ((R::from_raw(-1) * R::from_raw(8)).raw(), 0);
  EXPECT_EQ((R::from_raw(-1) * R::from_raw(9)).raw(), -1);
  EXPECT_EQ((R::from_raw(3) * R::from_raw(8)).raw(), 2);
  EXPECT_EQ((Q(1) / Q(3)).raw(), 5);                        // 16/3 = 5.33
  EXPECT_EQ((Q(2) / Q(3)).raw(), 11);                       // 32/3 = 10.67
}

}  // namespace
}  // namespace mqrbf
