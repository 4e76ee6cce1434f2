#pragma once
// The result of every fallible HAL call. Firmware has no exceptions, so a caller
// learns what went wrong only from this code; each value names one thing a caller
// would handle differently.

#include <cstdint>

namespace mqrbf::hal {

enum class Status : std::uint8_t {
  ok = 0,
  timeout,              // nothing arrived before the receive timeout
  tx_queue_full,        // the transmit queue stayed full through the whole back-off
  invalid_frame,        // identifier or length not valid for the frame's format
  fd_not_enabled,       // an FD frame on a bus that carries classic frames only
  bus_off,              // the controller is bus-off and cannot transmit
  link_down,            // the interface is administratively down
  no_such_interface,    // no network interface by that name
  not_a_can_interface,  // the interface exists but is not CAN
  no_kernel_support,    // the kernel has no SocketCAN (socket(PF_CAN) fails)
  permission_denied,
  io_error,             // any other operating-system error
};

constexpr const char* to_string(Status status) {
  switch (status) {
    case Status::ok: return "ok";
    case Status::timeout: return "timeout";
    case Status::tx_queue_full: return "transmit queue full";
    case Status::invalid_frame: return "invalid frame";
    case Status::fd_not_enabled: return "CAN FD not enabled on this bus";
    case Status::bus_off: return "bus-off";
    case Status::link_down: return "interface down";
    case Status::no_such_interface: return "no such network interface";
    case Status::not_a_can_interface: return "not a CAN interface";
    case Status::no_kernel_support: return "kernel has no SocketCAN support";
    case Status::permission_denied: return "permission denied";
    case Status::io_error: return "I/O error";
  }
  return "unknown status";
}

}  // namespace mqrbf::hal
