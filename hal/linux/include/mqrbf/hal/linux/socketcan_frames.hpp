#pragma once
// Translation between CanFrame and the kernel's struct can_frame / canfd_frame, and
// the decoding of SocketCAN error frames (linux/can/error.h) into bus diagnostics.
// Pure functions, so they are unit-tested on a kernel without CAN.

#include <cstddef>

#include <linux/can.h>

#include "mqrbf/hal/can_bus.hpp"
#include "mqrbf/hal/can_frame.hpp"

namespace mqrbf::hal::linux_host {

// Fills `out` for write(2) and returns the byte count to write: CAN_MTU for a classic
// frame (the first 16 bytes of a canfd_frame are a struct can_frame), CANFD_MTU for FD.
// The frame must be valid (is_valid).
std::size_t to_socketcan(const CanFrame& frame, canfd_frame& out);

// Reads a frame of `bytes` (CAN_MTU or CANFD_MTU) as read(2) returned it. False for any
// other size; error frames are not data frames and go to apply_error_frame instead.
bool from_socketcan(const canfd_frame& in, std::size_t bytes, CanFrame& frame);

constexpr bool is_error_frame(const canfd_frame& in) { return (in.can_id & CAN_ERR_FLAG) != 0; }

// Updates state, counters and error counts from one error frame.
void apply_error_frame(const canfd_frame& in, BusDiagnostics& diagnostics);

}  // namespace mqrbf::hal::linux_host
