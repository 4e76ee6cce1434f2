#pragma once
// The controller's fixed-period loop: it brings the drives up, streams one SYNC and the
// setpoints of every drive per period, watches the drives and the bus, and stops every
// joint with a jerk-limited ramp when something goes wrong. It talks to the world only
// through hal::CanBus and hal::Clock, so the same code runs over SocketCAN, over a
// microcontroller's CAN peripheral, and over MemoryBus + ManualClock in unit tests.
//
// States (docs/can-protocol.md, "Controller states"):
//   idle             waiting to hear every drive's heartbeat (any NMT state)
//   pre_operational  every drive heard: TPDO1 transmission type by SDO, NMT start,
//                    waiting for every heartbeat to say operational
//   running          tick k: SYNC with counter(k), then the setpoints of t = k · period
//   holding          past the trajectory's end: the end state, hold_ticks more ticks
//   finished         done; every drive was sent NMT stop
//   stopping         a fault: the stop ramp from the last state sent, until all rest
//   fault            at rest after a stop, or start-up failed (nothing moved)
//
// Timing: tick k's deadline is start + k · period (never a sum of sleeps). A late wake
// is counted (late_ticks, worst_lateness) and the tick is still sent: ticks are never
// skipped, and a tick always sends the setpoints of its own time after its own SYNC, so
// a drive that counts SYNCs (or reads the counter) knows which instant each is for. If a
// SYNC cannot be sent, that tick's setpoints are not sent either: they would be taken
// for the previous SYNC's.

#include <array>
#include <atomic>
#include <cstdint>

#include "mqrbf/blob.hpp"
#include "mqrbf/bus_load.hpp"
#include "mqrbf/drive_protocol.hpp"
#include "mqrbf/drive_units.hpp"
#include "mqrbf/hal/can_bus.hpp"
#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"
#include "mqrbf/setpoint_source.hpp"
#include "mqrbf/stop_ramp.hpp"

namespace mqrbf::control {

enum class LoopState : std::uint8_t { idle, pre_operational, running, holding, finished, stopping, fault };
const char* to_string(LoopState state);

// Why the loop stopped (or never started). `node` in RunSummary names the drive.
enum class StopReason : std::uint8_t {
  none,
  drive_not_heard,         // start-up: no heartbeat from a drive within startup_timeout
  sdo_timeout,             // start-up: a drive did not answer the SDO
  sdo_aborted,             // start-up: a drive refused the SDO
  drive_not_operational,   // start-up: a drive did not report operational after NMT start
  heartbeat_lost,          // no heartbeat within heartbeat_timeout
  drive_left_operational,  // a heartbeat reported another NMT state while running
  drive_fault,             // a TPDO1 status word with the fault bit
  bus_off,                 // the controller went bus-off
  send_failed,             // a frame could not be sent (RunSummary::send_status says why)
  setpoint_out_of_range,   // a setpoint does not fit int32 drive counts
  requested,               // request_stop()
};
const char* to_string(StopReason reason);

struct DriveConfig {
  std::uint8_t node = 0;
  double counts_per_unit = 1000.0;  // drive counts per plan unit (deg or rad)
  JointLimits limits{};             // for the stop ramp, in plan units
};

struct LoopConfig {
  Profile profile = Profile::fd;
  std::array<DriveConfig, kMaxJoints> drives{};  // drive i follows joint i
  std::uint8_t drive_count = 0;
  hal::Nanoseconds period = hal::kNanosecondsPerMillisecond;
  BusTiming timing{};
  std::uint64_t load_budget_ppm = 700'000;
  std::uint8_t feedback_every = 1;  // TPDO1 transmission type written to every drive
  hal::Nanoseconds heartbeat_period = 50 * hal::kNanosecondsPerMillisecond;   // the drives' (bus load)
  hal::Nanoseconds heartbeat_timeout = 250 * hal::kNanosecondsPerMillisecond;
  hal::Nanoseconds startup_timeout = 5 * hal::kNanosecondsPerSecond;  // for each start-up step
  std::uint32_t hold_ticks = 100;
  hal::Nanoseconds late_threshold = 0;  // a tick this late counts as late; 0: period / 10
};

enum class ConfigStatus : std::uint8_t {
  ok,
  joint_count_mismatch,  // drive_count is not the trajectory's joint count
  bad_node,              // a node-id outside 1…127, or one used twice
  bad_period,
  bad_scale,             // counts_per_unit not positive and finite
  bad_limits,            // a limit not positive and finite
  bad_feedback_every,    // outside 1…240
  bad_timing,            // a bit rate of 0, a timeout ≤ 0
  fd_not_enabled,        // the fd profile on a classic-only bus
  over_budget,           // bus_load() exceeds load_budget_ppm
};
const char* to_string(ConfigStatus status);

// One record per tick, to the observer.
struct TickRecord {
  std::uint32_t tick = 0;
  std::uint8_t sync_counter = 0;
  LoopState state = LoopState::idle;  // the state the tick was sent in
  hal::Nanoseconds deadline = 0;
  hal::Nanoseconds lateness = 0;
  bool sent = false;  // SYNC and every setpoint went out
  std::uint8_t joint_count = 0;
  const JointState* joints = nullptr;          // joint_count, plan units
  const DriveSetpoint* setpoints = nullptr;    // joint_count, drive counts
};

struct FeedbackRecord {
  std::uint8_t joint = 0;
  std::uint8_t node = 0;
  DriveFeedback feedback{};
  bool matched = false;     // the SYNC counter named one of the recent ticks
  std::uint32_t tick = 0;   // that tick
  double tracking_error = 0.0;  // actual − setpoint of that tick, plan units
};

// Called from the loop's thread; a null function is not called. No heap: a function
// pointer and a context.
struct LoopObserver {
  void (*on_tick)(void* context, const TickRecord& record) = nullptr;
  void (*on_feedback)(void* context, const FeedbackRecord& record) = nullptr;
  void* context = nullptr;
};

struct DriveSummary {
  std::uint8_t node = 0;
  bool heard = false;
  NmtState nmt_state = NmtState::boot_up;  // from the last heartbeat
  std::uint16_t statusword = 0;            // from the last TPDO1
  std::int32_t actual_position = 0;        // counts, from the last TPDO1
  DriveSetpoint last_setpoint{};           // the last one sent
  std::uint32_t feedback_frames = 0;
  std::uint32_t feedback_matched = 0;
  double max_tracking_error = 0.0;    // max |actual − setpoint|, plan units, over matched TPDO1s
  double final_tracking_error = 0.0;  // of the last matched TPDO1
};

struct RunSummary {
  LoopState state = LoopState::idle;
  StopReason reason = StopReason::none;
  std::uint8_t node = 0;                       // the drive the reason is about, 0 if none
  hal::Status send_status = hal::Status::ok;   // for send_failed
  std::uint32_t stop_tick = 0;                 // the first tick of the stop ramp
  std::uint32_t ticks = 0;                     // ticks run (each one SYNC attempt)
  std::uint32_t late_ticks = 0;
  hal::Nanoseconds worst_lateness = 0;
  std::uint32_t worst_tick = 0;
  std::uint32_t frames_sent = 0;
  std::uint32_t frames_received = 0;
  std::uint32_t sync_failures = 0;
  std::uint32_t send_failures = 0;
  hal::BusDiagnostics bus{};
  BusLoad load{};
  std::uint8_t drive_count = 0;
  std::array<DriveSummary, kMaxJoints> drives{};
};

class ControlLoop {
 public:
  ControlLoop(hal::CanBus& bus, hal::Clock& clock, const SetpointSource& source) : bus_(bus), clock_(clock), source_(source) {}
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // Checks the configuration against the trajectory and the bus, the bus-load budget
  // included. run() refuses to start without an ok configure().
  ConfigStatus configure(const LoopConfig& config);
  const BusLoad& load() const { return load_; }

  void set_observer(const LoopObserver& observer) { observer_ = observer; }

  // Asks a running loop for a controlled stop (StopReason::requested). Safe from a signal
  // handler or another thread.
  void request_stop() { stop_requested_.store(true, std::memory_order_relaxed); }

  // Start-up, the trajectory, the hold, and NMT stop; or a controlled stop. Returns when
  // the state is finished or fault.
  RunSummary run();

  LoopState state() const { return summary_.state; }

 private:
  static constexpr std::size_t kHistory = 32;  // ticks kept for matching TPDO1 to setpoints

  struct DriveStatus {
    hal::Nanoseconds last_heartbeat = 0;
    bool heard = false;
    bool sdo_done = false;
    bool sdo_aborted = false;
  };

  struct SentTick {
    std::uint32_t tick = 0;
    std::uint8_t counter = 0;  // 0: empty slot
    std::array<std::int32_t, kMaxJoints> position{};
  };

  bool start_drives();
  template <typename Done>
  bool wait_until(Done&& done, StopReason reason_if_not);
  void drain(hal::Nanoseconds now);
  void handle(const hal::CanFrame& frame, hal::Nanoseconds now);
  void handle_feedback(std::uint8_t joint, const DriveFeedback& feedback);
  void supervise(hal::Nanoseconds now);
  void begin_stop(StopReason reason, std::uint8_t node);
  void fail_startup(StopReason reason, std::uint8_t node);
  bool send(const hal::CanFrame& frame);
  void run_ticks();
  bool compute_tick(std::uint32_t tick, JointState* joints);
  void send_tick(std::uint32_t tick, hal::Nanoseconds deadline, hal::Nanoseconds lateness, LoopState state);
  void send_to_every_drive(NmtCommand command);
  int joint_of_node(std::uint8_t node) const;

  hal::CanBus& bus_;
  hal::Clock& clock_;
  const SetpointSource& source_;
  LoopConfig config_{};
  bool configured_ = false;
  BusLoad load_{};
  LoopObserver observer_{};
  std::atomic<bool> stop_requested_{false};

  RunSummary summary_{};
  std::array<DriveStatus, kMaxJoints> drives_{};
  std::array<JointState, kMaxJoints> last_sent_{};  // plan units, the stop ramp's start
  std::array<std::uint32_t, kMaxJoints> last_sent_tick_{};  // the tick of each last_sent_
  std::array<JointState, kMaxJoints> current_{};
  std::array<DriveSetpoint, kMaxJoints> setpoints_{};
  std::array<StopRamp, kMaxJoints> ramps_{};
  std::array<SentTick, kHistory> history_{};
  // Per joint, the tick of the state its ramp starts from: after a tick that went out
  // to some drives only, those drives are a tick ahead of the others.
  std::array<std::uint32_t, kMaxJoints> stop_origin_tick_{};
  std::uint32_t held_ticks_ = 0;
  std::uint32_t bus_off_baseline_ = 0;
  bool drives_started_ = false;
};

}  // namespace mqrbf::control
