#pragma once
// CLOCK_MONOTONIC for a Linux controller, sleeping to absolute deadlines, and the
// real-time setup (SCHED_FIFO, mlockall) that makes those deadlines hold under load.

#include <ctime>
#include <string>

#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"

namespace mqrbf::hal::linux_host {

Nanoseconds monotonic_now();

constexpr timespec to_timespec(Nanoseconds t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / kNanosecondsPerSecond);
  ts.tv_nsec = static_cast<long>(t % kNanosecondsPerSecond);
  return ts;
}

class PosixClock final : public Clock {
 public:
  Nanoseconds now() const override { return monotonic_now(); }

  // clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME): a signal that interrupts the sleep
  // is answered by sleeping again to the same deadline, so an interruption costs
  // nothing, unlike a relative sleep that would have to recompute the remainder.
  Status sleep_until(Nanoseconds deadline) override;
};

struct RealtimeRequest {
  bool fifo_scheduling = true;
  int fifo_priority = 80;  // below the kernel's threaded interrupt handlers (50–99 spread)
  bool lock_memory = true;
};

// What took effect. Refusals are normal for an unprivileged run (no CAP_SYS_NICE,
// small RLIMIT_MEMLOCK); the loop still runs, with more jitter, and says so.
struct RealtimeSetup {
  bool fifo_scheduling = false;
  int fifo_errno = 0;  // why SCHED_FIFO was refused, 0 if not requested or granted
  bool memory_locked = false;  // as /proc/self/status's VmLck says, not as mlockall claims
  int lock_errno = 0;          // why mlockall was refused
};

// SCHED_FIFO for the calling thread; mlockall(MCL_CURRENT | MCL_FUTURE) for the process,
// so that no page fault stalls a tick.
RealtimeSetup request_realtime(const RealtimeRequest& request);

// VmLck from /proc/self/status: memory this process has locked, -1 if unknown.
long locked_memory_kib();

// One line for a run summary: "SCHED_FIFO priority 80, memory locked" or the refusals.
std::string describe(const RealtimeSetup& setup, const RealtimeRequest& request);

}  // namespace mqrbf::hal::linux_host
