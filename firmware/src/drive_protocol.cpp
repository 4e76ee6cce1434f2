#include "mqrbf/drive_protocol.hpp"

#include <cstddef>
#include <cstdint>

namespace mqrbf::control {
namespace {

using hal::CanFrame;
using hal::FrameFormat;

void put_u16(CanFrame& frame, std::size_t at, std::uint16_t value) {
  frame.data[at] = static_cast<std::uint8_t>(value);
  frame.data[at + 1] = static_cast<std::uint8_t>(value >> 8);
}

void put_u32(CanFrame& frame, std::size_t at, std::uint32_t value) {
  for (std::size_t i = 0; i < 4; ++i) {
    frame.data[at + i] = static_cast<std::uint8_t>(value >> (8 * i));
  }
}

void put_i32(CanFrame& frame, std::size_t at, std::int32_t value) { put_u32(frame, at, static_cast<std::uint32_t>(value)); }

std::uint16_t get_u16(const CanFrame& frame, std::size_t at) {
  return static_cast<std::uint16_t>(frame.data[at] | (frame.data[at + 1] << 8));
}

std::uint32_t get_u32(const CanFrame& frame, std::size_t at) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    value |= static_cast<std::uint32_t>(frame.data[at + i]) << (8 * i);
  }
  return value;
}

// Two's complement without implementation-defined conversion.
std::int32_t get_i32(const CanFrame& frame, std::size_t at) {
  const std::uint32_t raw = get_u32(frame, at);
  return raw <= 0x7FFF'FFFFu ? static_cast<std::int32_t>(raw)
                             : -static_cast<std::int32_t>(~raw) - 1;
}

// A classic data frame with an 11-bit identifier: what every frame here is but the FD setpoint.
bool is_classic(const CanFrame& frame, std::uint8_t size) {
  return frame.format == FrameFormat::classic && !frame.extended_id && !frame.remote_request && frame.size == size;
}

CanFrame classic(std::uint32_t id, std::uint8_t size) { return CanFrame{.id = id, .size = size}; }

// SDO command specifiers (CiA 301): initiate download request, expedited, size indicated, 1 byte.
constexpr std::uint8_t kSdoDownloadOneByte = 0x2F;
constexpr std::uint8_t kSdoDownloadConfirmed = 0x60;
constexpr std::uint8_t kSdoAbort = 0x80;

}  // namespace

CanFrame encode_nmt(NmtCommand command, std::uint8_t node) {
  CanFrame frame = classic(cob::kNmt, 2);
  frame.data[0] = static_cast<std::uint8_t>(command);
  frame.data[1] = node;
  return frame;
}

bool decode_nmt(const CanFrame& frame, NmtCommand& command, std::uint8_t& node) {
  if (frame.id != cob::kNmt || !is_classic(frame, 2)) {
    return false;
  }
  switch (frame.data[0]) {
    case 0x01: case 0x02: case 0x80: case 0x81: case 0x82: break;
    default: return false;
  }
  command = static_cast<NmtCommand>(frame.data[0]);
  node = frame.data[1];
  return true;
}

CanFrame encode_heartbeat(std::uint8_t node, NmtState state) {
  CanFrame frame = classic(cob::kHeartbeat + node, 1);
  frame.data[0] = static_cast<std::uint8_t>(state);
  return frame;
}

bool decode_heartbeat(const CanFrame& frame, std::uint8_t& node, NmtState& state) {
  const std::uint8_t from = node_of(frame, cob::kHeartbeat);
  if (from == 0 || !is_classic(frame, 1)) {
    return false;
  }
  // Bit 7 is CiA 301's toggle bit of node guarding; heartbeats send it as 0.
  switch (frame.data[0]) {
    case 0x00: case 0x04: case 0x05: case 0x7F: break;
    default: return false;
  }
  node = from;
  state = static_cast<NmtState>(frame.data[0]);
  return true;
}

CanFrame encode_sync(std::uint8_t counter) {
  CanFrame frame = classic(cob::kSync, 1);
  frame.data[0] = counter;
  return frame;
}

bool decode_sync(const CanFrame& frame, std::uint8_t& counter) {
  if (frame.id != cob::kSync || !is_classic(frame, 1) || frame.data[0] < 1 || frame.data[0] > kSyncCounterOverflow) {
    return false;
  }
  counter = frame.data[0];
  return true;
}

std::uint8_t encode_setpoint(Profile profile, std::uint8_t node, const DriveSetpoint& setpoint, CanFrame* out) {
  if (profile == Profile::fd) {
    CanFrame frame{.id = cob::kRpdo1 + node, .size = kFdSetpointSize, .format = FrameFormat::fd,
                   .bit_rate_switch = true};
    put_i32(frame, 0, setpoint.position);
    put_i32(frame, 4, setpoint.velocity);
    put_i32(frame, 8, setpoint.acceleration);
    put_i32(frame, 12, setpoint.jerk);
    out[0] = frame;
    return 1;
  }
  CanFrame rpdo1 = classic(cob::kRpdo1 + node, 8);
  put_i32(rpdo1, 0, setpoint.position);
  put_i32(rpdo1, 4, setpoint.velocity);
  out[0] = rpdo1;
  if (profile == Profile::cia402) {
    return 1;
  }
  CanFrame rpdo2 = classic(cob::kRpdo2 + node, 8);
  put_i32(rpdo2, 0, setpoint.acceleration);
  put_i32(rpdo2, 4, setpoint.jerk);
  out[1] = rpdo2;
  return 2;
}

bool decode_setpoint(Profile profile, const CanFrame& frame, std::uint8_t& node, DriveSetpoint& setpoint) {
  if (profile == Profile::fd) {
    const std::uint8_t from = node_of(frame, cob::kRpdo1);
    if (from == 0 || frame.format != FrameFormat::fd || frame.extended_id || frame.size != kFdSetpointSize) {
      return false;
    }
    node = from;
    setpoint.position = get_i32(frame, 0);
    setpoint.velocity = get_i32(frame, 4);
    setpoint.acceleration = get_i32(frame, 8);
    setpoint.jerk = get_i32(frame, 12);
    return true;
  }
  if (!is_classic(frame, 8)) {
    return false;
  }
  if (const std::uint8_t from = node_of(frame, cob::kRpdo1); from != 0) {
    node = from;
    setpoint.position = get_i32(frame, 0);
    setpoint.velocity = get_i32(frame, 4);
    return true;
  }
  if (const std::uint8_t from = node_of(frame, cob::kRpdo2); from != 0 && profile == Profile::cia402_ff) {
    node = from;
    setpoint.acceleration = get_i32(frame, 0);
    setpoint.jerk = get_i32(frame, 4);
    return true;
  }
  return false;
}

CanFrame encode_feedback(std::uint8_t node, const DriveFeedback& feedback) {
  CanFrame frame = classic(cob::kTpdo1 + node, kTpdo1Size);
  put_i32(frame, 0, feedback.actual_position);
  put_u16(frame, 4, feedback.statusword);
  frame.data[6] = feedback.sync_counter;
  return frame;
}

bool decode_feedback(const CanFrame& frame, std::uint8_t& node, DriveFeedback& feedback) {
  const std::uint8_t from = node_of(frame, cob::kTpdo1);
  if (from == 0 || !is_classic(frame, kTpdo1Size)) {
    return false;
  }
  node = from;
  feedback.actual_position = get_i32(frame, 0);
  feedback.statusword = get_u16(frame, 4);
  feedback.sync_counter = frame.data[6];
  return true;
}

CanFrame encode_sdo_download(std::uint8_t node, const SdoDownload& request) {
  CanFrame frame = classic(cob::kSdoRequest + node, 8);
  frame.data[0] = kSdoDownloadOneByte;
  put_u16(frame, 1, request.index);
  frame.data[3] = request.subindex;
  frame.data[4] = request.value;
  return frame;
}

bool decode_sdo_download(const CanFrame& frame, std::uint8_t& node, SdoDownload& request) {
  const std::uint8_t from = node_of(frame, cob::kSdoRequest);
  if (from == 0 || !is_classic(frame, 8) || frame.data[0] != kSdoDownloadOneByte) {
    return false;
  }
  node = from;
  request.index = get_u16(frame, 1);
  request.subindex = frame.data[3];
  request.value = frame.data[4];
  return true;
}

CanFrame encode_sdo_response(std::uint8_t node, const SdoResponse& response) {
  CanFrame frame = classic(cob::kSdoResponse + node, 8);
  frame.data[0] = response.aborted ? kSdoAbort : kSdoDownloadConfirmed;
  put_u16(frame, 1, response.index);
  frame.data[3] = response.subindex;
  put_u32(frame, 4, response.aborted ? response.abort_code : 0);
  return frame;
}

bool decode_sdo_response(const CanFrame& frame, std::uint8_t& node, SdoResponse& response) {
  const std::uint8_t from = node_of(frame, cob::kSdoResponse);
  if (from == 0 || !is_classic(frame, 8) ||
      (frame.data[0] != kSdoDownloadConfirmed && frame.data[0] != kSdoAbort)) {
    return false;
  }
  node = from;
  response.index = get_u16(frame, 1);
  response.subindex = frame.data[3];
  response.aborted = frame.data[0] == kSdoAbort;
  response.abort_code = response.aborted ? get_u32(frame, 4) : 0;
  return true;
}

}  // namespace mqrbf::control
