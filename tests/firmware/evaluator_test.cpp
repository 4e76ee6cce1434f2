// The controller's evaluator against the planner's double evaluation of the same plan:
// round trips in every number format, the end state held outside [0, T], exact time.
#include "mqrbf/evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "blob_support.hpp"

namespace mqrbf {
namespace {

using namespace mqrbf::testing;
using planner::Form;

constexpr std::int64_t kMillisecond = 1'000'000;

// max |evaluator − planner| of q^(order) over every joint, every 1 ms in [0, T].
template <typename Scalar>
double max_difference(const planner::Plan& plan, const std::vector<std::byte>& bytes, int order) {
  const BlobView view = parse_or_fail(bytes);
  Evaluator<Scalar> evaluator;
  EXPECT_TRUE(evaluator.init(view, kMillisecond).ok());
  double worst = 0.0;
  Setpoints<Scalar> out;
  for (std::uint32_t tick = 0; evaluator.time_ns(tick) <= evaluator.duration_ns(); ++tick) {
    evaluator.sample(tick, out);
    const planner::State reference = plan.trajectory.at_time(static_cast<double>(evaluator.time_ns(tick)) / 1e9);
    const std::array<Scalar, kMaxJoints>* values[] = {&out.q, &out.v, &out.a, &out.j};
    const Eigen::VectorXd* expected[] = {&reference.q, &reference.v, &reference.a, &reference.j};
    for (Eigen::Index j = 0; j < expected[order]->size(); ++j) {
      const double x = to_double((*values[order])[static_cast<std::size_t>(j)]);
      worst = std::max(worst, std::abs(x - (*expected[order])(j)));
    }
  }
  return worst;
}

TEST(Evaluator, DoubleBlobEqualsThePlan) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, kDouble);
  for (int order = 0; order <= 3; ++order) {
    EXPECT_LE(max_difference<double>(plan, bytes, order), 1e-12) << "order " << order;
  }
}

TEST(Evaluator, EveryKernelInDoubleEqualsThePlan) {
  for (KernelType kernel : {KernelType::multiquadric, KernelType::gaussian, KernelType::inverse_multiquadric,
                            KernelType::inverse_quadric}) {
    planner::Task task = load_example("single_link.yaml");
    task.interpolation.kernel = kernel;
    task.interpolation.form = Form::hermite;
    const planner::Plan plan = planner::make_plan(task, build(task));
    const std::vector<std::byte> bytes = blob_of(plan, kDouble);
    for (int order = 0; order <= 3; ++order) {
      EXPECT_LE(max_difference<double>(plan, bytes, order), 1e-11) << planner::to_string(kernel) << " " << order;
    }
  }
}

// DESIGN.md: the Hermite form survives float (~1e-4°), the paper's form does not.
TEST(Evaluator, FloatHermiteIsWithinTwoTenThousandthsOfADegree) {
  const planner::Plan plan = puma_plan(Form::hermite);
  const double error = max_difference<float>(plan, blob_of(plan, kFloat), 0);
  EXPECT_LE(error, 2e-4);
  EXPECT_GT(error, 1e-6);  // it is float: not the double result
}

TEST(Evaluator, FloatPaperFormLosesMoreThanAHundredthOfADegree) {
  const planner::Plan plan = puma_plan(Form::paper);
  EXPECT_GT(max_difference<float>(plan, blob_of(plan, kFloat), 0), 0.01);
}

TEST(Evaluator, FixedPointHermite) {
  const planner::Plan plan = puma_plan(Form::hermite);
  // 32 bits: 10 integer bits hold the largest weight × kernel products (~1200).
  EXPECT_LE(max_difference<Q32<21>>(plan, blob_of(plan, {ScalarFormat::q32, 21}), 0), 1e-3);
  EXPECT_LE(max_difference<Q64<32>>(plan, blob_of(plan, {ScalarFormat::q64, 32}), 0), 1e-6);
  EXPECT_LE(max_difference<Q64<32>>(plan, blob_of(plan, {ScalarFormat::q64, 32}), 3), 1e-6);
}

TEST(Evaluator, FixedPointGaussian) {
  planner::Task task = load_example("single_link.yaml");
  task.interpolation.kernel = KernelType::gaussian;
  task.interpolation.form = Form::hermite;
  const planner::Plan plan = planner::make_plan(task, build(task));
  EXPECT_LE(max_difference<Q64<40>>(plan, blob_of(plan, {ScalarFormat::q64, 40}), 0), 1e-6);
  EXPECT_LE(max_difference<Q64<40>>(plan, blob_of(plan, {ScalarFormat::q64, 40}), 3), 1e-5);  // |j| ~ 400
}

// q10.21 against double on the blob's own numbers, so that what is measured is the
// evaluation's error, not the rounding of the weights and centres into the format
// (FixedPointHermite above has both): the same sum Σ w·φ^(order + i)(t − c), in double
// with the stored c, w, σ and the time's own q10.21 value, at every 1 ms of the motion,
// every joint and every derivative. The bound follows from the format's resolution
// (evaluator.hpp, fixed_evaluation):
//   - ½ ulp (ulp = 2^−21), the output's rounding,
//   - 2^−9 ulp per term, the value sum's rounding (8 bits more than the format),
//   - 2^−24 of each term's envelope, |w| · max_{|s| ≤ 1} |D_k| · max(1/σ, 1)^(k − 2p)
//     (φ^(k) = D_k(s)·g^(k − 2p) for u^p, g = 1/√u ≤ 1/σ; MQ's value: |w|·√u where it
//     is): the words hold D_k · G^m (G = g in that scale) to 2^−26 and √u to 2^−30, and
//     the products and the recurrence's steps add up to a few of those roundings.
template <KernelType K>
void expect_q32_within_resolution(const std::vector<std::byte>& bytes, const char* what) {
  using Q = Q32<21>;
  const BlobView view = parse_or_fail(bytes);
  Evaluator<Q> evaluator;
  ASSERT_TRUE(evaluator.init(view, kMillisecond).ok());
  ASSERT_EQ(view.kernel, K);
  // max |D_k| over |s| ≤ 1, k = 0 … 6: MQ (from φ'' = σ²u^−3/2; D_0 = D_1 = 1 bound s and 1);
  // IMQ k!; IQ (k + 1)!.
  constexpr double kMq[] = {1, 1, 1, 1.1547005383792515, 3, 9.8814719520000020, 45};
  constexpr double kImq[] = {1, 1, 2, 6, 24, 120, 720};
  constexpr double kIq[] = {1, 2, 6, 24, 120, 720, 5040};
  const double* bound_d = K == KernelType::multiquadric ? kMq : K == KernelType::inverse_multiquadric ? kImq : kIq;
  const int g_offset = K == KernelType::multiquadric ? -1 : K == KernelType::inverse_multiquadric ? 1 : 2;
  const double ulp = std::ldexp(1.0, -Q::kFractionBits);
  auto number = [&](const std::byte* p) { return decode_number(view.scalar, view.fraction_bits, p); };
  double worst_ratio = 0.0;
  double worst_ulp = 0.0;
  Setpoints<Q> out;
  for (std::uint32_t tick = 0; evaluator.time_ns(tick) <= evaluator.duration_ns(); ++tick) {
    evaluator.sample(tick, out);
    const double t = seconds_from_ns<Q>(evaluator.time_ns(tick)).to_double();
    const std::array<Q, kMaxJoints>* values[] = {&out.q, &out.v, &out.a, &out.j};
    for (std::size_t joint = 0; joint < view.joint_count; ++joint) {
      const KernelShape<double> shape = make_kernel_shape(K, number(view.sigma_bytes(joint)));
      double exact[4]{};
      double envelope[4]{};
      for (std::size_t row = 0; row < view.row_count; ++row) {
        const double r = t - number(view.center_bytes(row, joint));
        const double w = number(view.weight_bytes(row, joint));
        const int order = view.order(row);
        accumulate_term<K>(shape, r, w, order, 4, exact);
        const double g_max = std::max(1.0 / std::sqrt(shape.sigma_sq), 1.0);  // the scale of G
        for (int i = 0; i < 4; ++i) {
          const int k = order + i;
          envelope[i] += std::abs(w) * (k + g_offset < 0 ? std::sqrt(r * r + shape.sigma_sq)
                                                          : bound_d[k] * std::pow(g_max, k + g_offset));
        }
      }
      for (int i = 0; i < 4; ++i) {
        const double error = std::abs((*values[i])[joint].to_double() - exact[i]);
        const double bound = ulp * (0.5 + static_cast<double>(view.row_count) / 512.0) + std::ldexp(envelope[i], -24);
        EXPECT_LE(error, bound) << what << " joint " << joint << " q^(" << i << ") at " << t << " s";
        worst_ratio = std::max(worst_ratio, error / bound);
        worst_ulp = std::max(worst_ulp, error / ulp);
      }
    }
  }
  std::printf("%s: worst error %.2f ulp, %.2f of the bound\n", what, worst_ulp, worst_ratio);
}

template <KernelType K>
void expect_q32_within_resolution(const planner::Plan& plan, const char* what) {
  expect_q32_within_resolution<K>(blob_of(plan, {ScalarFormat::q32, 21}), what);
}

TEST(Evaluator, Q32IsWithinItsResolutionOfDoubleOnTheSameNumbers) {
  expect_q32_within_resolution<KernelType::multiquadric>(puma_plan(Form::hermite), "PUMA, MQ");
  for (KernelType kernel : {KernelType::inverse_multiquadric, KernelType::inverse_quadric}) {
    planner::Task task = load_example("single_link.yaml");
    task.interpolation.kernel = kernel;
    task.interpolation.form = Form::hermite;
    const planner::Plan plan = planner::make_plan(task, build(task));
    if (kernel == KernelType::inverse_multiquadric) {
      expect_q32_within_resolution<KernelType::inverse_multiquadric>(plan, "single link, IMQ");
    } else {
      expect_q32_within_resolution<KernelType::inverse_quadric>(plan, "single link, IQ");
    }
  }
}

// 32-bit fixed point evaluates the rows that share a centre in every joint once
// (evaluator.hpp, group_rows): a centre shared by all joints but one, and a second row of
// an order at a centre, must each be evaluated on their own, within the same bound.
TEST(Evaluator, Q32RowsShareACentreOnlyWhereEveryJointHasIt) {
  const planner::BlobContents puma = contents_of(puma_plan(Form::hermite), {ScalarFormat::q32, 21});
  ASSERT_GE(puma.orders.size(), 5u);
  ASSERT_EQ(puma.orders[3], 0u);
  ASSERT_EQ(puma.orders[4], 1u);
  ASSERT_EQ(puma.centers[4][2], puma.centers[0][2]);  // the order-1 row at t = 0 shares row 0's centre

  planner::BlobContents moved = puma;
  moved.centers[4][2] += 0.01;  // joint 3's order-1 row 10 ms off: that row is a group of its own
  expect_q32_within_resolution<KernelType::multiquadric>(encode(moved), "PUMA, one centre moved");

  planner::BlobContents doubled = puma;  // a second order-0 row at t = 0, after the others of order 0
  auto insert_row = [&](auto& rows, auto row) { rows.insert(rows.begin() + 4, row); };
  insert_row(doubled.orders, std::uint8_t{0});
  insert_row(doubled.centers, puma.centers[0]);
  std::vector<double> weights = puma.weights[0];
  for (double& w : weights) w *= -0.5;
  insert_row(doubled.weights, weights);
  expect_q32_within_resolution<KernelType::multiquadric>(encode(doubled), "PUMA, two rows of order 0 at t = 0");

}

TEST(Evaluator, HoldsTheEndStateOutsideTheMotion) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, kDouble);
  const BlobView view = parse_or_fail(bytes);
  Evaluator<double> evaluator;
  ASSERT_TRUE(evaluator.init(view, kMillisecond).ok());
  const double duration = plan.trajectory.duration();
  const planner::State end = plan.trajectory.at_time(duration);
  const planner::State start = plan.trajectory.at_time(0.0);
  Setpoints<double> out;
  for (std::uint32_t tick : {9098u, 9099u, 20'000u, 4'000'000'000u}) {
    evaluator.sample(tick, out);
    for (std::size_t j = 0; j < 6; ++j) {
      EXPECT_NEAR(out.q[j], end.q(static_cast<Eigen::Index>(j)), 1e-12) << tick;
      EXPECT_EQ(out.v[j], 0.0);
      EXPECT_EQ(out.a[j], 0.0);
      EXPECT_EQ(out.j[j], 0.0);
    }
  }
  evaluator.sample_at_ns(-1, out);
  for (std::size_t j = 0; j < 6; ++j) {
    EXPECT_NEAR(out.q[j], start.q(static_cast<Eigen::Index>(j)), 1e-12);
    EXPECT_EQ(out.v[j], 0.0);
  }
  // Just inside: the motion, not the held state.
  evaluator.sample_at_ns(evaluator.duration_ns() - 10 * kMillisecond, out);
  EXPECT_NE(out.q[0], end.q(0));
}

TEST(Evaluator, JointsBeyondTheBlobReadZero) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, kFloat);
  Evaluator<float> evaluator;
  ASSERT_TRUE(evaluator.init(parse_or_fail(bytes), kMillisecond).ok());
  Setpoints<float> out;
  out.q.fill(7.0f);
  evaluator.sample(1234, out);
  EXPECT_EQ(out.q[6], 0.0f);
  EXPECT_EQ(out.j[7], 0.0f);
  EXPECT_NE(out.q[5], 0.0f);
}

TEST(Evaluator, TimeIsTickTimesPeriodExactly) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, kDouble);
  Evaluator<double> evaluator;
  ASSERT_TRUE(evaluator.init(parse_or_fail(bytes), kMillisecond).ok());
  EXPECT_EQ(evaluator.time_ns(1'000'000), 1'000'000'000'000);  // tick 10^6 at 1 ms: 1000 s
  EXPECT_EQ(seconds_from_ns<double>(evaluator.time_ns(1'000'000)), 1000.0);
  EXPECT_EQ(seconds_from_ns<Q64<20>>(evaluator.time_ns(1'000'000)).raw(), std::int64_t{1000} << 20);
  EXPECT_EQ(seconds_from_ns<Q32<15>>(1'500'000'000).raw(), 3 << 14);
  // No drift: tick n is n periods, whatever n, not a sum of n rounded steps.
  EXPECT_EQ(evaluator.time_ns(4'000'000'000u), 4'000'000'000'000'000);
  EXPECT_EQ(seconds_from_ns<double>(evaluator.time_ns(3'000'001)), 3000.001);
}

TEST(Evaluator, InitRejectsAnotherNumberFormatAndABadPeriod) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, kDouble);
  const BlobView view = parse_or_fail(bytes);
  Evaluator<float> as_float;
  EXPECT_EQ(as_float.init(view, kMillisecond).code(), StatusCode::scalar_mismatch);
  Evaluator<Q32<20>> as_fixed;
  EXPECT_EQ(as_fixed.init(view, kMillisecond).code(), StatusCode::scalar_mismatch);
  Evaluator<double> as_double;
  EXPECT_EQ(as_double.init(view, 0).code(), StatusCode::invalid_argument);
  EXPECT_EQ(as_double.init(BlobView{}, kMillisecond).code(), StatusCode::invalid_argument);
  Setpoints<double> out;
  out.q.fill(1.0);
  as_double.sample(5, out);  // not initialised: zeros, no crash
  EXPECT_EQ(out.q[0], 0.0);
}

TEST(Verify, ReportsTheFloatErrorAndTheLimits) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, kFloat);
  const planner::Result<planner::VerifyReport> report = planner::verify_blob(parse_or_fail(bytes), plan.trajectory);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->samples, 9099u);  // 0, 1 ms, …, 9.097 s, and T
  EXPECT_GT(report->max_error[0], 1e-6);
  EXPECT_LE(report->max_error[0], 2e-4);
  EXPECT_TRUE(report->within_tolerance());
  EXPECT_TRUE(report->limits_hold);
  EXPECT_GT(report->peak_ratio[2], 0.9);  // the task is close to its jerk limit
  EXPECT_LE(report->peak_ratio[2], 1.0);
}

TEST(Verify, PaperFormInFloatIsRefusedAndASuggestionFound) {
  const planner::Plan plan = puma_plan(Form::paper);
  const std::vector<std::byte> bytes = blob_of(plan, kFloat);
  const planner::Result<planner::VerifyReport> report = planner::verify_blob(parse_or_fail(bytes), plan.trajectory);
  ASSERT_TRUE(report.ok());
  EXPECT_FALSE(report->within_tolerance());
  EXPECT_GT(report->max_error[0], 0.01);
  const std::optional<planner::ScalarChoice> better = planner::suggest_scalar(plan.trajectory, plan.limits);
  ASSERT_TRUE(better.has_value());
  EXPECT_NE(better->format, ScalarFormat::f32);
}

}  // namespace
}  // namespace mqrbf
