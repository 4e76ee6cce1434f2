// The blob parser against blobs written by the host's encoder: what a valid blob holds,
// and a distinct error for each kind of bad blob (truncated, bit-flipped, wrong version,
// oversize, NaN-carrying, σ ≤ 0, bad knots, bad orders), never reading out of bounds
// (the debug preset runs these under AddressSanitizer; tests/fuzz fuzzes the parser).
#include "mqrbf/blob.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include <gtest/gtest.h>

#include "blob_support.hpp"
#include "mqrbf/crc32.hpp"

namespace mqrbf {
namespace {

using namespace mqrbf::testing;
using planner::BlobContents;
using planner::Form;

StatusCode parse_code(const std::vector<std::byte>& bytes) {
  BlobView view;
  return parse_blob(bytes, view).code();
}

StatusCode parse_code(const BlobContents& contents) { return parse_code(encode(contents)); }

// The smallest interesting blob: one joint (lane stride 4), five knots, paper form.
BlobContents small_contents() {
  return contents_of(example_plan("single_link.yaml", Form::paper), kFloat);
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  const char* text = "123456789";
  EXPECT_EQ(crc32(std::as_bytes(std::span(text, 9))), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
}

TEST(Blob, HeaderHoldsWhatThePlanHolds) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, kFloat);
  const BlobView view = parse_or_fail(bytes);
  EXPECT_EQ(view.scalar, ScalarFormat::f32);
  EXPECT_EQ(view.kernel, KernelType::multiquadric);
  EXPECT_EQ(view.form, BasisForm::hermite);
  EXPECT_EQ(view.units, AngleUnits::deg);
  EXPECT_TRUE(view.has_limits);
  EXPECT_EQ(view.joint_count, 6);
  EXPECT_EQ(view.lane_stride, 8);
  EXPECT_EQ(view.knot_count, 4);
  EXPECT_EQ(view.row_count, 10);  // 4 knots + v, a, j at both ends
  EXPECT_EQ(view.duration_ns, 9'097'100'000u);
  EXPECT_EQ(view.size, bytes.size());
  // The numbers, decoded from the bytes, are the plan's rounded to float.
  EXPECT_EQ(decode_number(view.scalar, 0, view.sigma_bytes(2)),
            static_cast<double>(static_cast<float>(plan.trajectory.joints[2].sigma)));
  EXPECT_EQ(decode_number(view.scalar, 0, view.limit_bytes(2, 5)), plan.limits->jerk[5]);
  EXPECT_EQ(decode_number(view.scalar, 0, view.knot_bytes(3)),
            static_cast<double>(static_cast<float>(plan.trajectory.knots[3])));
  // Sections start on 8-byte boundaries; the CRC is the last four bytes.
  for (std::size_t offset : {view.layout.sigma, view.layout.limits, view.layout.knots, view.layout.orders,
                             view.layout.centers, view.layout.weights}) {
    EXPECT_EQ(offset % kBlobAlignment, 0u);
  }
  EXPECT_EQ(view.layout.total, bytes.size());
  EXPECT_EQ(load_le(bytes.data() + bytes.size() - 4, 4), crc32(std::span(bytes).first(bytes.size() - 4)));
}

TEST(Blob, FixedPointNumbersAreStoredAsRawIntegers) {
  const planner::Plan plan = puma_plan();
  const std::vector<std::byte> bytes = blob_of(plan, {ScalarFormat::q32, 21});
  const BlobView view = parse_or_fail(bytes);
  EXPECT_EQ(view.fraction_bits, 21);
  const auto raw = static_cast<std::int32_t>(load_le(view.knot_bytes(1), 4));
  EXPECT_EQ(raw, std::lround(plan.trajectory.knots[1] * (1 << 21)));
}

TEST(Blob, TruncatedAtEveryLengthIsTruncated) {
  const std::vector<std::byte> bytes = encode(small_contents());
  ASSERT_EQ(parse_code(bytes), StatusCode::ok);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::byte> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(parse_code(prefix), StatusCode::truncated) << n << " of " << bytes.size() << " bytes";
  }
}

TEST(Blob, EveryFlippedBitIsCaught) {
  const std::vector<std::byte> bytes = encode(small_contents());
  ASSERT_LT(bytes.size(), 600u);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<std::byte> flipped = bytes;
      flipped[i] ^= static_cast<std::byte>(1u << bit);
      const StatusCode code = parse_code(flipped);
      // The fields read before the CRC is checked say what they are; all else is the CRC.
      if (i < 4) {
        EXPECT_EQ(code, StatusCode::bad_magic) << i << ":" << bit;
      } else if (i < 6) {
        EXPECT_EQ(code, StatusCode::unsupported_version) << i << ":" << bit;
      } else if (i >= blob_header::kTotalBytes && i < blob_header::kTotalBytes + 4) {
        EXPECT_TRUE(code == StatusCode::truncated || code == StatusCode::size_mismatch) << i << ":" << bit;
      } else {
        EXPECT_EQ(code, StatusCode::crc_mismatch) << i << ":" << bit;
      }
    }
  }
}

TEST(Blob, WrongVersionWithAValidCrc) {
  BlobContents c = small_contents();
  c.version = kBlobVersion + 1;
  EXPECT_EQ(parse_code(c), StatusCode::unsupported_version);
}

TEST(Blob, CountsBeyondTheCapacities) {
  {
    BlobContents c = small_contents();  // one joint → nine
    for (std::size_t extra = 1; extra < kMaxJoints + 1; ++extra) {
      c.sigma.push_back(1.0);
      for (std::size_t r = 0; r < c.orders.size(); ++r) {
        c.centers[r].push_back(c.centers[r][0]);
        c.weights[r].push_back(c.weights[r][0]);
      }
    }
    EXPECT_EQ(parse_code(c), StatusCode::over_capacity);
  }
  {
    BlobContents c = small_contents();
    c.knots.clear();
    for (std::size_t i = 0; i <= kMaxKnots; ++i) c.knots.push_back(static_cast<double>(i) * 0.25);
    c.duration_ns = static_cast<std::uint64_t>(c.knots.back() * 1e9);
    EXPECT_EQ(parse_code(c), StatusCode::over_capacity);
  }
  {
    BlobContents c = small_contents();
    while (c.orders.size() <= kMaxTermsPerJoint) {
      c.orders.push_back(0);
      c.centers.push_back({1.0});
      c.weights.push_back({0.5});
    }
    EXPECT_EQ(parse_code(c), StatusCode::over_capacity);
  }
}

TEST(Blob, NaNOrInfinityWithAValidCrc) {
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    for (const planner::ScalarChoice scalar : {kFloat, kDouble}) {
      BlobContents weight = small_contents();
      weight.scalar = scalar;
      weight.weights[3][0] = bad;
      EXPECT_EQ(parse_code(weight), StatusCode::not_finite);
      BlobContents centre = small_contents();
      centre.scalar = scalar;
      centre.centers[2][0] = bad;
      EXPECT_EQ(parse_code(centre), StatusCode::not_finite);
      BlobContents sigma = small_contents();
      sigma.scalar = scalar;
      sigma.sigma[0] = bad;
      EXPECT_EQ(parse_code(sigma), StatusCode::not_finite);
    }
  }
}

TEST(Blob, SigmaMustBePositive) {
  for (const double sigma : {0.0, -0.0, -1.5}) {
    BlobContents c = small_contents();
    c.sigma[0] = sigma;
    EXPECT_EQ(parse_code(c), StatusCode::bad_sigma) << sigma;
  }
  BlobContents fixed = small_contents();
  fixed.scalar = {ScalarFormat::q64, 32};
  fixed.sigma[0] = -1.0;
  EXPECT_EQ(parse_code(fixed), StatusCode::bad_sigma);
}

TEST(Blob, LimitsMustBePositive) {
  BlobContents c = contents_of(puma_plan(), kFloat);
  c.limits->acceleration[4] = 0.0;
  EXPECT_EQ(parse_code(c), StatusCode::bad_limit);
}

TEST(Blob, KnotsMustStartAtZeroAndIncrease) {
  {
    BlobContents c = small_contents();
    c.knots[2] = c.knots[1];
    EXPECT_EQ(parse_code(c), StatusCode::bad_knots);
  }
  {
    BlobContents c = small_contents();
    std::swap(c.knots[2], c.knots[3]);
    EXPECT_EQ(parse_code(c), StatusCode::bad_knots);
  }
  {
    BlobContents c = small_contents();
    c.knots[0] = 0.1;
    EXPECT_EQ(parse_code(c), StatusCode::bad_knots);
  }
  {
    BlobContents c = small_contents();  // T stated in ns must be the last knot
    c.duration_ns += 1'000'000;
    EXPECT_EQ(parse_code(c), StatusCode::bad_knots);
  }
}

TEST(Blob, OrdersBeyondJerk) {
  BlobContents c = small_contents();
  c.orders[1] = kMaxBasisOrder + 1;
  EXPECT_EQ(parse_code(c), StatusCode::bad_order);
}

TEST(Blob, NotABlobAndWrongSizes) {
  std::vector<std::byte> text(100, std::byte{'x'});
  EXPECT_EQ(parse_code(text), StatusCode::bad_magic);
  std::vector<std::byte> bytes = encode(small_contents());
  bytes.push_back(std::byte{0});
  EXPECT_EQ(parse_code(bytes), StatusCode::size_mismatch);
}

TEST(Blob, MisalignedBytes) {
  const std::vector<std::byte> bytes = encode(small_contents());
  std::vector<std::byte> shifted(bytes.size() + 1);
  std::memcpy(shifted.data() + 1, bytes.data(), bytes.size());
  BlobView view;
  EXPECT_EQ(parse_blob(std::span(shifted).subspan(1), view).code(), StatusCode::misaligned);
}

TEST(Blob, PaddingLanesMustBeEmpty) {
  std::vector<std::byte> bytes = encode(small_contents());
  const BlobView view = parse_or_fail(bytes);
  const std::size_t offset = view.layout.weights + 1 * scalar_size(view.scalar);  // row 0, lane 1
  const float one = 1.0f;
  std::memcpy(bytes.data() + offset, &one, sizeof one);
  const std::uint32_t crc = crc32(std::span(bytes).first(view.layout.crc));
  for (std::size_t i = 0; i < 4; ++i) bytes[view.layout.crc + i] = static_cast<std::byte>(crc >> (8 * i));
  EXPECT_EQ(parse_code(bytes), StatusCode::bad_header);
}

TEST(Blob, EveryKindOfBadBlobHasItsOwnCode) {
  std::set<StatusCode> codes;
  const std::vector<std::byte> good = encode(small_contents());
  codes.insert(parse_code(std::vector<std::byte>(good.begin(), good.begin() + 70)));
  std::vector<std::byte> flipped = good;
  flipped[100] ^= std::byte{0x10};
  codes.insert(parse_code(flipped));
  BlobContents version = small_contents();
  version.version = 2;
  codes.insert(parse_code(version));
  BlobContents oversize = small_contents();
  while (oversize.orders.size() <= kMaxTermsPerJoint) {
    oversize.orders.push_back(0);
    oversize.centers.push_back({0.0});
    oversize.weights.push_back({0.0});
  }
  codes.insert(parse_code(oversize));
  BlobContents nan = small_contents();
  nan.weights[0][0] = std::nan("");
  codes.insert(parse_code(nan));
  EXPECT_EQ(codes, (std::set<StatusCode>{StatusCode::truncated, StatusCode::crc_mismatch,
                                         StatusCode::unsupported_version, StatusCode::over_capacity,
                                         StatusCode::not_finite}));
}

TEST(Blob, EncoderRefusesNumbersBeyondAFixedFormat) {
  BlobContents c = contents_of(puma_plan(Form::paper), {ScalarFormat::q32, 20});  // |w| ~ 1e5 > 2^11
  const planner::Result<std::vector<std::byte>> bytes = planner::encode_blob(c);
  ASSERT_FALSE(bytes.ok());
  EXPECT_NE(bytes.error().message.find("does not fit q11.20"), std::string::npos) << bytes.error().message;
}

}  // namespace
}  // namespace mqrbf
