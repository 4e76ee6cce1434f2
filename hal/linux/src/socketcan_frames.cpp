#include "mqrbf/hal/linux/socketcan_frames.hpp"

#include <linux/can.h>
#include <linux/can/error.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace mqrbf::hal::linux_host {

std::size_t to_socketcan(const CanFrame& frame, canfd_frame& out) {
  out = canfd_frame{};
  out.can_id = frame.extended_id ? (frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG : frame.id & CAN_SFF_MASK;
  if (frame.remote_request) {
    out.can_id |= CAN_RTR_FLAG;
  }
  out.len = frame.size;
  std::copy_n(frame.data.begin(), frame.size, out.data);
  if (frame.format == FrameFormat::classic) {
    return CAN_MTU;
  }
  // CANFD_FDF marks an FD frame even when it carries 8 bytes or fewer.
  out.flags = static_cast<std::uint8_t>(CANFD_FDF | (frame.bit_rate_switch ? CANFD_BRS : 0));
  return CANFD_MTU;
}

bool from_socketcan(const canfd_frame& in, std::size_t bytes, CanFrame& frame) {
  const bool fd = bytes == CANFD_MTU;
  if (!fd && bytes != CAN_MTU) {
    return false;
  }
  const std::size_t max_payload = fd ? kFdMaxPayload : kClassicMaxPayload;
  if (in.len > max_payload) {
    return false;
  }
  frame = CanFrame{};
  frame.extended_id = (in.can_id & CAN_EFF_FLAG) != 0;
  frame.id = in.can_id & (frame.extended_id ? CAN_EFF_MASK : CAN_SFF_MASK);
  frame.remote_request = (in.can_id & CAN_RTR_FLAG) != 0;
  frame.format = fd ? FrameFormat::fd : FrameFormat::classic;
  frame.bit_rate_switch = fd && (in.flags & CANFD_BRS) != 0;
  frame.size = in.len;
  std::copy_n(in.data, in.len, frame.data.begin());
  return true;
}

void apply_error_frame(const canfd_frame& in, BusDiagnostics& diagnostics) {
  ++diagnostics.error_frames;
  const canid_t cls = in.can_id & CAN_ERR_MASK;

  if ((cls & CAN_ERR_CNT) != 0) {
    diagnostics.tx_error_counter = in.data[6];
    diagnostics.rx_error_counter = in.data[7];
  }
  if ((cls & CAN_ERR_CRTL) != 0) {
    const std::uint8_t crtl = in.data[1];
    if ((crtl & CAN_ERR_CRTL_RX_OVERFLOW) != 0) {
      ++diagnostics.rx_overflows;  // the controller lost a frame; how many is not said
    }
    // One report can name both directions; the worse one decides the state.
    if ((crtl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      diagnostics.state = BusState::error_passive;
    } else if ((crtl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      diagnostics.state = BusState::error_warning;
    } else if ((crtl & CAN_ERR_CRTL_ACTIVE) != 0) {
      diagnostics.state = BusState::error_active;
    }
  }
  // Bus-off and restart outrank a state change reported in the same frame.
  if ((cls & CAN_ERR_BUSOFF) != 0) {
    if (diagnostics.state != BusState::bus_off) {
      ++diagnostics.bus_off_count;
    }
    diagnostics.state = BusState::bus_off;
  }
  if ((cls & CAN_ERR_RESTARTED) != 0) {
    ++diagnostics.restart_count;
    diagnostics.state = BusState::error_active;
  }
}

}  // namespace mqrbf::hal::linux_host
