#include "mqrbf/hal/tx_backoff.hpp"

#include <vector>

#include <gtest/gtest.h>

namespace mqrbf::hal {
namespace {

constexpr Nanoseconds us(Nanoseconds n) { return n * kNanosecondsPerMicrosecond; }

TEST(TxBackoff, DelaysDoubleUpToTheCap) {
  const TxBackoff policy{};  // 8 retries, 10 µs doubling, capped at 200 µs
  const Nanoseconds expected[] = {us(10), us(20), us(40), us(80), us(160), us(200), us(200), us(200)};
  for (int retry = 0; retry < 8; ++retry) {
    EXPECT_EQ(retry_delay(policy, retry), expected[retry]) << "retry " << retry;
  }
  EXPECT_EQ(worst_case_backoff(policy), us(910));
}

// Runs send_with_backoff against an attempt that finds the queue full `full_attempts` times.
struct Outcome {
  Status status;
  int attempts;
  std::vector<Nanoseconds> waits;
  BusDiagnostics counters;
};

Outcome run(const TxBackoff& policy, int full_attempts, Status final_status = Status::ok) {
  Outcome outcome{Status::ok, 0, {}, {}};
  outcome.status = send_with_backoff(
      policy, outcome.counters,
      [&] { return outcome.attempts++ < full_attempts ? Status::tx_queue_full : final_status; },
      [&](Nanoseconds delay) { outcome.waits.push_back(delay); });
  return outcome;
}

TEST(TxBackoff, SucceedsAfterWaitingOutAFullQueue) {
  const Outcome outcome = run(TxBackoff{}, 3);
  EXPECT_EQ(outcome.status, Status::ok);
  EXPECT_EQ(outcome.attempts, 4);
  EXPECT_EQ(outcome.waits, (std::vector<Nanoseconds>{us(10), us(20), us(40)}));
  EXPECT_EQ(outcome.counters.tx_backoffs, 3u);
  EXPECT_EQ(outcome.counters.tx_frames, 1u);
  EXPECT_EQ(outcome.counters.tx_queue_full, 0u);
}

TEST(TxBackoff, GivesUpAfterTheLastRetryAndSaysSo) {
  const TxBackoff policy{.max_retries = 2, .first_delay = us(5), .max_delay = us(100)};
  const Outcome outcome = run(policy, 100);
  EXPECT_EQ(outcome.status, Status::tx_queue_full);
  EXPECT_EQ(outcome.attempts, 3);
  EXPECT_EQ(outcome.waits, (std::vector<Nanoseconds>{us(5), us(10)}));
  EXPECT_EQ(outcome.counters.tx_backoffs, 2u);
  EXPECT_EQ(outcome.counters.tx_queue_full, 1u);
  EXPECT_EQ(outcome.counters.tx_frames, 0u);
}

TEST(TxBackoff, OtherErrorsAreNotRetried) {
  const Outcome outcome = run(TxBackoff{}, 0, Status::link_down);
  EXPECT_EQ(outcome.status, Status::link_down);
  EXPECT_EQ(outcome.attempts, 1);
  EXPECT_TRUE(outcome.waits.empty());
  EXPECT_EQ(outcome.counters.tx_frames, 0u);
}

TEST(TxBackoff, ZeroRetriesMeansOneAttempt) {
  const Outcome outcome = run(TxBackoff{.max_retries = 0}, 1);
  EXPECT_EQ(outcome.status, Status::tx_queue_full);
  EXPECT_EQ(outcome.attempts, 1);
  EXPECT_EQ(outcome.counters.tx_queue_full, 1u);
}

}  // namespace
}  // namespace mqrbf::hal
