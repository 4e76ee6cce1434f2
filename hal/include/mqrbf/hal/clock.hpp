#pragma once
// Monotonic time for the control loop. Instants are nanoseconds since an unspecified
// epoch; a 64-bit count lasts 292 years, so the loop computes deadlines by plain
// addition (start + tick · period) and never accumulates sleep durations, which
// would let the error of each sleep add up.

#include <cstdint>

#include "mqrbf/hal/status.hpp"

namespace mqrbf::hal {

using Nanoseconds = std::int64_t;

inline constexpr Nanoseconds kNanosecondsPerMicrosecond = 1'000;
inline constexpr Nanoseconds kNanosecondsPerMillisecond = 1'000'000;
inline constexpr Nanoseconds kNanosecondsPerSecond = 1'000'000'000;

class Clock {
 public:
  virtual Nanoseconds now() const = 0;

  // Returns once now() ≥ deadline; at once when the deadline has passed already.
  virtual Status sleep_until(Nanoseconds deadline) = 0;

 protected:
  ~Clock() = default;  // not virtual, for the same reason as CanBus's
};

}  // namespace mqrbf::hal
