#pragma once
// Simulated joint drives on the other end of a CanBus: what `mqrbf drive-sim` runs over
// SocketCAN and what the control loop's unit tests run over MemoryBus. Each node
// follows docs/can-protocol.md as a drive would: boot-up and heartbeat, NMT, the TPDO1
// transmission-type SDO, setpoints decoded per SYNC, a simple servo, TPDO1 after every
// N-th SYNC, and faults injected on request.
//
// The servo is a proportional position loop updated once per SYNC, x ← x + g·(p − x),
// with p the setpoint received in the previous cycle (CiA 402 cyclic synchronous
// position: a setpoint takes effect at the next SYNC). It starts where the first
// setpoint is: the robot stands at the trajectory's start.
//
// Single-threaded and clock-free: the caller delivers frames and the time.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mqrbf/drive_protocol.hpp"
#include "mqrbf/hal/can_bus.hpp"
#include "mqrbf/hal/can_frame.hpp"
#include "mqrbf/hal/clock.hpp"
#include "mqrbf/planner/result.hpp"

namespace mqrbf::sim {

enum class FaultKind : std::uint8_t {
  heartbeat_stop,  // the heartbeat stops; PDOs go on
  fault,           // the status word reports a fault (bit 3)
  silent,          // the node sends nothing more and ignores everything
};

struct FaultInjection {
  std::uint8_t node = 0;
  FaultKind kind = FaultKind::fault;
  std::uint32_t after_syncs = 0;  // from the node's SYNC number N on (0-based, counted while operational)
};

// "NODE:KIND@N" or "KIND@N" (the first node); KIND heartbeat-stop, fault or silent.
planner::Result<FaultInjection> parse_fault(const std::string& text, std::uint8_t first_node);

struct DriveSimConfig {
  std::vector<std::uint8_t> nodes;
  hal::Nanoseconds heartbeat_period = 50 * hal::kNanosecondsPerMillisecond;
  double servo_gain = 0.5;  // g per SYNC, 0 < g ≤ 1
  std::vector<FaultInjection> faults;
};

// One decoded setpoint: what a node received in the cycle of one SYNC.
struct DecodedSetpoint {
  std::uint8_t node = 0;
  std::uint32_t sync = 0;          // the node's SYNC number, 0 for the first after NMT start
  std::uint8_t sync_counter = 0;   // the counter that SYNC carried
  std::uint8_t frames = 0;         // setpoint frames received in the cycle (1, or 2 for cia402-ff)
  control::DriveSetpoint setpoint{};
  std::int32_t actual_position = 0;  // at that SYNC
};

struct NodeReport {
  std::uint8_t node = 0;
  control::NmtState state = control::NmtState::boot_up;
  std::uint32_t syncs = 0;
  std::uint32_t sync_gaps = 0;        // counters that did not follow the previous one
  std::uint32_t setpoints = 0;        // cycles with a setpoint
  std::uint32_t empty_cycles = 0;     // SYNCs after which no setpoint came
  std::uint32_t feedback_sent = 0;
  std::uint8_t transmission_type = 1;
  std::int32_t actual_position = 0;
  control::DriveSetpoint last_setpoint{};
  bool fault_active = false;
  bool heartbeat_stopped = false;
  bool silent = false;
};

class DriveSim {
 public:
  DriveSim(hal::CanBus& bus, DriveSimConfig config);

  // Boot-up messages; heartbeats from now on.
  void start(hal::Nanoseconds now);
  void handle(const hal::CanFrame& frame, hal::Nanoseconds now);
  // Sends the heartbeats that are due.
  void service(hal::Nanoseconds now);
  // When service() next has something to do.
  hal::Nanoseconds next_due() const;

  // Every node was operational and has been stopped (NMT stop).
  bool all_stopped() const;
  // The most SYNCs any node has seen.
  std::uint32_t max_syncs() const;

  void set_log(std::function<void(const DecodedSetpoint&)> log) { log_ = std::move(log); }
  std::vector<NodeReport> report() const;

  // Frames this simulator could not send (the bus refused them).
  std::uint32_t send_failures() const { return send_failures_; }

 private:
  struct Node {
    NodeReport r;
    bool was_operational = false;
    bool servo_started = false;
    double position = 0.0;  // counts
    bool have_target = false;
    control::DriveSetpoint target{};   // received last cycle, applied at this SYNC
    bool cycle_open = false;
    DecodedSetpoint cycle{};           // being received
    std::uint8_t last_counter = 0;
    hal::Nanoseconds next_heartbeat = 0;
  };

  Node* find(std::uint8_t node);
  void send(const hal::CanFrame& frame);
  void on_sync(std::uint8_t counter);
  void on_nmt(control::NmtCommand command, std::uint8_t target, hal::Nanoseconds now);
  void close_cycle(Node& node);
  void apply_faults(Node& node);
  void heartbeat(Node& node, hal::Nanoseconds now);

  hal::CanBus& bus_;
  DriveSimConfig config_;
  std::vector<Node> nodes_;
  std::function<void(const DecodedSetpoint&)> log_;
  std::uint32_t send_failures_ = 0;
};

}  // namespace mqrbf::sim
