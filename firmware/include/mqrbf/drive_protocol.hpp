#pragma once
// The CANopen-style drive protocol between the controller and its joint drives, as
// docs/can-protocol.md specifies it: identifiers, byte layouts, the SYNC counter. Each
// encoder here is the only place that writes its frame and each decoder the only place
// that reads it; the control loop and the simulated drives both use them, and the unit
// tests check them byte for byte against the document.
//
// Every multi-byte field is little-endian (CANopen's byte order). Payloads are plain
// integers in drive units; drive_units.hpp turns plan units into them.

#include <cstdint>

#include "mqrbf/hal/can_frame.hpp"

namespace mqrbf::control {

// Node-ids 1…127 (CiA 301). COB-IDs are a function code plus the node-id.
inline constexpr std::uint8_t kMinNodeId = 1;
inline constexpr std::uint8_t kMaxNodeId = 127;

namespace cob {
inline constexpr std::uint32_t kNmt = 0x000;
inline constexpr std::uint32_t kSync = 0x080;
inline constexpr std::uint32_t kTpdo1 = 0x180;  // drive → controller: actual position, status word
inline constexpr std::uint32_t kRpdo1 = 0x200;  // controller → drive: position, velocity (or all four, FD)
inline constexpr std::uint32_t kRpdo2 = 0x300;  // controller → drive: acceleration, jerk feed-forward
inline constexpr std::uint32_t kSdoResponse = 0x580;
inline constexpr std::uint32_t kSdoRequest = 0x600;
inline constexpr std::uint32_t kHeartbeat = 0x700;
}  // namespace cob

constexpr bool is_node_id(std::uint32_t node) { return node >= kMinNodeId && node <= kMaxNodeId; }

// The node a frame with function code `base` came from, or 0 when it is not one.
constexpr std::uint8_t node_of(const hal::CanFrame& frame, std::uint32_t base) {
  if (frame.extended_id || frame.id <= base || frame.id > base + kMaxNodeId) {
    return 0;
  }
  return static_cast<std::uint8_t>(frame.id - base);
}

// How the setpoints of one tick travel.
enum class Profile : std::uint8_t {
  cia402,     // RPDO1: position + velocity offset (one classic 8-byte frame per drive)
  cia402_ff,  // RPDO1 and RPDO2: + acceleration and jerk feed-forward (two frames)
  fd,         // one CAN FD frame (16 bytes, bit-rate switch) with all four
};

constexpr const char* to_string(Profile profile) {
  switch (profile) {
    case Profile::cia402: return "cia402";
    case Profile::cia402_ff: return "cia402-ff";
    case Profile::fd: return "fd";
  }
  return "unknown";
}

// ---- NMT (0x000): [command, node-id]; node-id 0 addresses every node. ----
enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};
hal::CanFrame encode_nmt(NmtCommand command, std::uint8_t node);
bool decode_nmt(const hal::CanFrame& frame, NmtCommand& command, std::uint8_t& node);

// ---- Heartbeat (0x700 + node): [NMT state]. A boot-up message is state 0. ----
enum class NmtState : std::uint8_t {
  boot_up = 0x00,
  stopped = 0x04,
  operational = 0x05,
  pre_operational = 0x7F,
};
constexpr const char* to_string(NmtState state) {
  switch (state) {
    case NmtState::boot_up: return "boot-up";
    case NmtState::stopped: return "stopped";
    case NmtState::operational: return "operational";
    case NmtState::pre_operational: return "pre-operational";
  }
  return "unknown";
}
hal::CanFrame encode_heartbeat(std::uint8_t node, NmtState state);
bool decode_heartbeat(const hal::CanFrame& frame, std::uint8_t& node, NmtState& state);

// ---- SYNC (0x080): [counter]. ----
// The counter runs 1, 2, …, kSyncCounterOverflow, 1, … (CiA 301's synchronous counter
// overflow value 240): SYNC k carries counter_of_tick(k). A drive that sees a gap knows
// a SYNC was lost; a log that records the counter knows which tick a setpoint is for.
inline constexpr std::uint8_t kSyncCounterOverflow = 240;
constexpr std::uint8_t sync_counter_of_tick(std::uint32_t tick) {
  return static_cast<std::uint8_t>(tick % kSyncCounterOverflow + 1);
}
// The counter that follows `counter`.
constexpr std::uint8_t next_sync_counter(std::uint8_t counter) {
  return counter >= kSyncCounterOverflow ? 1 : static_cast<std::uint8_t>(counter + 1);
}
hal::CanFrame encode_sync(std::uint8_t counter);
bool decode_sync(const hal::CanFrame& frame, std::uint8_t& counter);

// ---- Setpoints of one drive for one tick, in drive counts (drive_units.hpp). ----
struct DriveSetpoint {
  std::int32_t position = 0;      // counts                0x607A target position
  std::int32_t velocity = 0;      // counts/s              0x60B1 velocity offset
  std::int32_t acceleration = 0;  // counts/s²             0x2101 (manufacturer-specific)
  std::int32_t jerk = 0;          // counts/s³             0x2102 (manufacturer-specific)

  friend constexpr bool operator==(const DriveSetpoint&, const DriveSetpoint&) = default;
};

inline constexpr std::uint8_t kFdSetpointSize = 16;

// The frames of `profile` for one drive: writes frames_per_drive(profile) frames to `out`.
constexpr std::uint8_t frames_per_drive(Profile profile) { return profile == Profile::cia402_ff ? 2 : 1; }
std::uint8_t encode_setpoint(Profile profile, std::uint8_t node, const DriveSetpoint& setpoint, hal::CanFrame* out);

// Decodes one setpoint frame into the fields it carries (RPDO1: position, velocity;
// RPDO2: acceleration, jerk; FD: all four), leaving the others. False for a frame that
// is not a setpoint frame of that profile.
bool decode_setpoint(Profile profile, const hal::CanFrame& frame, std::uint8_t& node, DriveSetpoint& setpoint);

// ---- TPDO1 (0x180 + node): actual position, status word, the SYNC counter answered. ----
// Status word bits (CiA 402 0x6041) the controller watches.
namespace statusword {
inline constexpr std::uint16_t kReadyToSwitchOn = 1u << 0;
inline constexpr std::uint16_t kSwitchedOn = 1u << 1;
inline constexpr std::uint16_t kOperationEnabled = 1u << 2;
inline constexpr std::uint16_t kFault = 1u << 3;
inline constexpr std::uint16_t kTargetReached = 1u << 10;
// "Operation enabled": what a drive that follows setpoints reports.
inline constexpr std::uint16_t kOperating = kReadyToSwitchOn | kSwitchedOn | kOperationEnabled;
}  // namespace statusword

struct DriveFeedback {
  std::int32_t actual_position = 0;  // counts, 0x6064, sampled at the SYNC
  std::uint16_t statusword = 0;      // 0x6041
  std::uint8_t sync_counter = 0;     // the counter of the SYNC this answers

  friend constexpr bool operator==(const DriveFeedback&, const DriveFeedback&) = default;
};
inline constexpr std::uint8_t kTpdo1Size = 7;
hal::CanFrame encode_feedback(std::uint8_t node, const DriveFeedback& feedback);
bool decode_feedback(const hal::CanFrame& frame, std::uint8_t& node, DriveFeedback& feedback);

// ---- SDO (0x600 + node request, 0x580 + node response): the one expedited download
// the controller makes in pre-operational, TPDO1's transmission type (0x1800 sub 2):
// N = 1…240 sends TPDO1 after every N-th SYNC. ----
inline constexpr std::uint16_t kTpdo1CommunicationIndex = 0x1800;
inline constexpr std::uint8_t kTransmissionTypeSubindex = 2;
inline constexpr std::uint8_t kMaxTransmissionType = 240;

struct SdoDownload {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t value = 0;  // one byte: all the controller writes
};
hal::CanFrame encode_sdo_download(std::uint8_t node, const SdoDownload& request);
bool decode_sdo_download(const hal::CanFrame& frame, std::uint8_t& node, SdoDownload& request);

// The drive's answer: confirmed (command 0x60) or aborted (0x80 with an abort code).
struct SdoResponse {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  bool aborted = false;
  std::uint32_t abort_code = 0;
};
inline constexpr std::uint32_t kSdoAbortValueRange = 0x0609'0030;  // value of parameter out of range
inline constexpr std::uint32_t kSdoAbortNoObject = 0x0602'0000;    // object does not exist
hal::CanFrame encode_sdo_response(std::uint8_t node, const SdoResponse& response);
bool decode_sdo_response(const hal::CanFrame& frame, std::uint8_t& node, SdoResponse& response);

}  // namespace mqrbf::control
