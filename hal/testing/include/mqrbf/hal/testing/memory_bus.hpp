#pragma once
// Two CanBus endpoints joined by a wire in memory: what one sends, the other receives,
// in order. The code under test holds one endpoint; the test holds the other and plays
// the drives (or just reads what was sent). Single-threaded: receive() never blocks,
// it reports a timeout at once when nothing is queued.
//
// Each endpoint's receive queue has a fixed capacity. When the receiving side has not
// drained it, the sender's transmit queue is full: send() backs off and gives up with
// Status::tx_queue_full exactly as SocketCanBus does (the same TxBackoff code), so
// back-pressure handling is testable without a kernel. refuse_sends() makes the queue
// look full for a number of attempts, to test a back-off that succeeds.

#include <array>
#include <cstddef>
#include <cstdint>

#include "mqrbf/hal/can_bus.hpp"
#include "mqrbf/hal/can_frame.hpp"
#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"
#include "mqrbf/hal/tx_backoff.hpp"

namespace mqrbf::hal::testing {

template <std::size_t QueueCapacity = 64>
class MemoryBus {
 public:
  static_assert(QueueCapacity > 0);

  class Endpoint final : public CanBus {
   public:
    Status send(const CanFrame& frame) override {
      if (!is_valid(frame)) {
        return Status::invalid_frame;
      }
      if (frame.format == FrameFormat::fd && !fd_enabled()) {
        return Status::fd_not_enabled;
      }
      if (diagnostics_.state == BusState::bus_off) {
        return Status::bus_off;
      }
      // Nothing drains the peer's queue while we wait (one thread), so waiting is a no-op.
      return send_with_backoff(backoff_, diagnostics_, [&] { return try_deliver(frame); },
                               [](Nanoseconds) {});
    }

    Status receive(CanFrame& frame, Nanoseconds /*timeout*/) override {
      if (count_ == 0) {
        return Status::timeout;
      }
      frame = queue_[head_];
      head_ = (head_ + 1) % QueueCapacity;
      --count_;
      ++diagnostics_.rx_frames;
      return Status::ok;
    }

    BusDiagnostics diagnostics() const override { return diagnostics_; }

    bool fd_enabled() const override { return owner_->fd_enabled_; }

    // Frames waiting for this endpoint's receive().
    std::size_t pending() const { return count_; }

    // The next `attempts` send attempts on this endpoint find the transmit queue full.
    void refuse_sends(std::uint32_t attempts) { refusals_left_ = attempts; }

    void set_backoff(const TxBackoff& policy) { backoff_ = policy; }

    // Simulates the controller reporting an error state change, as an error frame would.
    void report_bus_state(BusState state, std::uint8_t tx_errors = 0, std::uint8_t rx_errors = 0) {
      if (state == BusState::bus_off && diagnostics_.state != BusState::bus_off) {
        ++diagnostics_.bus_off_count;
      }
      diagnostics_.state = state;
      diagnostics_.tx_error_counter = tx_errors;
      diagnostics_.rx_error_counter = rx_errors;
      ++diagnostics_.error_frames;
    }

    // Simulates the controller restarting after bus-off.
    void report_restart() {
      diagnostics_.state = BusState::error_active;
      diagnostics_.tx_error_counter = 0;
      diagnostics_.rx_error_counter = 0;
      ++diagnostics_.restart_count;
      ++diagnostics_.error_frames;
    }

   private:
    friend class MemoryBus;

    Endpoint() = default;

    Status try_deliver(const CanFrame& frame) {
      if (refusals_left_ > 0) {
        --refusals_left_;
        return Status::tx_queue_full;
      }
      return peer_->enqueue(frame);
    }

    Status enqueue(const CanFrame& frame) {
      if (count_ == QueueCapacity) {
        return Status::tx_queue_full;
      }
      queue_[(head_ + count_) % QueueCapacity] = frame;
      ++count_;
      return Status::ok;
    }

    const MemoryBus* owner_ = nullptr;
    Endpoint* peer_ = nullptr;
    std::array<CanFrame, QueueCapacity> queue_{};
    std::size_t head_ = 0;
    std::size_t count_ = 0;
    std::uint32_t refusals_left_ = 0;
    TxBackoff backoff_{};
    BusDiagnostics diagnostics_{};
  };

  // fd_enabled: whether FD frames may travel, like a SocketCAN interface with MTU 72.
  explicit MemoryBus(bool fd_enabled = true) : fd_enabled_(fd_enabled) {
    a_.owner_ = this;
    b_.owner_ = this;
    a_.peer_ = &b_;
    b_.peer_ = &a_;
  }

  // The endpoints point at each other and at this bus.
  MemoryBus(const MemoryBus&) = delete;
  MemoryBus& operator=(const MemoryBus&) = delete;

  Endpoint& a() { return a_; }
  Endpoint& b() { return b_; }

 private:
  bool fd_enabled_;
  Endpoint a_;
  Endpoint b_;
};

}  // namespace mqrbf::hal::testing
