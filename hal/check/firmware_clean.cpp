// Compiled with -fno-exceptions -fno-rtti (and, in the cortex-m4f build, for the
// target): the interfaces and the test doubles are what firmware/'s control loop
// builds against, so they must build under firmware's rules. Nothing links this.

#include "mqrbf/hal/can_bus.hpp"
#include "mqrbf/hal/can_frame.hpp"
#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"
#include "mqrbf/hal/testing/manual_clock.hpp"
#include "mqrbf/hal/testing/memory_bus.hpp"
#include "mqrbf/hal/tx_backoff.hpp"

namespace mqrbf::hal {

static_assert(worst_case_backoff(TxBackoff{}) == 910 * kNanosecondsPerMicrosecond);
static_assert(is_valid(CanFrame{.id = 0x080, .size = 1}));

// Every virtual of both interfaces, called through the interface.
Status firmware_clean_exercise(CanBus& bus, Clock& clock) {
  CanFrame frame{.id = 0x080, .size = 1, .data = {1}};
  if (const Status status = bus.send(frame); status != Status::ok) {
    return status;
  }
  if (bus.diagnostics().state == BusState::bus_off || !bus.fd_enabled()) {
    return Status::bus_off;
  }
  if (const Status status = clock.sleep_until(clock.now() + kNanosecondsPerMillisecond); status != Status::ok) {
    return status;
  }
  return bus.receive(frame, 0);
}

Status firmware_clean_doubles() {
  testing::MemoryBus<4> bus;
  testing::ManualClock clock;
  return firmware_clean_exercise(bus.a(), clock);
}

}  // namespace mqrbf::hal
