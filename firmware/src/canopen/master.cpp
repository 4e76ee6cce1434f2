#include "mqrbf/canopen/master.hpp"

#include "mqrbf/canopen/cob_id.hpp"
#include "mqrbf/canopen/sync.hpp"

namespace mqrbf::canopen {
namespace {

using cia402::PowerGoal;
using cia402::PowerState;

constexpr hal::Nanoseconds kMs = hal::kNanosecondsPerMillisecond;

bool whole_ms(hal::Nanoseconds t, hal::Nanoseconds max) { return t >= 0 && t % kMs == 0 && t <= max; }

std::uint16_t to_ms(hal::Nanoseconds t) { return static_cast<std::uint16_t>(t / kMs); }

std::int32_t magnitude(std::int32_t x) { return x < 0 ? (x == INT32_MIN ? INT32_MAX : -x) : x; }

}  // namespace

const char* to_string(MasterConfigStatus status) {
  switch (status) {
    case MasterConfigStatus::ok: return "ok";
    case MasterConfigStatus::bad_drive_count: return "between 1 and 8 drives";
    case MasterConfigStatus::bad_node: return "node-ids must be 1-127, distinct, and not the master's own";
    case MasterConfigStatus::bad_period:
      return "the period must be value x 10^index s with a value of at most 255 (object 0x60C2), e.g. 1ms, 2ms, 1.25ms";
    case MasterConfigStatus::bad_feedback_every: return "TPDO1 transmission type must be 1-240";
    case MasterConfigStatus::bad_heartbeat:
      return "heartbeat times must be whole milliseconds up to 65535 ms, each time-out longer than the period it watches";
    case MasterConfigStatus::bad_timeout: return "SDO, start-up and transition time-outs must be positive";
    case MasterConfigStatus::fd_not_enabled: return "the fd layout needs a CAN FD bus";
  }
  return "unknown";
}

const char* to_string(FaultReason reason) {
  switch (reason) {
    case FaultReason::none: return "none";
    case FaultReason::drive_not_heard: return "drive not heard at start-up";
    case FaultReason::setup_failed: return "drive configuration failed";
    case FaultReason::drive_not_operational: return "drive did not become operational";
    case FaultReason::transition_timeout: return "402 state transition timed out";
    case FaultReason::heartbeat_lost: return "heartbeat lost";
    case FaultReason::nmt_state: return "drive left NMT operational";
    case FaultReason::power_state: return "drive left operation enabled";
    case FaultReason::following_error: return "following error (statusword bit 13)";
    case FaultReason::mode_changed: return "mode of operation is no longer cyclic synchronous position";
    case FaultReason::emcy: return "EMCY";
    case FaultReason::feedback_lost: return "TPDO1 lost";
    case FaultReason::tracking_error: return "tracking error beyond its limit";
    case FaultReason::node_id_collision: return "node-id collision (two devices answer for one node-id)";
    case FaultReason::bus_off: return "bus-off";
    case FaultReason::send_failed: return "send failed";
  }
  return "unknown";
}

MasterConfigStatus validate(const MasterConfig& config) {
  if (config.drive_count == 0 || config.drive_count > kMaxDrives) {
    return MasterConfigStatus::bad_drive_count;
  }
  if (!is_node_id(config.node_id)) {
    return MasterConfigStatus::bad_node;
  }
  for (std::uint8_t i = 0; i < config.drive_count; ++i) {
    const std::uint8_t node = config.drives[i].node;
    if (!is_node_id(node) || node == config.node_id) {
      return MasterConfigStatus::bad_node;
    }
    for (std::uint8_t other = 0; other < i; ++other) {
      if (config.drives[other].node == node) {
        return MasterConfigStatus::bad_node;
      }
    }
  }
  std::uint8_t value = 0;
  std::int8_t index = 0;
  if (!interpolation_period(config.period, value, index)) {
    return MasterConfigStatus::bad_period;
  }
  if (config.feedback_every < 1 || config.feedback_every > pdo_object::kMaxSynchronousType) {
    return MasterConfigStatus::bad_feedback_every;
  }
  constexpr hal::Nanoseconds kMaxHeartbeat = 65535 * kMs;
  if (!whole_ms(config.drive_heartbeat_period, kMaxHeartbeat) || config.drive_heartbeat_period == 0 ||
      config.heartbeat_timeout <= config.drive_heartbeat_period || !whole_ms(config.heartbeat_period, kMaxHeartbeat) ||
      !whole_ms(config.master_timeout, kMaxHeartbeat) ||
      (config.master_timeout != 0 && (config.heartbeat_period == 0 || config.master_timeout <= config.heartbeat_period))) {
    return MasterConfigStatus::bad_heartbeat;
  }
  if (config.sdo_timeout <= 0 || config.startup_timeout <= 0 || config.transition_timeout <= 0 ||
      config.feedback_misses == 0) {
    return MasterConfigStatus::bad_timeout;
  }
  return MasterConfigStatus::ok;
}

MasterConfigStatus Master::configure(const MasterConfig& config) {
  configured_ = false;
  if (const MasterConfigStatus status = validate(config); status != MasterConfigStatus::ok) {
    return status;
  }
  if (is_fd(config.layout) && !bus_.fd_enabled()) {
    return MasterConfigStatus::fd_not_enabled;
  }
  config_ = config;
  configured_ = true;
  stage_ = Stage::idle;
  return MasterConfigStatus::ok;
}

std::uint8_t Master::sync_start_value(std::uint8_t drive) const {
  // Spread the answers: drive i after SYNC i mod N + 1, so a tick carries ⌈drives / N⌉ at most.
  // One cast of the whole choice: at -O0, g++ types the ternary as int and -Wconversion fires.
  return static_cast<std::uint8_t>(config_.sync_counter ? drive % config_.feedback_every + 1 : 0);
}

DriveSetupConfig Master::setup_config(std::uint8_t drive) const {
  const MasterDriveConfig& d = config_.drives[drive];
  DriveSetupConfig setup;
  setup.node = d.node;
  setup.layout = config_.layout;
  setup.feedback_every = config_.feedback_every;
  setup.sync_start_value = sync_start_value(drive);
  setup.sync_overflow = config_.sync_counter ? kSyncCounterOverflow : 0;
  (void)interpolation_period(config_.period, setup.interpolation_value, setup.interpolation_index);
  setup.heartbeat_ms = to_ms(config_.drive_heartbeat_period);
  if (config_.master_timeout != 0) {
    setup.master_node = config_.node_id;
    setup.master_timeout_ms = to_ms(config_.master_timeout);
  }
  setup.abort_connection = config_.abort_connection;
  setup.following_error_window = d.following_error_window;
  setup.following_error_timeout_ms = d.following_error_timeout_ms;
  setup.device_type = d.device_type;
  setup.check_identity = d.check_identity;
  setup.identity = d.identity;
  return setup;
}

int Master::drive_of(std::uint8_t node) const {
  for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
    if (config_.drives[i].node == node) {
      return i;
    }
  }
  return -1;
}

bool Master::send(const hal::CanFrame& frame) {
  const hal::Status status = bus_.send(frame);
  if (status == hal::Status::ok) {
    ++frames_sent_;
    return true;
  }
  ++send_failures_;
  Fault fault;
  fault.reason = status == hal::Status::bus_off ? FaultReason::bus_off : FaultReason::send_failed;
  fault.send_status = status;
  raise(fault);
  return false;
}

void Master::raise(const Fault& fault) {
  if (fault_.reason == FaultReason::none) {
    fault_ = fault;
  }
}

void Master::raise(FaultReason reason, std::uint8_t node) {
  Fault fault;
  fault.reason = reason;
  fault.node = node;
  const int drive = drive_of(node);
  if (drive >= 0) {
    fault.power_state = drives_[static_cast<std::size_t>(drive)].report.power_state;
    fault.nmt_state = drives_[static_cast<std::size_t>(drive)].report.nmt_state;
  }
  raise(fault);
}

void Master::send_nmt(NmtCommand command) {
  if (command == NmtCommand::stop || command == NmtCommand::enter_pre_operational ||
      command == NmtCommand::reset_node || command == NmtCommand::reset_communication) {
    network_stopped_ = true;
  }
  for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
    (void)send(encode_nmt(command, config_.drives[i].node));
  }
}

Progress Master::boot(hal::Nanoseconds now) {
  if (!configured_) {
    return Progress::failed;
  }
  if (stage_ == Stage::idle) {
    drives_ = {};
    fault_ = Fault{};
    armed_ = false;
    network_stopped_ = false;
    syncs_ = 0;
    goal_ = PowerGoal::switch_on_disabled;
    next_heartbeat_ = now;
    bus_off_baseline_ = bus_.diagnostics().bus_off_count;
    stage_started_ = now;
    for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
      drives_[i].report.node = config_.drives[i].node;
      // With a SYNC counter, CiA 301 fixes each drive's first answer: its SYNC start value.
      drives_[i].phase_known = config_.sync_counter;
      drives_[i].phase = config_.sync_counter ? (sync_start_value(i) - 1u) % config_.feedback_every : 0;
    }
    if (config_.reset_communication) {
      stage_ = Stage::resetting;
      for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
        (void)send(encode_nmt(NmtCommand::reset_communication, config_.drives[i].node));
      }
    } else {
      stage_ = Stage::configuring;
      for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
        (void)drives_[i].setup.begin(setup_config(i), config_.sdo_timeout);
        drives_[i].setup_started = now;
      }
    }
  }
  if (fault_.reason != FaultReason::none) {
    return Progress::failed;
  }
  if (stage_ == Stage::resetting) {
    for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
      if (!drives_[i].booted) {
        if (now - stage_started_ > config_.startup_timeout) {
          raise(FaultReason::drive_not_heard, config_.drives[i].node);
          return Progress::failed;
        }
        return Progress::in_progress;
      }
    }
    stage_ = Stage::configuring;
    for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
      (void)drives_[i].setup.begin(setup_config(i), config_.sdo_timeout);
      drives_[i].setup_started = now;
    }
  }
  if (stage_ == Stage::configuring) {
    bool all_done = true;
    for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
      Drive& drive = drives_[i];
      hal::CanFrame frame;
      if (drive.setup.poll(now, frame)) {
        (void)send(frame);
      }
      if (drive.setup.state() == SetupState::failed) {
        const SetupFailure& failure = drive.setup.failure();
        // No answer to the very first request: the drive may still be booting. Ask again.
        if (failure.kind == SetupFailure::Kind::timed_out && drive.setup.steps_done() == 0) {
          if (now - drive.setup_started <= config_.startup_timeout) {
            (void)drive.setup.begin(setup_config(i), config_.sdo_timeout);
            all_done = false;
            continue;
          }
          raise(FaultReason::drive_not_heard, config_.drives[i].node);
          return Progress::failed;
        }
        Fault fault;
        fault.reason = FaultReason::setup_failed;
        fault.node = config_.drives[i].node;
        fault.setup = failure;
        raise(fault);
        return Progress::failed;
      }
      all_done = all_done && drive.setup.state() == SetupState::done;
    }
    if (!all_done) {
      return Progress::in_progress;
    }
    for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
      DriveReport& report = drives_[i].report;
      const DriveSetup& setup = drives_[i].setup;
      report.heard = true;
      report.device_type = setup.device_type();
      report.identity = setup.identity();
      for (std::uint8_t c = 0; c < DriveSetup::kNameSize; ++c) report.device_name[c] = setup.device_name()[c];
      report.setup_position = setup.position();
    }
    stage_ = Stage::configured;
  }
  return stage_ == Stage::configured || stage_ == Stage::starting || stage_ == Stage::started ? Progress::done
                                                                                               : Progress::in_progress;
}

Progress Master::start_network(hal::Nanoseconds now) {
  if (fault_.reason != FaultReason::none) {
    return Progress::failed;
  }
  if (stage_ == Stage::configured) {
    stage_ = Stage::starting;
    stage_started_ = now;
    for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
      drives_[i].last_heartbeat = now;
      drives_[i].report.nmt_state = NmtState::pre_operational;
      (void)send(encode_nmt(NmtCommand::start, config_.drives[i].node));
    }
  }
  if (stage_ == Stage::starting) {
    for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
      if (drives_[i].report.nmt_state != NmtState::operational) {
        if (now - stage_started_ > config_.startup_timeout) {
          raise(FaultReason::drive_not_operational, config_.drives[i].node);
          return Progress::failed;
        }
        return Progress::in_progress;
      }
    }
    stage_ = Stage::started;
    set_goal(goal_, now);
  }
  return stage_ == Stage::started ? Progress::done : Progress::in_progress;
}

void Master::receive(hal::Nanoseconds now) {
  hal::CanFrame frame;
  while (bus_.receive(frame, 0) == hal::Status::ok) {
    ++frames_received_;
    handle(frame, now);
  }
}

void Master::handle(const hal::CanFrame& frame, hal::Nanoseconds now) {
  std::uint8_t node = 0;
  NmtState nmt{};
  if (decode_heartbeat(frame, node, nmt)) {
    const int index = drive_of(node);
    if (index < 0) return;
    Drive& drive = drives_[static_cast<std::size_t>(index)];
    drive.report.heard = true;
    drive.last_heartbeat = now;
    drive.report.nmt_state = nmt;
    if (nmt == NmtState::boot_up) {
      drive.booted = true;
    }
    // Once started, anything but operational is a drive that left (or rebooted).
    if (stage_ == Stage::started && !network_stopped_ && nmt != NmtState::operational) {
      Fault fault;
      fault.reason = FaultReason::nmt_state;
      fault.node = node;
      fault.nmt_state = nmt;
      fault.power_state = drive.report.power_state;
      raise(fault);
    }
    return;
  }
  Emcy emcy;
  if (decode_emcy(frame, node, emcy)) {
    const int index = drive_of(node);
    if (index < 0) return;
    DriveReport& report = drives_[static_cast<std::size_t>(index)].report;
    ++report.emcy_count;
    report.last_emcy = emcy;
    if (emcy.error_code != emcy_code::kNoError) {
      Fault fault;
      fault.reason = FaultReason::emcy;
      fault.node = node;
      fault.emcy = emcy;
      fault.power_state = report.power_state;
      raise(fault);
    }
    return;
  }
  DriveFeedback feedback;
  if (decode_feedback(frame, node, feedback)) {
    const int index = drive_of(node);
    if (index >= 0 && stage_ >= Stage::starting) {
      on_feedback(drives_[static_cast<std::size_t>(index)], feedback, now);
    }
    return;
  }
  if (const std::uint8_t from = node_of(frame, cob::kSdoResponse); from != 0) {
    const int index = drive_of(from);
    if (index < 0) return;
    Drive& drive = drives_[static_cast<std::size_t>(index)];
    hal::CanFrame reply;
    if (drive.setup.on_frame(frame, now, reply)) {
      (void)send(reply);
    }
    if (drive.setup.unexpected_responses() > 0) {
      raise(FaultReason::node_id_collision, from);
    }
  }
}

bool Master::in_phase(const Drive& drive, std::uint32_t sync) const {
  return drive.phase_known && sync % config_.feedback_every == drive.phase;
}

void Master::on_state(Drive& drive, PowerState state, hal::Nanoseconds now) {
  DriveReport& report = drive.report;
  if (report.state_count > 0 && report.states[report.state_count - 1].state == state) {
    return;
  }
  report.power_state = state;
  drive.state_since = now;
  const StateChange change{state, syncs_ == 0 ? 0 : syncs_ - 1};
  if (report.state_count < DriveReport::kMaxStateChanges) {
    report.states[report.state_count++] = change;
  } else {
    report.states[DriveReport::kMaxStateChanges - 1] = change;
  }
}

void Master::on_feedback(Drive& drive, const DriveFeedback& feedback, hal::Nanoseconds now) {
  DriveReport& report = drive.report;
  ++report.feedback_frames;
  report.have_feedback = true;
  report.feedback = feedback;
  on_state(drive, cia402::decode_power_state(feedback.statusword), now);
  if ((feedback.statusword & cia402::statusword::kWarning) != 0) {
    ++report.warnings;
  }
  const std::uint8_t node = report.node;
  if (syncs_ > 0) {
    const std::uint32_t last = syncs_ - 1;
    const std::uint32_t n = config_.feedback_every;
    if (!drive.phase_known) {
      drive.phase = last % n;
      drive.phase_known = true;
    } else {
      ++drive.answers;
    }
    // The newest SYNC this drive answers: the answer to an older one is late, not another's.
    const std::uint32_t back = (last % n + n - drive.phase) % n;
    if (back <= last) {
      const std::uint32_t answered = last - back;
      drive.answered_any = true;
      drive.last_answered = answered;
      if (answered >= 1 && answered + kHistory > last + 1) {
        const int index = static_cast<int>(&drive - drives_.data());
        const std::int32_t target = targets_[(answered - 1) % kHistory][static_cast<std::size_t>(index)];
        const std::int64_t error = static_cast<std::int64_t>(feedback.position) - target;
        const std::int32_t clamped = error > INT32_MAX ? INT32_MAX : error < INT32_MIN ? INT32_MIN : static_cast<std::int32_t>(error);
        ++report.feedback_paired;
        report.final_tracking_error = clamped;
        if (armed_) {
          if (magnitude(clamped) > report.max_tracking_error) {
            report.max_tracking_error = magnitude(clamped);
          }
          const std::uint32_t limit = config_.drives[static_cast<std::size_t>(index)].tracking_limit;
          if (limit != 0 && static_cast<std::uint32_t>(magnitude(clamped)) > limit) {
            Fault fault;
            fault.reason = FaultReason::tracking_error;
            fault.node = node;
            fault.tracking_error = clamped;
            fault.power_state = report.power_state;
            raise(fault);
          }
        }
      }
    }
    // More answers than SYNCs asked for: a second device sends this node's TPDO1.
    if (drive.answers > drive.due + 2) {
      raise(FaultReason::node_id_collision, node);
    }
  }
  if (armed_) {
    if (report.power_state != PowerState::operation_enabled) {
      drive.dropped = true;
      raise(FaultReason::power_state, node);
    } else if ((feedback.statusword & cia402::statusword::kCspFollowingError) != 0) {
      raise(FaultReason::following_error, node);
    } else if (feedback.mode_display != cia402::kModeCyclicSynchronousPosition) {
      Fault fault;
      fault.reason = FaultReason::mode_changed;
      fault.node = node;
      fault.mode = feedback.mode_display;
      fault.power_state = report.power_state;
      raise(fault);
    }
  }
}

void Master::check(hal::Nanoseconds now) {
  const hal::BusDiagnostics diagnostics = bus_.diagnostics();
  if (diagnostics.state == hal::BusState::bus_off || diagnostics.bus_off_count != bus_off_baseline_) {
    raise(FaultReason::bus_off, 0);
  }
  if (stage_ != Stage::started) {
    return;
  }
  for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
    Drive& drive = drives_[i];
    const std::uint8_t node = config_.drives[i].node;
    if (!network_stopped_ && now - drive.last_heartbeat > config_.heartbeat_timeout) {
      raise(FaultReason::heartbeat_lost, node);
    }
    if (!drive_at_goal(i) && now - drive.state_since > config_.transition_timeout) {
      raise(FaultReason::transition_timeout, node);
    }
    if (armed_ && drive.answered_any && syncs_ >= 2) {
      // In-phase SYNCs after the last answered one, up to the one before last (whose
      // answer may still be on its way).
      const std::uint32_t n = config_.feedback_every;
      const std::uint32_t newest_due = syncs_ - 2;
      const std::uint32_t missed = newest_due > drive.last_answered ? (newest_due - drive.last_answered) / n : 0;
      if (missed >= config_.feedback_misses) {
        raise(FaultReason::feedback_lost, node);
      }
    }
  }
}

void Master::service(hal::Nanoseconds now) {
  if (config_.heartbeat_period <= 0 || now < next_heartbeat_) {
    return;
  }
  (void)send(encode_heartbeat(config_.node_id, NmtState::operational));
  next_heartbeat_ += config_.heartbeat_period;
  if (next_heartbeat_ <= now) {
    next_heartbeat_ = now + config_.heartbeat_period;  // after a stall: no burst
  }
}

void Master::set_goal(PowerGoal goal, hal::Nanoseconds now) {
  goal_ = goal;
  for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
    drives_[i].state_since = now;
  }
}

bool Master::drive_at_goal(std::uint8_t drive) const {
  const DriveReport& report = drives_[drive].report;
  return report.have_feedback && cia402::meets(report.power_state, goal_);
}

bool Master::at_goal() const {
  for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
    if (!drive_at_goal(i)) {
      return false;
    }
  }
  return true;
}

std::uint16_t Master::send_cycle(const DriveCommand* commands, hal::Nanoseconds now) {
  (void)now;
  const std::uint8_t counter = config_.sync_counter ? sync_counter(syncs_) : 0;
  last_sync_sent_ = send(encode_sync(counter));
  if (!last_sync_sent_) {
    return 0;
  }
  const std::uint32_t sync = syncs_++;
  std::uint16_t sent = 0;
  for (std::uint8_t i = 0; i < config_.drive_count; ++i) {
    Drive& drive = drives_[i];
    DriveCommand command = commands[i];
    const PowerState state = drive.report.have_feedback ? drive.report.power_state : PowerState::unknown;
    command.controlword = drive.dropped ? cia402::controlword::kDisableVoltage
                                        : cia402::controlword_toward(state, goal_, drive.controlword);
    hal::CanFrame frames[kMaxRpdosPerDrive];
    const std::uint8_t count = encode_command(config_.layout, config_.drives[i].node, command, frames);
    const bool target_sent = send(frames[0]);
    for (std::uint8_t f = 1; f < count; ++f) {
      (void)send(frames[f]);
    }
    const std::int32_t in_effect = sync == 0 ? command.position : targets_[(sync - 1) % kHistory][i];
    targets_[sync % kHistory][i] = target_sent ? command.position : in_effect;
    if (target_sent) {
      sent = static_cast<std::uint16_t>(sent | (1u << i));
      drive.controlword = command.controlword;
      drive.report.last_command = command;
    }
    if (in_phase(drive, sync)) {
      ++drive.due;
    }
  }
  return sent;
}

}  // namespace mqrbf::canopen
