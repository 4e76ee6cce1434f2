// Every frame of docs/can-protocol.md, byte for byte as the document lays it out, and
// the scaling to drive counts.

#include "mqrbf/drive_protocol.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "mqrbf/drive_units.hpp"

namespace mqrbf::control {
namespace {

using hal::CanFrame;
using hal::FrameFormat;

std::vector<std::uint8_t> bytes_of(const CanFrame& frame) { return {frame.data.begin(), frame.data.begin() + frame.size}; }

TEST(DriveProtocol, NmtIsCommandThenNode) {
  const CanFrame frame = encode_nmt(NmtCommand::start, 3);
  EXPECT_EQ(frame.id, 0x000u);
  EXPECT_EQ(frame.format, FrameFormat::classic);
  EXPECT_EQ(bytes_of(frame), (std::vector<std::uint8_t>{0x01, 0x03}));
  EXPECT_EQ(bytes_of(encode_nmt(NmtCommand::stop, 0)), (std::vector<std::uint8_t>{0x02, 0x00}));
  EXPECT_EQ(bytes_of(encode_nmt(NmtCommand::enter_pre_operational, 127)), (std::vector<std::uint8_t>{0x80, 0x7F}));
  NmtCommand command{};
  std::uint8_t node = 0;
  ASSERT_TRUE(decode_nmt(frame, command, node));
  EXPECT_EQ(command, NmtCommand::start);
  EXPECT_EQ(node, 3);
  CanFrame unknown = frame;
  unknown.data[0] = 0x03;
  EXPECT_FALSE(decode_nmt(unknown, command, node));
}

TEST(DriveProtocol, SyncCarriesTheCounterOneToTwoForty) {
  const CanFrame frame = encode_sync(17);
  EXPECT_EQ(frame.id, 0x080u);
  EXPECT_EQ(bytes_of(frame), (std::vector<std::uint8_t>{17}));
  EXPECT_EQ(sync_counter_of_tick(0), 1);
  EXPECT_EQ(sync_counter_of_tick(239), 240);
  EXPECT_EQ(sync_counter_of_tick(240), 1);
  EXPECT_EQ(sync_counter_of_tick(9097), 9097 % 240 + 1);
  EXPECT_EQ(next_sync_counter(240), 1);
  EXPECT_EQ(next_sync_counter(1), 2);
  std::uint8_t counter = 0;
  EXPECT_TRUE(decode_sync(frame, counter));
  EXPECT_EQ(counter, 17);
  EXPECT_FALSE(decode_sync(encode_sync(0), counter));
  EXPECT_FALSE(decode_sync(encode_sync(241), counter));
  CanFrame empty = frame;
  empty.size = 0;
  EXPECT_FALSE(decode_sync(empty, counter));
}

TEST(DriveProtocol, HeartbeatIsTheNmtState) {
  EXPECT_EQ(encode_heartbeat(5, NmtState::operational).id, 0x705u);
  EXPECT_EQ(bytes_of(encode_heartbeat(5, NmtState::operational)), (std::vector<std::uint8_t>{0x05}));
  EXPECT_EQ(bytes_of(encode_heartbeat(1, NmtState::boot_up)), (std::vector<std::uint8_t>{0x00}));
  EXPECT_EQ(bytes_of(encode_heartbeat(1, NmtState::pre_operational)), (std::vector<std::uint8_t>{0x7F}));
  EXPECT_EQ(bytes_of(encode_heartbeat(1, NmtState::stopped)), (std::vector<std::uint8_t>{0x04}));
  std::uint8_t node = 0;
  NmtState state{};
  ASSERT_TRUE(decode_heartbeat(CanFrame{.id = 0x77F, .size = 1, .data = {0x7F}}, node, state));
  EXPECT_EQ(node, 127);
  EXPECT_EQ(state, NmtState::pre_operational);
  EXPECT_FALSE(decode_heartbeat(CanFrame{.id = 0x700, .size = 1, .data = {0x05}}, node, state));  // node 0
  EXPECT_FALSE(decode_heartbeat(CanFrame{.id = 0x701, .size = 1, .data = {0x06}}, node, state));
  EXPECT_FALSE(decode_heartbeat(CanFrame{.id = 0x701, .size = 1, .data = {0x05}, .extended_id = true}, node, state));
}

constexpr DriveSetpoint kSetpoint{.position = 0x01020304, .velocity = -2, .acceleration = 1000, .jerk = -1'000'000};

TEST(DriveProtocol, FdSetpointIsOneSixteenByteFrameWithBitRateSwitch) {
  CanFrame frames[2];
  ASSERT_EQ(encode_setpoint(Profile::fd, 2, kSetpoint, frames), 1);
  EXPECT_EQ(frames[0].id, 0x202u);
  EXPECT_EQ(frames[0].format, FrameFormat::fd);
  EXPECT_TRUE(frames[0].bit_rate_switch);
  EXPECT_EQ(bytes_of(frames[0]), (std::vector<std::uint8_t>{0x04, 0x03, 0x02, 0x01, 0xFE, 0xFF, 0xFF, 0xFF,  //
                                                           0xE8, 0x03, 0x00, 0x00, 0xC0, 0xBD, 0xF0, 0xFF}));
  std::uint8_t node = 0;
  DriveSetpoint decoded;
  ASSERT_TRUE(decode_setpoint(Profile::fd, frames[0], node, decoded));
  EXPECT_EQ(node, 2);
  EXPECT_EQ(decoded, kSetpoint);
}

TEST(DriveProtocol, Cia402IsRpdo1AndWithFeedForwardRpdo2) {
  CanFrame frames[2];
  ASSERT_EQ(encode_setpoint(Profile::cia402, 6, kSetpoint, frames), 1);
  EXPECT_EQ(frames[0].id, 0x206u);
  EXPECT_EQ(frames[0].format, FrameFormat::classic);
  EXPECT_EQ(bytes_of(frames[0]), (std::vector<std::uint8_t>{0x04, 0x03, 0x02, 0x01, 0xFE, 0xFF, 0xFF, 0xFF}));
  ASSERT_EQ(encode_setpoint(Profile::cia402_ff, 6, kSetpoint, frames), 2);
  EXPECT_EQ(frames[1].id, 0x306u);
  EXPECT_EQ(bytes_of(frames[1]), (std::vector<std::uint8_t>{0xE8, 0x03, 0x00, 0x00, 0xC0, 0xBD, 0xF0, 0xFF}));
  std::uint8_t node = 0;
  DriveSetpoint decoded;
  ASSERT_TRUE(decode_setpoint(Profile::cia402_ff, frames[0], node, decoded));
  ASSERT_TRUE(decode_setpoint(Profile::cia402_ff, frames[1], node, decoded));
  EXPECT_EQ(node, 6);
  EXPECT_EQ(decoded, kSetpoint);
  // RPDO2 is not part of the plain cia402 profile, and an FD frame is not a classic PDO.
  EXPECT_FALSE(decode_setpoint(Profile::cia402, frames[1], node, decoded));
  CanFrame fd[2];
  (void)encode_setpoint(Profile::fd, 6, kSetpoint, fd);
  EXPECT_FALSE(decode_setpoint(Profile::cia402, fd[0], node, decoded));
  EXPECT_FALSE(decode_setpoint(Profile::fd, frames[0], node, decoded));
}

TEST(DriveProtocol, Tpdo1IsPositionStatusWordAndSyncCounter) {
  const CanFrame frame = encode_feedback(4, {.actual_position = -1, .statusword = 0x0237, .sync_counter = 17});
  EXPECT_EQ(frame.id, 0x184u);
  EXPECT_EQ(bytes_of(frame), (std::vector<std::uint8_t>{0xFF, 0xFF, 0xFF, 0xFF, 0x37, 0x02, 0x11}));
  std::uint8_t node = 0;
  DriveFeedback feedback;
  ASSERT_TRUE(decode_feedback(frame, node, feedback));
  EXPECT_EQ(node, 4);
  EXPECT_EQ(feedback, (DriveFeedback{-1, 0x0237, 17}));
  EXPECT_EQ(statusword::kFault, 0x0008);
  EXPECT_EQ(statusword::kOperating, 0x0007);
}

TEST(DriveProtocol, SdoWritesTpdo1TransmissionType) {
  const CanFrame request = encode_sdo_download(1, {.index = 0x1800, .subindex = 2, .value = 10});
  EXPECT_EQ(request.id, 0x601u);
  EXPECT_EQ(bytes_of(request), (std::vector<std::uint8_t>{0x2F, 0x00, 0x18, 0x02, 0x0A, 0x00, 0x00, 0x00}));
  const CanFrame confirmed = encode_sdo_response(1, {.index = 0x1800, .subindex = 2});
  EXPECT_EQ(confirmed.id, 0x581u);
  EXPECT_EQ(bytes_of(confirmed), (std::vector<std::uint8_t>{0x60, 0x00, 0x18, 0x02, 0x00, 0x00, 0x00, 0x00}));
  const CanFrame aborted =
      encode_sdo_response(1, {.index = 0x1800, .subindex = 2, .aborted = true, .abort_code = kSdoAbortValueRange});
  EXPECT_EQ(bytes_of(aborted), (std::vector<std::uint8_t>{0x80, 0x00, 0x18, 0x02, 0x30, 0x00, 0x09, 0x06}));
  std::uint8_t node = 0;
  SdoResponse response;
  ASSERT_TRUE(decode_sdo_response(aborted, node, response));
  EXPECT_TRUE(response.aborted);
  EXPECT_EQ(response.abort_code, kSdoAbortValueRange);
  SdoDownload download;
  ASSERT_TRUE(decode_sdo_download(request, node, download));
  EXPECT_EQ(download.index, 0x1800);
  EXPECT_EQ(download.value, 10);
}

TEST(DriveUnits, RoundsToTheNearestCountTiesAwayFromZero) {
  std::int32_t counts = 0;
  ASSERT_TRUE(to_counts(0.25, 2.0, counts));
  EXPECT_EQ(counts, 1);
  ASSERT_TRUE(to_counts(-0.25, 2.0, counts));
  EXPECT_EQ(counts, -1);
  ASSERT_TRUE(to_counts(1.2, 1000.0, counts));
  EXPECT_EQ(counts, 1200);
  ASSERT_TRUE(to_counts(-123.4564, 1000.0, counts));
  EXPECT_EQ(counts, -123456);
  ASSERT_TRUE(to_counts(2147483647.0, 1.0, counts));
  EXPECT_EQ(counts, std::numeric_limits<std::int32_t>::max());
  ASSERT_TRUE(to_counts(-2147483648.0, 1.0, counts));
  EXPECT_EQ(counts, std::numeric_limits<std::int32_t>::min());
  counts = 7;
  EXPECT_FALSE(to_counts(2147483647.6, 1.0, counts));
  EXPECT_FALSE(to_counts(3e6, 1000.0, counts));
  EXPECT_FALSE(to_counts(std::nan(""), 1000.0, counts));
  EXPECT_EQ(counts, 7);
}

TEST(DriveUnits, EveryDerivativeScalesByTheSameFactor) {
  DriveSetpoint setpoint;
  ASSERT_TRUE(to_drive_setpoint({.q = 90.0, .v = -12.5, .a = 0.0004, .j = 60.0}, 1000.0, setpoint));
  EXPECT_EQ(setpoint, (DriveSetpoint{90'000, -12'500, 0, 60'000}));
  EXPECT_FALSE(to_drive_setpoint({.q = 0.0, .v = 0.0, .a = 0.0, .j = 1e7}, 1000.0, setpoint));
  EXPECT_DOUBLE_EQ(from_counts(-12'500, 1000.0), -12.5);
}

}  // namespace
}  // namespace mqrbf::control
