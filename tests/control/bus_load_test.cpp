// The bus-load arithmetic against hand-computed numbers: can-utils' canframelen.h
// (classic, worst-case stuffing) and Linux's can_frame_bits() (CAN FD).

#include "mqrbf/bus_load.hpp"

#include <gtest/gtest.h>

namespace mqrbf::control {
namespace {

constexpr hal::Nanoseconds kMs = hal::kNanosecondsPerMillisecond;

TEST(BusLoad, ClassicFrameIs47Plus8nUnstuffedAnd55Plus10nWorstCase) {
  for (std::uint32_t n = 0; n <= 8; ++n) {
    EXPECT_EQ(classic_frame_bits_unstuffed(n), 47 + 8 * n);
    EXPECT_EQ(classic_frame_bits(n), 55 + 10 * n) << n;
  }
  EXPECT_EQ(classic_frame_bits_unstuffed(8), 111u);  // DESIGN.md: 111 bits, about 135 stuffed
  EXPECT_EQ(classic_frame_bits(8), 135u);
}

TEST(BusLoad, SyncAndOneRpdoForSixDrivesIs865BitsPerCycle) {
  // The number counts a SYNC without data bytes (CiA 301 without counter) …
  EXPECT_EQ(classic_frame_bits(0) + 6 * classic_frame_bits(8), 865u);
  // … this protocol's SYNC carries the counter byte: 875 bits, 87.5 % of 1 Mbit/s at 1 kHz.
  const BusLoad load = bus_load({.profile = Profile::cia402, .drives = 6, .period = kMs, .feedback_every = 1,
                                 .heartbeat_period = 0});
  EXPECT_EQ(load.sync_ppm, 65'000u);
  EXPECT_EQ(load.setpoint_ppm, 810'000u);
  EXPECT_EQ(load.controller_ppm(), 875'000u);
  // Six TPDO1 of 7 bytes after every SYNC: 6 × 125 bits.
  EXPECT_EQ(load.feedback_ppm, 750'000u);
  EXPECT_EQ(load.heartbeat_ppm, 0u);
}

TEST(BusLoad, FeedForwardPdoDoublesTheSetpointFrames) {
  const BusLoad load = bus_load({.profile = Profile::cia402_ff, .drives = 6, .period = kMs, .feedback_every = 10,
                                 .heartbeat_period = 50 * kMs});
  EXPECT_EQ(load.setpoint_ppm, 1'620'000u);
  EXPECT_EQ(load.feedback_ppm, 75'000u);    // 750 bits every 10 ms
  EXPECT_EQ(load.heartbeat_ppm, 7'800u);    // 6 × 65 bits every 50 ms
  EXPECT_EQ(load.total_ppm(), 65'000u + 1'620'000u + 75'000u + 7'800u);
}

TEST(BusLoad, FdFrameMatchesLinuxCanFrameBits) {
  // stuffed(22 + 8n) + CRC field (28 up to 16 bytes, else 33) + 12.
  EXPECT_EQ(fd_frame_bits(16, false).total(), 150u + 37u + 28u + 12u);  // 227
  EXPECT_EQ(fd_frame_bits(8, false).total(), 86u + 21u + 28u + 12u);    // 147
  EXPECT_EQ(fd_frame_bits(64, false).total(), 534u + 133u + 33u + 12u);  // 712
  EXPECT_EQ(fd_frame_bits(0, false).total(), 22u + 5u + 28u + 12u);      // 67
  const FdFrameBits brs = fd_frame_bits(16, true);
  EXPECT_EQ(brs.nominal, 34u);
  EXPECT_EQ(brs.data, 193u);
  // Nominal 1 Mbit/s, data 5 Mbit/s: 34 µs + 193 × 0.2 µs.
  EXPECT_EQ(fd_frame_ps(16, true, {}), 34'000'000u + 38'600'000u);
  // A 13-byte payload travels padded to 16.
  EXPECT_EQ(fd_frame_ps(13, true, {}), fd_frame_ps(16, true, {}));
  EXPECT_EQ(fd_frame_ps(16, true, {.nominal_bitrate = 500'000, .data_bitrate = 2'000'000}),
            68'000'000u + 96'500'000u);
}

TEST(BusLoad, FdProfileForSixDrivesAtOneKilohertz) {
  const BusLoad load = bus_load({.profile = Profile::fd, .drives = 6, .period = kMs, .feedback_every = 10,
                                 .heartbeat_period = 50 * kMs});
  EXPECT_EQ(load.setpoint_ppm, 435'600u);  // 6 × 72.6 µs per ms
  EXPECT_EQ(load.total_ppm(), 65'000u + 435'600u + 75'000u + 7'800u);  // 58.3 %: fits 70 %
}

TEST(BusLoad, AdviceNamesThePeriodThatFitsAndTheAlternatives) {
  const TrafficConfig config{.profile = Profile::cia402, .drives = 6, .period = kMs, .feedback_every = 10,
                             .heartbeat_period = 50 * kMs};
  const std::uint64_t budget = 700'000;
  ASSERT_GT(bus_load(config).total_ppm(), budget);  // 95.8 %
  const FitAdvice advice = advise_fit(config, budget);
  // (65 + 810 + 75) µs per cycle / (70 % − 0.78 % heartbeats) = 1372.4 µs → 1373 µs.
  EXPECT_EQ(advice.min_period, 1373 * hal::kNanosecondsPerMicrosecond);
  TrafficConfig at = config;
  at.period = advice.min_period;
  EXPECT_LE(bus_load(at).total_ppm(), budget);
  at.period = advice.min_period - hal::kNanosecondsPerMicrosecond;
  EXPECT_GT(bus_load(at).total_ppm(), budget);
  EXPECT_EQ(advice.fd_ppm, 583'400u);
  EXPECT_EQ(advice.single_pdo_ppm, 0u);  // already one PDO

  TrafficConfig two = config;
  two.profile = Profile::cia402_ff;
  EXPECT_EQ(advise_fit(two, budget).single_pdo_ppm, bus_load(config).total_ppm());
}

}  // namespace
}  // namespace mqrbf::control
