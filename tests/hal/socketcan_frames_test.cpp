// The kernel's frame layout and error-frame encoding, checked against the byte offsets
// and bit values of linux/can.h and linux/can/error.h written out here as numbers, so
// that a wrong constant in the translation cannot hide behind the same constant here.

#include "mqrbf/hal/linux/socketcan_frames.hpp"

#include <linux/can.h>

#include <cstdint>
#include <cstring>

#include <gtest/gtest.h>

namespace mqrbf::hal::linux_host {
namespace {

std::uint32_t le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

struct Wire {
  std::size_t bytes;
  std::uint8_t raw[72];
};

Wire encode(const CanFrame& frame) {
  canfd_frame out{};
  Wire wire{to_socketcan(frame, out), {}};
  std::memcpy(wire.raw, &out, sizeof wire.raw);
  return wire;
}

TEST(SocketCanFrames, ClassicFrameIsSixteenBytesWithDataAtOffsetEight) {
  const Wire wire = encode(CanFrame{.id = 0x201, .size = 3, .data = {0xAA, 0xBB, 0xCC}});
  ASSERT_EQ(wire.bytes, 16u);
  EXPECT_EQ(le32(wire.raw), 0x201u);
  EXPECT_EQ(wire.raw[4], 3);  // len
  EXPECT_EQ(wire.raw[8], 0xAA);
  EXPECT_EQ(wire.raw[10], 0xCC);
}

TEST(SocketCanFrames, FdFrameIsSeventyTwoBytesWithFdfAndBrsFlags) {
  CanFrame frame{.id = 0x1234567, .size = 48, .format = FrameFormat::fd, .extended_id = true,
                 .bit_rate_switch = true};
  frame.data[47] = 0x5A;
  const Wire wire = encode(frame);
  ASSERT_EQ(wire.bytes, 72u);
  EXPECT_EQ(le32(wire.raw), 0x1234567u | 0x8000'0000u);  // CAN_EFF_FLAG is bit 31
  EXPECT_EQ(wire.raw[4], 48);
  EXPECT_EQ(wire.raw[5], 0x01 | 0x04);  // CANFD_BRS | CANFD_FDF
  EXPECT_EQ(wire.raw[8 + 47], 0x5A);
}

TEST(SocketCanFrames, RemoteRequestSetsBitThirty) {
  const Wire wire = encode(CanFrame{.id = 0x701, .remote_request = true});
  EXPECT_EQ(le32(wire.raw), 0x701u | 0x4000'0000u);
}

TEST(SocketCanFrames, DecodingInvertsEncoding) {
  CanFrame fd{.id = 0x301, .size = 12, .format = FrameFormat::fd, .bit_rate_switch = true};
  for (std::uint8_t i = 0; i < 12; ++i) {
    fd.data[i] = static_cast<std::uint8_t>(0xF0 + i);
  }
  const CanFrame frames[] = {
      CanFrame{.id = 0x080, .size = 1, .data = {9}},
      CanFrame{.id = 0x1FFF'FFFF, .size = 8, .data = {1, 2, 3, 4, 5, 6, 7, 8}, .extended_id = true},
      CanFrame{.id = 0x701, .remote_request = true},
      fd,
  };
  for (const CanFrame& frame : frames) {
    canfd_frame raw{};
    const std::size_t bytes = to_socketcan(frame, raw);
    CanFrame decoded;
    ASSERT_TRUE(from_socketcan(raw, bytes, decoded));
    EXPECT_EQ(decoded, frame) << "id " << frame.id;
  }
}

TEST(SocketCanFrames, OddSizesAndOversizeLengthsAreRejected) {
  canfd_frame raw{};
  CanFrame decoded;
  EXPECT_FALSE(from_socketcan(raw, 15, decoded));
  EXPECT_FALSE(from_socketcan(raw, 64, decoded));
  raw.len = 9;
  EXPECT_FALSE(from_socketcan(raw, 16, decoded));
  EXPECT_TRUE(from_socketcan(raw, 72, decoded));
}

// Error frames: CAN_ERR_FLAG 0x20000000; classes CAN_ERR_CRTL 0x4, CAN_ERR_BUSOFF 0x40,
// CAN_ERR_RESTARTED 0x100, CAN_ERR_CNT 0x200; data[1] controller status: RX_OVERFLOW
// 0x01, RX_WARNING 0x04, TX_WARNING 0x08, RX_PASSIVE 0x10, TX_PASSIVE 0x20, ACTIVE 0x40;
// data[6], data[7] the transmit and receive error counters.
canfd_frame error_frame(std::uint32_t classes, std::uint8_t controller = 0, std::uint8_t tec = 0,
                        std::uint8_t rec = 0) {
  canfd_frame frame{};
  frame.can_id = 0x2000'0000u | classes;
  frame.len = 8;
  frame.data[1] = controller;
  frame.data[6] = tec;
  frame.data[7] = rec;
  return frame;
}

TEST(SocketCanFrames, ErrorFramesAreRecognised) {
  EXPECT_TRUE(is_error_frame(error_frame(0x40)));
  canfd_frame data{};
  data.can_id = 0x201;
  EXPECT_FALSE(is_error_frame(data));
}

TEST(SocketCanFrames, ControllerReportsMoveTheStateAndCounters) {
  BusDiagnostics d;
  apply_error_frame(error_frame(0x4 | 0x200, 0x08, 97, 3), d);
  EXPECT_EQ(d.state, BusState::error_warning);
  EXPECT_EQ(d.tx_error_counter, 97);
  EXPECT_EQ(d.rx_error_counter, 3);

  apply_error_frame(error_frame(0x4 | 0x200, 0x20 | 0x04, 130, 100), d);
  EXPECT_EQ(d.state, BusState::error_passive) << "passive outranks warning in the same report";
  EXPECT_EQ(d.tx_error_counter, 130);

  apply_error_frame(error_frame(0x4, 0x40, 1, 1), d);  // no CAN_ERR_CNT: counters untouched
  EXPECT_EQ(d.state, BusState::error_active);
  EXPECT_EQ(d.tx_error_counter, 130);

  apply_error_frame(error_frame(0x4, 0x01), d);
  EXPECT_EQ(d.rx_overflows, 1u);
  EXPECT_EQ(d.error_frames, 4u);
}

TEST(SocketCanFrames, BusOffAndRestartAreCountedOnce) {
  BusDiagnostics d;
  apply_error_frame(error_frame(0x40), d);
  apply_error_frame(error_frame(0x40), d);
  EXPECT_EQ(d.state, BusState::bus_off);
  EXPECT_EQ(d.bus_off_count, 1u);
  apply_error_frame(error_frame(0x100), d);
  EXPECT_EQ(d.state, BusState::error_active);
  EXPECT_EQ(d.restart_count, 1u);
  apply_error_frame(error_frame(0x40), d);
  EXPECT_EQ(d.bus_off_count, 2u);
}

}  // namespace
}  // namespace mqrbf::hal::linux_host
