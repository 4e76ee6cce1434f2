#pragma once
// The bounded back-off every CanBus applies when its transmit queue is full. Shared so
// that the in-memory bus in unit tests refuses, retries and counts exactly as SocketCAN
// does, and so that the loop can budget the worst case into its period.

#include <cstdint>

#include "mqrbf/hal/can_bus.hpp"
#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"

namespace mqrbf::hal {

struct TxBackoff {
  std::uint8_t max_retries = 8;
  Nanoseconds first_delay = 10 * kNanosecondsPerMicrosecond;
  Nanoseconds max_delay = 200 * kNanosecondsPerMicrosecond;  // doubling stops here
};

// Wait before retry number `retry` (0 for the first retry).
constexpr Nanoseconds retry_delay(const TxBackoff& policy, int retry) {
  Nanoseconds delay = policy.first_delay;
  for (int i = 0; i < retry && delay < policy.max_delay; ++i) {
    delay *= 2;
  }
  return delay < policy.max_delay ? delay : policy.max_delay;
}

// The longest a send can take before it gives up: with the defaults 910 µs.
constexpr Nanoseconds worst_case_backoff(const TxBackoff& policy) {
  Nanoseconds total = 0;
  for (int retry = 0; retry < policy.max_retries; ++retry) {
    total += retry_delay(policy, retry);
  }
  return total;
}

// Calls attempt() until it returns something other than Status::tx_queue_full or the
// retries run out, calling wait(delay) between attempts, and counts both outcomes in
// `counters`. attempt: () -> Status. wait: (Nanoseconds) -> void.
template <typename Attempt, typename Wait>
Status send_with_backoff(const TxBackoff& policy, BusDiagnostics& counters, Attempt&& attempt, Wait&& wait) {
  for (int retry = 0;; ++retry) {
    const Status status = attempt();
    if (status == Status::ok) {
      ++counters.tx_frames;
      return status;
    }
    if (status != Status::tx_queue_full) {
      return status;
    }
    if (retry >= policy.max_retries) {
      ++counters.tx_queue_full;
      return status;
    }
    ++counters.tx_backoffs;
    wait(retry_delay(policy, retry));
  }
}

}  // namespace mqrbf::hal
