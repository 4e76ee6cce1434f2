// The firmware configured without a kernel and without the fixed-point formats
// (config.hpp). Built twice (CMakeLists.txt): into mqrbf_firmware_config_tests, against
// mqrbf_firmware_config_test (KERNELS mq imq iq, FORMATS f64 f32;
// MQRBF_TEST_RESTRICTED_CONFIG set), where a valid blob of what was left out is refused
// by parse_blob and Evaluator::init with its own code, never evaluated, and what was
// kept still parses and evaluates; and into mqrbf_firmware_tests (the full firmware),
// where the very same bytes parse: the refusal comes from the configuration alone.
//
// The blobs are written here byte by byte from docs/blob-format.md rather than by the
// host's encoder, which links the firmware library in its full configuration.
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "mqrbf/blob.hpp"
#include "mqrbf/crc32.hpp"
#include "mqrbf/evaluator.hpp"

namespace mqrbf {
namespace {

// One joint: q(t) = kWeight · φ(t − kCenter) with shape kSigma, over [0, 1 s].
constexpr double kSigma = 0.5;
constexpr double kCenter = 0.3;
constexpr double kWeight = 2.0;
constexpr std::uint64_t kDurationNs = 1'000'000'000;
constexpr int kFractionBits = 21;

void store_le(std::vector<std::byte>& bytes, std::size_t offset, std::uint64_t value, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) {
    bytes[offset + i] = static_cast<std::byte>((value >> (8 * i)) & 0xFFu);
  }
}

void store_number(std::vector<std::byte>& bytes, ScalarFormat format, std::size_t offset, double x) {
  switch (format) {
    case ScalarFormat::f64: {
      std::uint64_t bits = 0;
      std::memcpy(&bits, &x, sizeof bits);
      store_le(bytes, offset, bits, 8);
      return;
    }
    case ScalarFormat::f32: {
      const auto narrow = static_cast<float>(x);
      std::uint32_t bits = 0;
      std::memcpy(&bits, &narrow, sizeof bits);
      store_le(bytes, offset, bits, 4);
      return;
    }
    case ScalarFormat::q32:
    case ScalarFormat::q64: {
      const auto raw = static_cast<std::int64_t>(std::llround(std::ldexp(x, kFractionBits)));
      store_le(bytes, offset, static_cast<std::uint64_t>(raw), scalar_size(format));
      return;
    }
  }
}

// A valid blob (hermite form, rad, no limits): one joint in a lane group of four, knots
// 0 and 1 s, one basis term of order 0.
std::vector<std::byte> one_term_blob(KernelType kernel, ScalarFormat format) {
  constexpr std::size_t kLanes = kBlobLaneGroup;
  const BlobLayout layout = blob_layout(format, kLanes, 2, 1, false);
  const std::size_t s = scalar_size(format);
  std::vector<std::byte> bytes(layout.total);
  for (std::size_t i = 0; i < 4; ++i) bytes[blob_header::kMagic + i] = kBlobMagic[i];
  store_le(bytes, blob_header::kVersion, kBlobVersion, 2);
  store_le(bytes, blob_header::kHeaderBytes, kBlobHeaderSize, 2);
  store_le(bytes, blob_header::kTotalBytes, layout.total, 4);
  bytes[blob_header::kScalarFormat] = static_cast<std::byte>(format);
  const bool fixed = format == ScalarFormat::q32 || format == ScalarFormat::q64;
  bytes[blob_header::kFractionBits] = static_cast<std::byte>(fixed ? kFractionBits : 0);
  bytes[blob_header::kKernel] = static_cast<std::byte>(kernel);
  bytes[blob_header::kForm] = static_cast<std::byte>(BasisForm::hermite);
  bytes[blob_header::kUnits] = static_cast<std::byte>(AngleUnits::rad);
  store_le(bytes, blob_header::kJointCount, 1, 2);
  store_le(bytes, blob_header::kLaneStride, kLanes, 2);
  store_le(bytes, blob_header::kKnotCount, 2, 2);
  store_le(bytes, blob_header::kRowCount, 1, 2);
  store_le(bytes, blob_header::kDurationNs, kDurationNs, 8);
  for (std::size_t lane = 0; lane < kLanes; ++lane) {
    store_number(bytes, format, layout.sigma + lane * s, kSigma);  // σ > 0 in padding lanes too
  }
  store_number(bytes, format, layout.knots, 0.0);
  store_number(bytes, format, layout.knots + s, 1.0);
  bytes[layout.orders] = std::byte{0};
  store_number(bytes, format, layout.centers, kCenter);
  store_number(bytes, format, layout.weights, kWeight);
  store_le(bytes, layout.crc, crc32(std::span(bytes).first(layout.crc)), 4);
  return bytes;
}

StatusCode parse_code(const std::vector<std::byte>& bytes) {
  BlobView view;
  return parse_blob(bytes, view).code();
}

#if defined(MQRBF_TEST_RESTRICTED_CONFIG)

static_assert(!kernel_compiled_in(KernelType::gaussian), "this test's library is built without the Gaussian");
static_assert(kernel_compiled_in(KernelType::multiquadric));
static_assert(!scalar_format_compiled_in(ScalarFormat::q32) && scalar_format_compiled_in(ScalarFormat::f64));

TEST(Config, AKernelCompiledInParsesAndEvaluates) {
  const std::vector<std::byte> bytes = one_term_blob(KernelType::multiquadric, ScalarFormat::f64);
  BlobView view;
  ASSERT_EQ(parse_blob(bytes, view).code(), StatusCode::ok);
  Evaluator<double> evaluator;
  ASSERT_EQ(evaluator.init(view, 1'000'000).code(), StatusCode::ok);
  Setpoints<double> out;
  evaluator.sample_at_ns(500'000'000, out);
  // φ = √u, u = r² + σ²: φ' = r/√u, φ'' = σ²/u^{3/2}, φ''' = −3σ²r/u^{5/2}.
  const double r = 0.5 - kCenter;
  const double u = r * r + kSigma * kSigma;
  EXPECT_NEAR(out.q[0], kWeight * std::sqrt(u), 1e-12);
  EXPECT_NEAR(out.v[0], kWeight * r / std::sqrt(u), 1e-12);
  EXPECT_NEAR(out.a[0], kWeight * kSigma * kSigma / std::pow(u, 1.5), 1e-12);
  EXPECT_NEAR(out.j[0], -3.0 * kWeight * kSigma * kSigma * r / std::pow(u, 2.5), 1e-12);
  EXPECT_EQ(out.q[1], 0.0);
}

TEST(Config, ParserRefusesAKernelLeftOut) {
  // The same blob but for the kernel byte (and the CRC): valid in the full build.
  const std::vector<std::byte> bytes = one_term_blob(KernelType::gaussian, ScalarFormat::f64);
  BlobView view;
  view.joint_count = 99;
  EXPECT_EQ(parse_blob(bytes, view).code(), StatusCode::kernel_not_compiled_in);
  EXPECT_EQ(view.joint_count, 99) << "the view is left untouched on failure";
  EXPECT_EQ(parse_code(one_term_blob(KernelType::gaussian, ScalarFormat::f32)), StatusCode::kernel_not_compiled_in);
}

TEST(Config, ParserRefusesAFormatLeftOut) {
  EXPECT_EQ(parse_code(one_term_blob(KernelType::multiquadric, ScalarFormat::q32)), StatusCode::format_not_compiled_in);
  EXPECT_EQ(parse_code(one_term_blob(KernelType::multiquadric, ScalarFormat::q64)), StatusCode::format_not_compiled_in);
}

TEST(Config, CorruptionStillReadsAsCorruption) {
  // A bit flip in a blob of a kernel left out is a CRC error first, as in any blob.
  std::vector<std::byte> bytes = one_term_blob(KernelType::gaussian, ScalarFormat::f64);
  bytes[kBlobHeaderSize] ^= std::byte{0x01};
  EXPECT_EQ(parse_code(bytes), StatusCode::crc_mismatch);
  // An unknown kernel code is still a bad header, not a kernel left out.
  std::vector<std::byte> unknown = one_term_blob(KernelType::multiquadric, ScalarFormat::f64);
  unknown[blob_header::kKernel] = std::byte{4};
  const BlobLayout layout = blob_layout(ScalarFormat::f64, kBlobLaneGroup, 2, 1, false);
  store_le(unknown, layout.crc, crc32(std::span(unknown).first(layout.crc)), 4);
  EXPECT_EQ(parse_code(unknown), StatusCode::bad_header);
}

TEST(Config, EvaluatorRefusesAViewOfAKernelLeftOut) {
  // A view not from this build's parser (here: a parsed one with its kernel changed)
  // must not reach an evaluation loop that was never compiled.
  const std::vector<std::byte> bytes = one_term_blob(KernelType::multiquadric, ScalarFormat::f64);
  BlobView view;
  ASSERT_EQ(parse_blob(bytes, view).code(), StatusCode::ok);
  view.kernel = KernelType::gaussian;
  Evaluator<double> evaluator;
  EXPECT_EQ(evaluator.init(view, 1'000'000).code(), StatusCode::kernel_not_compiled_in);
  EXPECT_FALSE(evaluator.ready());
  Setpoints<double> out;
  out.q[0] = 1.0;
  evaluator.sample_at_ns(500'000'000, out);
  EXPECT_EQ(out.q[0], 0.0);
}

TEST(Config, TheNewCodesHaveTheirOwnNames) {
  EXPECT_STREQ(Status(StatusCode::kernel_not_compiled_in).str(), "kernel_not_compiled_in");
  EXPECT_STREQ(Status(StatusCode::format_not_compiled_in).str(), "format_not_compiled_in");
  EXPECT_STRNE(describe(StatusCode::kernel_not_compiled_in), describe(StatusCode::format_not_compiled_in));
  EXPECT_STRNE(describe(StatusCode::kernel_not_compiled_in), describe(StatusCode::unsupported));
}

#else  // the full firmware

TEST(Config, TheFullBuildParsesTheSameBlobs) {
  for (KernelType kernel : {KernelType::multiquadric, KernelType::gaussian, KernelType::inverse_multiquadric,
                            KernelType::inverse_quadric}) {
    for (ScalarFormat format : {ScalarFormat::f64, ScalarFormat::f32, ScalarFormat::q32, ScalarFormat::q64}) {
      EXPECT_EQ(parse_code(one_term_blob(kernel, format)), StatusCode::ok)
          << static_cast<int>(kernel) << " " << static_cast<int>(format);
    }
  }
}

#endif

}  // namespace
}  // namespace mqrbf
