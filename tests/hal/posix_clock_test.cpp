#include "mqrbf/hal/linux/posix_clock.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <ctime>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace mqrbf::hal::linux_host {
namespace {

// Read directly, not through the code under test.
Nanoseconds read_monotonic() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * kNanosecondsPerSecond + ts.tv_nsec;
}

TEST(PosixClock, NowIsClockMonotonic) {
  PosixClock clock;
  const Nanoseconds before = read_monotonic();
  const Nanoseconds now = clock.now();
  const Nanoseconds after = read_monotonic();
  EXPECT_LE(before, now);
  EXPECT_LE(now, after);
}

TEST(PosixClock, SleepsUntilTheAbsoluteDeadline) {
  PosixClock clock;
  for (int i = 0; i < 5; ++i) {
    const Nanoseconds deadline = read_monotonic() + 2 * kNanosecondsPerMillisecond;
    ASSERT_EQ(clock.sleep_until(deadline), Status::ok);
    const Nanoseconds woke = read_monotonic();
    EXPECT_GE(woke, deadline);
    // Generous: a shared machine or an emulator may wake us late, but not by a second.
    EXPECT_LT(woke - deadline, kNanosecondsPerSecond);
  }
}

TEST(PosixClock, APassedDeadlineReturnsAtOnce) {
  PosixClock clock;
  const Nanoseconds start = read_monotonic();
  ASSERT_EQ(clock.sleep_until(start - kNanosecondsPerSecond), Status::ok);
  EXPECT_LT(read_monotonic() - start, 100 * kNanosecondsPerMillisecond);
}

TEST(PosixClock, ToTimespecSplitsSecondsAndNanoseconds) {
  const timespec ts = to_timespec(3 * kNanosecondsPerSecond + 123'456'789);
  EXPECT_EQ(ts.tv_sec, 3);
  EXPECT_EQ(ts.tv_nsec, 123'456'789);
}

// Whatever the privileges, the report must say what the kernel really did.
TEST(PosixClock, RealtimeReportMatchesTheSchedulingPolicy) {
  // A thread of its own, at the lowest FIFO priority, so the test process stays ordinary.
  const RealtimeRequest request{.fifo_scheduling = true, .fifo_priority = 1, .lock_memory = false};
  RealtimeSetup setup;
  int policy = -1;
  std::thread worker([&] {
    setup = request_realtime(request);
    sched_param param{};
    pthread_getschedparam(pthread_self(), &policy, &param);
  });
  worker.join();
  EXPECT_EQ(setup.fifo_scheduling, policy == SCHED_FIFO);
  EXPECT_EQ(setup.fifo_errno == 0, setup.fifo_scheduling);
  const std::string text = describe(setup, request);
  EXPECT_NE(text.find(setup.fifo_scheduling ? "SCHED_FIFO priority 1" : "SCHED_FIFO refused"), std::string::npos)
      << text;
}

// Read here, not through locked_memory_kib(), which is part of what is tested.
long locked_kib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmLck:", 0) == 0) {
      return std::stol(line.substr(6));
    }
  }
  return -1;
}

TEST(PosixClock, RealtimeReportMatchesLockedMemory) {
  const RealtimeRequest request{.fifo_scheduling = false, .lock_memory = true};
  const RealtimeSetup setup = request_realtime(request);
  const long locked = locked_kib();
  munlockall();
  EXPECT_EQ(setup.memory_locked, locked > 0) << "VmLck " << locked << " kB";
  EXPECT_FALSE(setup.fifo_scheduling);
  const std::string text = describe(setup, request);
  EXPECT_NE(text.find(setup.memory_locked ? "memory locked" : "memory not locked ("), std::string::npos) << text;
}

}  // namespace
}  // namespace mqrbf::hal::linux_host
