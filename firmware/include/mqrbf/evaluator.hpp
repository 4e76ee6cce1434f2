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
//   joint and the end states.
// - Only the kernels compiled in are instantiated (one evaluation loop each), and
//   Evaluator<Scalar> of a number format left out of the build does not compile.
// - sample() reads the blob's numbers in place (no copy, no allocation, no exception),
//   in a loop over the basis rows and the groups of four joints only: its run time does
//   not depend on t or on the data. Time is tick × period in integer nanoseconds, so
//   rounding never accumulates over a long run; it is converted to Scalar once per call.
// - Outside [0, T] it holds the end state: the position at the nearer end, zero
//   velocity, acceleration and jerk. It never extrapolates.
// - Joints ≥ joint_count() read zero.
//
// The arithmetic is basis.hpp's accumulate_term on Lanes<Scalar, 4> (four joints at a
// time), the very routine the host planner evaluates with.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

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

template <typename Scalar>
class Evaluator {
 public:
  static constexpr int kLanes = static_cast<int>(kBlobLaneGroup);
  static constexpr std::size_t kMaxGroups = (kMaxJoints + kBlobLaneGroup - 1) / kBlobLaneGroup;
  using Lane = Lanes<Scalar, kLanes>;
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
  MQRBF_ALWAYS_INLINE Lane load(std::size_t offset, std::size_t index) const {
    Lane lane;
    std::memcpy(lane.v, view_.data + offset + index * sizeof(Scalar), sizeof lane.v);
    return lane;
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
    if constexpr (kernel_compiled_in(K)) {
      evaluate_with<K>(t, out);
    } else {
      out = Setpoints<Scalar>{};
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
  std::array<Scalar, kMaxJoints> start_q_{};
  std::array<Scalar, kMaxJoints> end_q_{};
  bool ready_ = false;
};

}  // namespace mqrbf
