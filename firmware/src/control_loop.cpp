#include "mqrbf/control_loop.hpp"

#include <cmath>
#include <cstdint>

namespace mqrbf::control {
namespace {

bool positive_finite(double x) { return x > 0.0 && std::isfinite(x); }

double seconds(hal::Nanoseconds ns) { return static_cast<double>(ns) / static_cast<double>(hal::kNanosecondsPerSecond); }

double magnitude(double x) { return x < 0.0 ? -x : x; }

}  // namespace

const char* to_string(LoopState state) {
  switch (state) {
    case LoopState::idle: return "idle";
    case LoopState::pre_operational: return "pre-operational";
    case LoopState::running: return "running";
    case LoopState::holding: return "holding";
    case LoopState::finished: return "finished";
    case LoopState::stopping: return "stopping";
    case LoopState::fault: return "fault";
  }
  return "unknown";
}

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::none: return "none";
    case StopReason::drive_not_heard: return "drive not heard at start-up";
    case StopReason::sdo_timeout: return "no SDO response at start-up";
    case StopReason::sdo_aborted: return "SDO refused at start-up";
    case StopReason::drive_not_operational: return "drive did not become operational";
    case StopReason::heartbeat_lost: return "heartbeat lost";
    case StopReason::drive_left_operational: return "drive left operational";
    case StopReason::drive_fault: return "drive fault";
    case StopReason::bus_off: return "bus-off";
    case StopReason::send_failed: return "send failed";
    case StopReason::setpoint_out_of_range: return "setpoint out of drive range";
    case StopReason::requested: return "stop requested";
  }
  return "unknown";
}

const char* to_string(ConfigStatus status) {
  switch (status) {
    case ConfigStatus::ok: return "ok";
    case ConfigStatus::joint_count_mismatch: return "the number of drives is not the trajectory's number of joints";
    case ConfigStatus::bad_node: return "node-ids must be 1-127 and distinct";
    case ConfigStatus::bad_period: return "the period must be positive";
    case ConfigStatus::bad_scale: return "counts per unit must be positive";
    case ConfigStatus::bad_limits: return "velocity, acceleration and jerk limits must be positive";
    case ConfigStatus::bad_feedback_every: return "the TPDO1 transmission type must be 1-240";
    case ConfigStatus::bad_timing: return "bit rates and timeouts must be positive";
    case ConfigStatus::fd_not_enabled: return "the fd profile needs a CAN FD bus";
    case ConfigStatus::over_budget: return "the bus load exceeds the budget";
  }
  return "unknown";
}

ConfigStatus ControlLoop::configure(const LoopConfig& config) {
  configured_ = false;
  if (config.drive_count == 0 || config.drive_count > kMaxJoints || config.drive_count != source_.joint_count()) {
    return ConfigStatus::joint_count_mismatch;
  }
  for (std::size_t i = 0; i < config.drive_count; ++i) {
    const DriveConfig& drive = config.drives[i];
    if (!is_node_id(drive.node)) {
      return ConfigStatus::bad_node;
    }
    for (std::size_t other = 0; other < i; ++other) {
      if (config.drives[other].node == drive.node) {
        return ConfigStatus::bad_node;
      }
    }
    if (!positive_finite(drive.counts_per_unit)) {
      return ConfigStatus::bad_scale;
    }
    if (!positive_finite(drive.limits.velocity) || !positive_finite(drive.limits.acceleration) ||
        !positive_finite(drive.limits.jerk)) {
      return ConfigStatus::bad_limits;
    }
  }
  if (config.period <= 0) {
    return ConfigStatus::bad_period;
  }
  if (config.feedback_every < 1 || config.feedback_every > kMaxTransmissionType) {
    return ConfigStatus::bad_feedback_every;
  }
  if (config.timing.nominal_bitrate == 0 || config.timing.data_bitrate == 0 || config.heartbeat_timeout <= 0 ||
      config.startup_timeout <= 0 || config.heartbeat_period < 0) {
    return ConfigStatus::bad_timing;
  }
  if (config.profile == Profile::fd && !bus_.fd_enabled()) {
    return ConfigStatus::fd_not_enabled;
  }
  load_ = bus_load(TrafficConfig{.profile = config.profile,
                                 .drives = config.drive_count,
                                 .period = config.period,
                                 .timing = config.timing,
                                 .feedback_every = config.feedback_every,
                                 .heartbeat_period = config.heartbeat_period});
  if (load_.total_ppm() > config.load_budget_ppm) {
    return ConfigStatus::over_budget;
  }
  config_ = config;
  if (config_.late_threshold <= 0) {
    config_.late_threshold = config_.period / 10;
  }
  configured_ = true;
  return ConfigStatus::ok;
}

int ControlLoop::joint_of_node(std::uint8_t node) const {
  for (std::size_t i = 0; i < config_.drive_count; ++i) {
    if (config_.drives[i].node == node) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

RunSummary ControlLoop::run() {
  summary_ = RunSummary{};
  if (!configured_) {
    summary_.state = LoopState::fault;
    return summary_;
  }
  summary_.load = load_;
  summary_.drive_count = config_.drive_count;
  drives_ = {};
  history_ = {};
  drives_started_ = false;
  held_ticks_ = 0;
  stop_requested_.store(false, std::memory_order_relaxed);
  for (std::size_t i = 0; i < config_.drive_count; ++i) {
    summary_.drives[i].node = config_.drives[i].node;
  }
  bus_off_baseline_ = bus_.diagnostics().bus_off_count;

  if (start_drives()) {
    run_ticks();
  }
  if (drives_started_) {
    send_to_every_drive(NmtCommand::stop);
  }
  summary_.bus = bus_.diagnostics();
  for (std::size_t i = 0; i < config_.drive_count; ++i) {
    summary_.drives[i].heard = drives_[i].heard;
  }
  return summary_;
}

template <typename Done>
bool ControlLoop::wait_until(Done&& done, StopReason reason_if_not) {
  const hal::Nanoseconds give_up = clock_.now() + config_.startup_timeout;
  for (;;) {
    drain(clock_.now());
    if (summary_.state == LoopState::fault) {
      return false;
    }
    int missing = -1;
    for (std::size_t i = 0; i < config_.drive_count && missing < 0; ++i) {
      if (!done(i)) {
        missing = static_cast<int>(i);
      }
    }
    if (missing < 0) {
      return true;
    }
    if (stop_requested_.load(std::memory_order_relaxed)) {
      fail_startup(StopReason::requested, 0);
      return false;
    }
    const hal::Nanoseconds now = clock_.now();
    if (now >= give_up) {
      fail_startup(reason_if_not, config_.drives[static_cast<std::size_t>(missing)].node);
      return false;
    }
    // Polling at the loop's own period: ManualClock's sleep hook is where a test's
    // drives answer, and on a real bus a millisecond is far below any start-up timeout.
    (void)clock_.sleep_until(now + config_.period);
  }
}

bool ControlLoop::start_drives() {
  summary_.state = LoopState::idle;
  if (!wait_until([&](std::size_t i) { return drives_[i].heard; }, StopReason::drive_not_heard)) {
    return false;
  }
  summary_.state = LoopState::pre_operational;
  for (std::size_t i = 0; i < config_.drive_count; ++i) {
    const SdoDownload request{.index = kTpdo1CommunicationIndex,
                              .subindex = kTransmissionTypeSubindex,
                              .value = config_.feedback_every};
    if (!send(encode_sdo_download(config_.drives[i].node, request))) {
      fail_startup(StopReason::send_failed, config_.drives[i].node);
      return false;
    }
  }
  if (!wait_until([&](std::size_t i) { return drives_[i].sdo_done; }, StopReason::sdo_timeout)) {
    return false;
  }
  drives_started_ = true;
  send_to_every_drive(NmtCommand::start);
  if (summary_.send_failures > 0) {
    fail_startup(StopReason::send_failed, 0);
    return false;
  }
  return wait_until([&](std::size_t i) { return summary_.drives[i].nmt_state == NmtState::operational; },
                    StopReason::drive_not_operational);
}

void ControlLoop::send_to_every_drive(NmtCommand command) {
  for (std::size_t i = 0; i < config_.drive_count; ++i) {
    (void)send(encode_nmt(command, config_.drives[i].node));
  }
}

void ControlLoop::fail_startup(StopReason reason, std::uint8_t node) {
  if (summary_.state != LoopState::fault) {
    summary_.state = LoopState::fault;
    summary_.reason = reason;
    summary_.node = node;
  }
}

bool ControlLoop::send(const hal::CanFrame& frame) {
  const hal::Status status = bus_.send(frame);
  if (status == hal::Status::ok) {
    ++summary_.frames_sent;
    return true;
  }
  ++summary_.send_failures;
  if (summary_.send_status == hal::Status::ok) {
    summary_.send_status = status;
  }
  return false;
}

void ControlLoop::drain(hal::Nanoseconds now) {
  hal::CanFrame frame;
  while (bus_.receive(frame, 0) == hal::Status::ok) {
    ++summary_.frames_received;
    handle(frame, now);
  }
}

void ControlLoop::handle(const hal::CanFrame& frame, hal::Nanoseconds now) {
  std::uint8_t node = 0;
  NmtState nmt{};
  if (decode_heartbeat(frame, node, nmt)) {
    const int joint = joint_of_node(node);
    if (joint < 0) {
      return;
    }
    const auto j = static_cast<std::size_t>(joint);
    drives_[j].heard = true;
    drives_[j].last_heartbeat = now;
    summary_.drives[j].nmt_state = nmt;
    if ((summary_.state == LoopState::running || summary_.state == LoopState::holding) &&
        nmt != NmtState::operational) {
      begin_stop(StopReason::drive_left_operational, node);
    }
    return;
  }
  DriveFeedback feedback;
  if (decode_feedback(frame, node, feedback)) {
    if (const int joint = joint_of_node(node); joint >= 0) {
      handle_feedback(static_cast<std::uint8_t>(joint), feedback);
    }
    return;
  }
  SdoResponse response;
  if (decode_sdo_response(frame, node, response)) {
    const int joint = joint_of_node(node);
    if (joint < 0 || response.index != kTpdo1CommunicationIndex || response.subindex != kTransmissionTypeSubindex) {
      return;
    }
    if (response.aborted) {
      fail_startup(StopReason::sdo_aborted, node);
      return;
    }
    drives_[static_cast<std::size_t>(joint)].sdo_done = true;
  }
}

void ControlLoop::handle_feedback(std::uint8_t joint, const DriveFeedback& feedback) {
  DriveSummary& drive = summary_.drives[joint];
  ++drive.feedback_frames;
  drive.statusword = feedback.statusword;
  drive.actual_position = feedback.actual_position;
  FeedbackRecord record{.joint = joint, .node = drive.node, .feedback = feedback};
  // The newest tick with that counter among the last kHistory: a TPDO1 answers one of
  // the last few SYNCs. The 8-bit counter repeats every 240 ticks, so an answer more
  // than 240 ticks late would be taken for a later tick: kHistory ≪ 240 keeps that to
  // answers 240…240 + kHistory ticks late, which a drive that far behind would
  // hardly send before its heartbeat times out.
  const std::uint32_t newest = summary_.ticks == 0 ? 0 : summary_.ticks - 1;
  for (std::uint32_t age = 0; age < kHistory && age <= newest && !record.matched; ++age) {
    const SentTick& sent = history_[(newest - age) % kHistory];
    if (sent.counter == feedback.sync_counter && sent.tick == newest - age) {
      record.matched = true;
      record.tick = sent.tick;
      record.tracking_error =
          from_counts(feedback.actual_position, config_.drives[joint].counts_per_unit) -
          from_counts(sent.position[joint], config_.drives[joint].counts_per_unit);
    }
  }
  if (record.matched) {
    ++drive.feedback_matched;
    drive.final_tracking_error = record.tracking_error;
    if (magnitude(record.tracking_error) > drive.max_tracking_error) {
      drive.max_tracking_error = magnitude(record.tracking_error);
    }
  }
  if (observer_.on_feedback != nullptr) {
    observer_.on_feedback(observer_.context, record);
  }
  if ((feedback.statusword & statusword::kFault) != 0) {
    if (summary_.state == LoopState::idle || summary_.state == LoopState::pre_operational) {
      fail_startup(StopReason::drive_fault, drive.node);
    } else {
      begin_stop(StopReason::drive_fault, drive.node);  // no-op once stopping
    }
  }
}

void ControlLoop::supervise(hal::Nanoseconds now) {
  if (summary_.state != LoopState::running && summary_.state != LoopState::holding) {
    return;
  }
  const hal::BusDiagnostics diagnostics = bus_.diagnostics();
  if (diagnostics.state == hal::BusState::bus_off || diagnostics.bus_off_count != bus_off_baseline_) {
    begin_stop(StopReason::bus_off, 0);
    return;
  }
  for (std::size_t i = 0; i < config_.drive_count; ++i) {
    if (now - drives_[i].last_heartbeat > config_.heartbeat_timeout) {
      begin_stop(StopReason::heartbeat_lost, config_.drives[i].node);
      return;
    }
  }
  if (stop_requested_.load(std::memory_order_relaxed)) {
    begin_stop(StopReason::requested, 0);
  }
}

void ControlLoop::begin_stop(StopReason reason, std::uint8_t node) {
  if (summary_.state != LoopState::running && summary_.state != LoopState::holding) {
    return;  // already stopping: the first reason is the one reported
  }
  summary_.state = LoopState::stopping;
  summary_.reason = reason;
  summary_.node = node;
  summary_.stop_tick = summary_.ticks;
  // Each ramp starts from the state its drive was last sent, at the tick it was sent.
  for (std::size_t i = 0; i < config_.drive_count; ++i) {
    stop_origin_tick_[i] = last_sent_tick_[i];
    ramps_[i].plan(last_sent_[i], config_.drives[i].limits);
  }
}

bool ControlLoop::compute_tick(std::uint32_t tick, JointState* joints) {
  if (summary_.state == LoopState::stopping) {
    bool at_rest = true;
    for (std::size_t i = 0; i < config_.drive_count; ++i) {
      const double t = seconds(static_cast<hal::Nanoseconds>(tick - stop_origin_tick_[i]) * config_.period);
      joints[i] = ramps_[i].at(t);
      at_rest = at_rest && t >= ramps_[i].duration();
    }
    return at_rest;
  }
  source_.sample(tick, joints);
  return false;
}

void ControlLoop::run_ticks() {
  summary_.state = LoopState::running;
  source_.sample(0, last_sent_.data());
  last_sent_tick_ = {};
  const hal::Nanoseconds start = clock_.now() + config_.period;
  const std::uint32_t last_tick = source_.last_tick();
  for (std::uint32_t tick = 0;; ++tick) {
    const hal::Nanoseconds deadline = start + static_cast<hal::Nanoseconds>(tick) * config_.period;
    (void)clock_.sleep_until(deadline);
    const hal::Nanoseconds woke = clock_.now();
    const hal::Nanoseconds lateness = woke > deadline ? woke - deadline : 0;
    if (lateness > config_.late_threshold) {
      ++summary_.late_ticks;
    }
    if (lateness > summary_.worst_lateness) {
      summary_.worst_lateness = lateness;
      summary_.worst_tick = tick;
    }
    drain(woke);
    supervise(woke);

    const LoopState sent_in = summary_.state;
    const bool at_rest = compute_tick(tick, current_.data());
    bool in_range = true;
    for (std::size_t i = 0; i < config_.drive_count; ++i) {
      if (!to_drive_setpoint(current_[i], config_.drives[i].counts_per_unit, setpoints_[i])) {
        in_range = false;
      }
    }
    if (!in_range && sent_in != LoopState::stopping) {
      // Never send a setpoint that does not fit: ramp down from the last one sent instead.
      begin_stop(StopReason::setpoint_out_of_range, 0);
      (void)compute_tick(tick, current_.data());
      for (std::size_t i = 0; i < config_.drive_count; ++i) {
        (void)to_drive_setpoint(current_[i], config_.drives[i].counts_per_unit, setpoints_[i]);
      }
    }
    send_tick(tick, deadline, lateness, sent_in);
    ++summary_.ticks;

    if (summary_.state == LoopState::stopping) {
      if (at_rest && sent_in == LoopState::stopping) {
        summary_.state = LoopState::fault;
        return;
      }
    } else if (summary_.state == LoopState::running && tick >= last_tick) {
      summary_.state = LoopState::holding;
    } else if (summary_.state == LoopState::holding && ++held_ticks_ >= config_.hold_ticks) {
      summary_.state = LoopState::finished;
      return;
    }
  }
}

void ControlLoop::send_tick(std::uint32_t tick, hal::Nanoseconds deadline, hal::Nanoseconds lateness,
                            LoopState state) {
  const std::uint8_t counter = sync_counter_of_tick(tick);
  bool sent = send(encode_sync(counter));
  if (!sent) {
    ++summary_.sync_failures;
  } else {
    hal::CanFrame frames[2];
    for (std::size_t i = 0; i < config_.drive_count; ++i) {
      const std::uint8_t count = encode_setpoint(config_.profile, config_.drives[i].node, setpoints_[i], frames);
      // The first frame carries the position: a drive that got it follows this tick,
      // even when another drive's frame was refused, and its stop ramp starts here.
      const bool position_sent = send(frames[0]);
      bool drive_sent = position_sent;
      for (std::uint8_t f = 1; f < count; ++f) {
        drive_sent = send(frames[f]) && drive_sent;
      }
      if (position_sent) {
        summary_.drives[i].last_setpoint = setpoints_[i];
        last_sent_[i] = current_[i];
        last_sent_tick_[i] = tick;
      }
      sent = drive_sent && sent;
    }
  }
  if (sent) {
    SentTick& slot = history_[tick % kHistory];
    slot.tick = tick;
    slot.counter = counter;
    for (std::size_t i = 0; i < config_.drive_count; ++i) {
      slot.position[i] = setpoints_[i].position;
    }
  } else {
    history_[tick % kHistory].counter = 0;
    begin_stop(summary_.send_status == hal::Status::bus_off ? StopReason::bus_off : StopReason::send_failed, 0);
  }
  if (observer_.on_tick != nullptr) {
    const TickRecord record{.tick = tick,
                            .sync_counter = counter,
                            .state = state,
                            .deadline = deadline,
                            .lateness = lateness,
                            .sent = sent,
                            .joint_count = config_.drive_count,
                            .joints = current_.data(),
                            .setpoints = setpoints_.data()};
    observer_.on_tick(observer_.context, record);
  }
}

}  // namespace mqrbf::control
