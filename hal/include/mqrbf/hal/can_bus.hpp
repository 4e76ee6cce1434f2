#pragma once
// The controller's view of a CAN bus: send a frame, wait for one, and know how healthy
// the bus is. The control loop talks to drives only through this interface, so the
// same loop runs over SocketCAN on Linux, over an in-memory bus in unit tests, and
// over a microcontroller's CAN peripheral.

#include <cstdint>

#include "mqrbf/hal/can_frame.hpp"
#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"

namespace mqrbf::hal {

// The ISO 11898-1 fault confinement states, from the transmit and receive error
// counters: warning at 96, passive at 128, bus-off when the transmit counter passes 255.
enum class BusState : std::uint8_t { error_active, error_warning, error_passive, bus_off };

constexpr const char* to_string(BusState state) {
  switch (state) {
    case BusState::error_active: return "error-active";
    case BusState::error_warning: return "error-warning";
    case BusState::error_passive: return "error-passive";
    case BusState::bus_off: return "bus-off";
  }
  return "unknown";
}

// What a bus has seen since it was opened. Counters only grow, so a caller that wants
// to know "did a bus-off happen since the last tick" compares two snapshots: a
// controller that restarts automatically may be error-active again by the time anyone
// looks at `state`.
struct BusDiagnostics {
  BusState state = BusState::error_active;
  std::uint8_t tx_error_counter = 0;
  std::uint8_t rx_error_counter = 0;
  std::uint32_t bus_off_count = 0;    // entries into bus-off
  std::uint32_t restart_count = 0;    // controller restarts after bus-off
  std::uint32_t error_frames = 0;     // error reports of any kind
  std::uint32_t tx_frames = 0;        // frames accepted for transmission
  std::uint32_t rx_frames = 0;        // data frames delivered by receive()
  std::uint32_t tx_backoffs = 0;      // waits for room in a full transmit queue
  std::uint32_t tx_queue_full = 0;    // sends that gave up after the whole back-off
  std::uint32_t rx_overflows = 0;     // frames dropped before receive() could read them;
                                      // SocketCAN tells with the next frame it delivers
};

class CanBus {
 public:
  // Queues `frame` for transmission. A full queue is waited out with a bounded
  // back-off (counted in tx_backoffs); if it stays full the frame is not sent and the
  // result is Status::tx_queue_full, never a silent drop.
  virtual Status send(const CanFrame& frame) = 0;

  // Waits up to `timeout` for a data frame and writes it to `frame`. Error reports are
  // consumed here too and show up in diagnostics(), not as frames. A zero timeout polls.
  virtual Status receive(CanFrame& frame, Nanoseconds timeout) = 0;

  virtual BusDiagnostics diagnostics() const = 0;

  // Whether FD frames can be sent and received on this bus.
  virtual bool fd_enabled() const = 0;

 protected:
  // Not virtual: nothing owns a bus through this interface, and a virtual destructor
  // would pull operator delete into firmware images that have no heap.
  ~CanBus() = default;
};

}  // namespace mqrbf::hal
