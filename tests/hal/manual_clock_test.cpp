#include "mqrbf/hal/testing/manual_clock.hpp"

#include <gtest/gtest.h>

namespace mqrbf::hal::testing {
namespace {

TEST(ManualClock, SleepJumpsExactlyToTheDeadline) {
  ManualClock clock(1'000);
  EXPECT_EQ(clock.now(), 1'000);
  EXPECT_EQ(clock.sleep_until(5'000), Status::ok);
  EXPECT_EQ(clock.now(), 5'000);
  EXPECT_EQ(clock.sleep_count(), 1u);
}

TEST(ManualClock, APassedDeadlineDoesNotMoveTime) {
  ManualClock clock(10'000);
  EXPECT_EQ(clock.sleep_until(3'000), Status::ok);
  EXPECT_EQ(clock.now(), 10'000);
  EXPECT_EQ(clock.sleep_until(10'000), Status::ok);
  EXPECT_EQ(clock.now(), 10'000);
}

TEST(ManualClock, OversleepMakesEverySleepLate) {
  ManualClock clock;
  clock.set_oversleep(250);
  clock.sleep_until(1'000);
  EXPECT_EQ(clock.now(), 1'250);
  clock.sleep_until(2'000);
  EXPECT_EQ(clock.now(), 2'250);
  clock.sleep_until(2'100);  // already past: no sleep, no lateness added
  EXPECT_EQ(clock.now(), 2'250);
}

TEST(ManualClock, AdvanceMovesTimeForward) {
  ManualClock clock;
  clock.advance(kNanosecondsPerMillisecond);
  clock.advance(kNanosecondsPerMillisecond);
  EXPECT_EQ(clock.now(), 2 * kNanosecondsPerMillisecond);
  EXPECT_EQ(clock.sleep_count(), 0u);
}

TEST(ManualClock, TheSleepHookRunsAfterEverySleepAtTheNewTime) {
  struct Record {
    int calls = 0;
    Nanoseconds last = -1;
  } record;
  ManualClock clock;
  clock.set_sleep_hook(
      [](void* context, Nanoseconds now) {
        auto& r = *static_cast<Record*>(context);
        ++r.calls;
        r.last = now;
      },
      &record);
  clock.sleep_until(1'000);
  EXPECT_EQ(record.calls, 1);
  EXPECT_EQ(record.last, 1'000);
  clock.sleep_until(500);  // a passed deadline is still a sleep call
  EXPECT_EQ(record.calls, 2);
  EXPECT_EQ(record.last, 1'000);
  clock.set_sleep_hook(nullptr, nullptr);
  clock.sleep_until(2'000);
  EXPECT_EQ(record.calls, 2);
}

}  // namespace
}  // namespace mqrbf::hal::testing
