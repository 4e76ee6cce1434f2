#pragma once
// A clock that moves only when told to, for unit tests of code that sleeps to
// deadlines. sleep_until() jumps straight to the deadline, so a loop of a thousand
// ticks runs in microseconds and every instant it sees is exact.
//
// A sleep is also where a test gets control while the code under test runs to the end
// on its own: the sleep hook runs after each sleep, at the new time, and can play the
// drives on the other end of a MemoryBus (read what the loop sent, answer, fall silent).

#include <cstdint>

#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"

namespace mqrbf::hal::testing {

class ManualClock final : public Clock {
 public:
  // A plain function and a context pointer rather than a std::function: no heap.
  using SleepHook = void (*)(void* context, Nanoseconds now);

  constexpr explicit ManualClock(Nanoseconds start = 0) : now_(start) {}

  Nanoseconds now() const override { return now_; }

  Status sleep_until(Nanoseconds deadline) override {
    ++sleep_count_;
    if (deadline > now_) {
      now_ = deadline + oversleep_;
    }
    if (hook_ != nullptr) {
      hook_(hook_context_, now_);
    }
    return Status::ok;
  }

  constexpr void set_sleep_hook(SleepHook hook, void* context) {
    hook_ = hook;
    hook_context_ = context;
  }

  constexpr void advance(Nanoseconds by) { now_ += by; }

  // Every later sleep wakes this much after its deadline: a scheduler that is late,
  // for testing how the caller counts and survives late ticks.
  constexpr void set_oversleep(Nanoseconds late) { oversleep_ = late; }

  constexpr std::uint32_t sleep_count() const { return sleep_count_; }

 private:
  Nanoseconds now_;
  Nanoseconds oversleep_ = 0;
  std::uint32_t sleep_count_ = 0;
  SleepHook hook_ = nullptr;
  void* hook_context_ = nullptr;
};

}  // namespace mqrbf::hal::testing
