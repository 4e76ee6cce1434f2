#include "mqrbf/hal/testing/memory_bus.hpp"

#include <cstdint>

#include <gtest/gtest.h>

namespace mqrbf::hal::testing {
namespace {

CanFrame numbered(std::uint8_t n) { return CanFrame{.id = 0x201, .size = 1, .data = {n}}; }

TEST(MemoryBus, WhatOneEndpointSendsTheOtherReceivesInOrder) {
  MemoryBus<8> bus;
  const CanFrame classic{.id = 0x080, .size = 1, .data = {42}};
  CanFrame fd{.id = 0x281, .size = 64, .format = FrameFormat::fd, .bit_rate_switch = true};
  for (std::uint8_t i = 0; i < 64; ++i) {
    fd.data[i] = static_cast<std::uint8_t>(3 * i + 1);
  }
  ASSERT_EQ(bus.a().send(classic), Status::ok);
  ASSERT_EQ(bus.a().send(fd), Status::ok);

  CanFrame received;
  EXPECT_EQ(bus.a().receive(received, 0), Status::timeout) << "a frame must not come back to its sender";
  ASSERT_EQ(bus.b().pending(), 2u);
  ASSERT_EQ(bus.b().receive(received, 0), Status::ok);
  EXPECT_EQ(received, classic);
  ASSERT_EQ(bus.b().receive(received, 0), Status::ok);
  EXPECT_EQ(received, fd);
  EXPECT_EQ(received.data[63], 190);
  EXPECT_EQ(bus.b().receive(received, 0), Status::timeout);

  EXPECT_EQ(bus.a().diagnostics().tx_frames, 2u);
  EXPECT_EQ(bus.b().diagnostics().rx_frames, 2u);
}

TEST(MemoryBus, BothDirectionsAreIndependent) {
  MemoryBus<4> bus;
  ASSERT_EQ(bus.a().send(numbered(1)), Status::ok);
  ASSERT_EQ(bus.b().send(numbered(2)), Status::ok);
  CanFrame received;
  ASSERT_EQ(bus.a().receive(received, 0), Status::ok);
  EXPECT_EQ(received.data[0], 2);
  ASSERT_EQ(bus.b().receive(received, 0), Status::ok);
  EXPECT_EQ(received.data[0], 1);
}

TEST(MemoryBus, AFullQueueIsBackedOffCountedAndRefusedNeverDropped) {
  MemoryBus<4> bus;
  for (std::uint8_t i = 0; i < 4; ++i) {
    ASSERT_EQ(bus.a().send(numbered(i)), Status::ok);
  }
  EXPECT_EQ(bus.a().send(numbered(4)), Status::tx_queue_full);
  const BusDiagnostics after_refusal = bus.a().diagnostics();
  EXPECT_EQ(after_refusal.tx_frames, 4u);
  EXPECT_EQ(after_refusal.tx_backoffs, TxBackoff{}.max_retries);
  EXPECT_EQ(after_refusal.tx_queue_full, 1u);

  // Draining one frame makes room, and the frames arrive in order with no gap.
  CanFrame received;
  ASSERT_EQ(bus.b().receive(received, 0), Status::ok);
  EXPECT_EQ(received.data[0], 0);
  ASSERT_EQ(bus.a().send(numbered(5)), Status::ok);
  const std::uint8_t expected[] = {1, 2, 3, 5};
  for (const std::uint8_t n : expected) {
    ASSERT_EQ(bus.b().receive(received, 0), Status::ok);
    EXPECT_EQ(received.data[0], n);
  }
}

TEST(MemoryBus, InjectedRefusalsWithinTheBackoffStillDeliver) {
  MemoryBus<4> bus;
  bus.a().refuse_sends(3);
  ASSERT_EQ(bus.a().send(numbered(7)), Status::ok);
  EXPECT_EQ(bus.a().diagnostics().tx_backoffs, 3u);
  EXPECT_EQ(bus.a().diagnostics().tx_queue_full, 0u);
  ASSERT_EQ(bus.b().pending(), 1u);
}

TEST(MemoryBus, InjectedRefusalsBeyondTheBackoffFailTheSend) {
  MemoryBus<4> bus;
  bus.a().set_backoff(TxBackoff{.max_retries = 2});
  bus.a().refuse_sends(5);
  EXPECT_EQ(bus.a().send(numbered(1)), Status::tx_queue_full);  // attempts 1–3 refused
  EXPECT_EQ(bus.a().send(numbered(2)), Status::ok);              // attempts 4–5 refused, 6th goes
  EXPECT_EQ(bus.a().diagnostics().tx_backoffs, 4u);
  EXPECT_EQ(bus.a().diagnostics().tx_queue_full, 1u);
  CanFrame received;
  ASSERT_EQ(bus.b().receive(received, 0), Status::ok);
  EXPECT_EQ(received.data[0], 2);
  EXPECT_EQ(bus.b().pending(), 0u);
}

TEST(MemoryBus, FdFramesNeedAnFdBus) {
  MemoryBus<4> bus(/*fd_enabled=*/false);
  EXPECT_FALSE(bus.a().fd_enabled());
  EXPECT_EQ(bus.a().send(CanFrame{.id = 1, .size = 12, .format = FrameFormat::fd}), Status::fd_not_enabled);
  EXPECT_EQ(bus.b().pending(), 0u);
}

TEST(MemoryBus, InvalidFramesAreRefused) {
  MemoryBus<4> bus;
  EXPECT_EQ(bus.a().send(CanFrame{.id = 0x800}), Status::invalid_frame);
  EXPECT_EQ(bus.a().send(CanFrame{.id = 1, .size = 9}), Status::invalid_frame);
  EXPECT_EQ(bus.a().send(CanFrame{.id = 1, .size = 13, .format = FrameFormat::fd}), Status::invalid_frame);
  EXPECT_EQ(bus.b().pending(), 0u);
  EXPECT_EQ(bus.a().diagnostics().tx_frames, 0u);
}

TEST(MemoryBus, BusOffStopsTransmissionUntilRestart) {
  MemoryBus<4> bus;
  bus.a().report_bus_state(BusState::error_passive, 130, 0);
  EXPECT_EQ(bus.a().diagnostics().state, BusState::error_passive);
  EXPECT_EQ(bus.a().diagnostics().tx_error_counter, 130);
  EXPECT_EQ(bus.a().send(numbered(1)), Status::ok);

  bus.a().report_bus_state(BusState::bus_off, 255, 0);
  bus.a().report_bus_state(BusState::bus_off, 255, 0);  // a repeated report is not a new bus-off
  EXPECT_EQ(bus.a().send(numbered(2)), Status::bus_off);
  EXPECT_EQ(bus.a().diagnostics().bus_off_count, 1u);

  bus.a().report_restart();
  const BusDiagnostics restarted = bus.a().diagnostics();
  EXPECT_EQ(restarted.state, BusState::error_active);
  EXPECT_EQ(restarted.restart_count, 1u);
  EXPECT_EQ(restarted.error_frames, 4u);
  EXPECT_EQ(bus.a().send(numbered(3)), Status::ok);
  EXPECT_EQ(bus.b().pending(), 2u);
}

}  // namespace
}  // namespace mqrbf::hal::testing
