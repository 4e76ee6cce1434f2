#pragma once
// One CAN frame, classic or FD, as the controller and the drives exchange it.
// A plain aggregate so that a frame can be written as a designated initializer:
//   CanFrame{.id = 0x080, .size = 1, .data = {tick}}

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace mqrbf::hal {

inline constexpr std::size_t kClassicMaxPayload = 8;
inline constexpr std::size_t kFdMaxPayload = 64;
inline constexpr std::uint32_t kMaxStandardId = 0x7FF;
inline constexpr std::uint32_t kMaxExtendedId = 0x1FFF'FFFF;

enum class FrameFormat : std::uint8_t { classic, fd };

struct CanFrame {
  std::uint32_t id = 0;  // 11 bits, or 29 with extended_id
  std::uint8_t size = 0;  // payload bytes; an FD size must be one a DLC can encode
  std::array<std::uint8_t, kFdMaxPayload> data{};
  FrameFormat format = FrameFormat::classic;
  bool extended_id = false;
  bool bit_rate_switch = false;  // FD only: data phase at the data bit rate
  bool remote_request = false;   // classic only: RTR, no payload on the wire

  constexpr std::span<const std::uint8_t> payload() const { return {data.data(), size}; }

  // Bytes past `size` are not part of the frame and do not take part.
  friend constexpr bool operator==(const CanFrame& a, const CanFrame& b) {
    if (a.id != b.id || a.size != b.size || a.format != b.format || a.extended_id != b.extended_id ||
        a.bit_rate_switch != b.bit_rate_switch || a.remote_request != b.remote_request) {
      return false;
    }
    for (std::size_t i = 0; i < a.size && i < kFdMaxPayload; ++i) {
      if (a.data[i] != b.data[i]) {
        return false;
      }
    }
    return true;
  }
};

// FD payloads grow in steps above 8 bytes: 12, 16, 20, 24, 32, 48, 64 are the only
// lengths a DLC can say.
constexpr bool is_fd_payload_size(std::size_t size) {
  if (size <= kClassicMaxPayload) {
    return true;
  }
  switch (size) {
    case 12: case 16: case 20: case 24: case 32: case 48: case 64: return true;
    default: return false;
  }
}

// Smallest FD payload size that holds `size` bytes (the frame is padded up to it), or 0
// when even 64 bytes is too small.
constexpr std::size_t fd_padded_size(std::size_t size) {
  for (std::size_t candidate = size; candidate <= kFdMaxPayload; ++candidate) {
    if (is_fd_payload_size(candidate)) {
      return candidate;
    }
  }
  return 0;
}

constexpr bool is_valid(const CanFrame& frame) {
  const std::uint32_t max_id = frame.extended_id ? kMaxExtendedId : kMaxStandardId;
  if (frame.id > max_id) {
    return false;
  }
  if (frame.format == FrameFormat::classic) {
    return frame.size <= kClassicMaxPayload && !frame.bit_rate_switch;
  }
  return is_fd_payload_size(frame.size) && !frame.remote_request;
}

}  // namespace mqrbf::hal
