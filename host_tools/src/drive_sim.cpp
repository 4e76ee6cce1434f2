#include "mqrbf/sim/drive_sim.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <utility>

namespace mqrbf::sim {
namespace {

using control::NmtCommand;
using control::NmtState;

bool parse_number(std::string_view text, std::uint32_t& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc{} && ptr == end && !text.empty();
}

std::int32_t saturate_counts(double x) {
  constexpr double lo = std::numeric_limits<std::int32_t>::min();
  constexpr double hi = std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(std::llround(std::clamp(x, lo, hi)));
}

}  // namespace

planner::Result<FaultInjection> parse_fault(const std::string& text, std::uint8_t first_node) {
  const auto bad = [&](const std::string& why) {
    return planner::Error{"--fault: '" + text + "': " + why + " (expected [NODE:]heartbeat-stop|fault|silent@SYNC)"};
  };
  std::string_view rest = text;
  FaultInjection fault{.node = first_node};
  if (const std::size_t colon = rest.find(':'); colon != std::string_view::npos) {
    std::uint32_t node = 0;
    if (!parse_number(rest.substr(0, colon), node) || !control::is_node_id(node)) {
      return bad("the node must be 1-127");
    }
    fault.node = static_cast<std::uint8_t>(node);
    rest = rest.substr(colon + 1);
  }
  const std::size_t at = rest.find('@');
  if (at == std::string_view::npos) {
    return bad("no @SYNC");
  }
  const std::string_view kind = rest.substr(0, at);
  if (kind == "heartbeat-stop") {
    fault.kind = FaultKind::heartbeat_stop;
  } else if (kind == "fault") {
    fault.kind = FaultKind::fault;
  } else if (kind == "silent") {
    fault.kind = FaultKind::silent;
  } else {
    return bad("unknown kind '" + std::string(kind) + "'");
  }
  if (!parse_number(rest.substr(at + 1), fault.after_syncs)) {
    return bad("SYNC must be a whole number");
  }
  return fault;
}

DriveSim::DriveSim(hal::CanBus& bus, DriveSimConfig config) : bus_(bus), config_(std::move(config)) {
  for (const std::uint8_t id : config_.nodes) {
    Node node;
    node.r.node = id;
    nodes_.push_back(node);
  }
}

DriveSim::Node* DriveSim::find(std::uint8_t node) {
  for (Node& n : nodes_) {
    if (n.r.node == node) {
      return &n;
    }
  }
  return nullptr;
}

void DriveSim::send(const hal::CanFrame& frame) {
  if (bus_.send(frame) != hal::Status::ok) {
    ++send_failures_;
  }
}

void DriveSim::start(hal::Nanoseconds now) {
  for (Node& node : nodes_) {
    node.r.state = NmtState::boot_up;
    send(control::encode_heartbeat(node.r.node, NmtState::boot_up));
    node.r.state = NmtState::pre_operational;  // CiA 301: straight on after boot-up
    node.next_heartbeat = now + config_.heartbeat_period;
  }
}

void DriveSim::heartbeat(Node& node, hal::Nanoseconds now) {
  if (!node.r.heartbeat_stopped && !node.r.silent) {
    send(control::encode_heartbeat(node.r.node, node.r.state));
  }
  node.next_heartbeat = now + config_.heartbeat_period;
}

void DriveSim::service(hal::Nanoseconds now) {
  for (Node& node : nodes_) {
    if (now >= node.next_heartbeat) {
      heartbeat(node, now);
    }
  }
}

hal::Nanoseconds DriveSim::next_due() const {
  hal::Nanoseconds due = std::numeric_limits<hal::Nanoseconds>::max();
  for (const Node& node : nodes_) {
    due = std::min(due, node.next_heartbeat);
  }
  return due;
}

bool DriveSim::all_stopped() const {
  return !nodes_.empty() && std::all_of(nodes_.begin(), nodes_.end(), [](const Node& n) {
    return n.was_operational && (n.r.state == NmtState::stopped || n.r.silent);
  });
}

std::uint32_t DriveSim::max_syncs() const {
  std::uint32_t most = 0;
  for (const Node& node : nodes_) {
    most = std::max(most, node.r.syncs);
  }
  return most;
}

std::vector<NodeReport> DriveSim::report() const {
  std::vector<NodeReport> out;
  for (const Node& node : nodes_) {
    out.push_back(node.r);
  }
  return out;
}

void DriveSim::handle(const hal::CanFrame& frame, hal::Nanoseconds now) {
  std::uint8_t counter = 0;
  if (control::decode_sync(frame, counter)) {
    on_sync(counter);
    return;
  }
  NmtCommand command{};
  std::uint8_t target = 0;
  if (control::decode_nmt(frame, command, target)) {
    on_nmt(command, target, now);
    return;
  }
  std::uint8_t id = 0;
  control::SdoDownload request;
  if (control::decode_sdo_download(frame, id, request)) {
    Node* node = find(id);
    if (node == nullptr || node->r.silent) {
      return;
    }
    control::SdoResponse response{.index = request.index, .subindex = request.subindex};
    if (request.index != control::kTpdo1CommunicationIndex || request.subindex != control::kTransmissionTypeSubindex) {
      response.aborted = true;
      response.abort_code = control::kSdoAbortNoObject;
    } else if (request.value < 1 || request.value > control::kMaxTransmissionType) {
      response.aborted = true;
      response.abort_code = control::kSdoAbortValueRange;
    } else {
      node->r.transmission_type = request.value;
    }
    send(control::encode_sdo_response(id, response));
    return;
  }
  // Setpoints: an FD frame is the fd profile's, a classic one RPDO1 or RPDO2.
  const control::Profile profile =
      frame.format == hal::FrameFormat::fd ? control::Profile::fd : control::Profile::cia402_ff;
  std::uint8_t from = control::node_of(frame, control::cob::kRpdo1);
  if (from == 0) {
    from = control::node_of(frame, control::cob::kRpdo2);
  }
  Node* node = find(from);
  if (node == nullptr || node->r.silent || node->r.state != NmtState::operational || !node->cycle_open) {
    return;  // PDOs count only while operational, and only after a SYNC
  }
  // Decoding into the cycle's setpoint keeps what RPDO1 and RPDO2 each left.
  if (control::decode_setpoint(profile, frame, id, node->cycle.setpoint)) {
    ++node->cycle.frames;
  }
}

void DriveSim::close_cycle(Node& node) {
  if (!node.cycle_open) {
    return;
  }
  node.cycle_open = false;
  if (node.cycle.frames == 0) {
    ++node.r.empty_cycles;
    return;
  }
  ++node.r.setpoints;
  node.r.last_setpoint = node.cycle.setpoint;
  node.target = node.cycle.setpoint;
  node.have_target = true;
  if (log_) {
    log_(node.cycle);
  }
}

void DriveSim::apply_faults(Node& node) {
  for (const FaultInjection& fault : config_.faults) {
    if (fault.node != node.r.node || node.r.syncs < fault.after_syncs) {
      continue;
    }
    switch (fault.kind) {
      case FaultKind::heartbeat_stop: node.r.heartbeat_stopped = true; break;
      case FaultKind::fault: node.r.fault_active = true; break;
      case FaultKind::silent: node.r.silent = true; break;
    }
  }
}

void DriveSim::on_sync(std::uint8_t counter) {
  for (Node& node : nodes_) {
    if (node.r.silent || node.r.state != NmtState::operational) {
      continue;
    }
    close_cycle(node);
    apply_faults(node);
    if (node.r.silent) {
      continue;
    }
    if (node.last_counter != 0 && counter != control::next_sync_counter(node.last_counter)) {
      ++node.r.sync_gaps;
    }
    node.last_counter = counter;
    // The setpoint of the last cycle takes effect now.
    if (node.have_target) {
      const double target = static_cast<double>(node.target.position);
      if (!node.servo_started) {
        node.position = target;
        node.servo_started = true;
      } else {
        node.position += config_.servo_gain * (target - node.position);
      }
    }
    node.r.actual_position = saturate_counts(node.position);
    ++node.r.syncs;
    if (node.r.syncs % node.r.transmission_type == 0) {
      std::uint16_t status = control::statusword::kOperating;
      if (node.r.fault_active) {
        status = static_cast<std::uint16_t>(status | control::statusword::kFault);
      }
      send(control::encode_feedback(node.r.node, {node.r.actual_position, status, counter}));
      ++node.r.feedback_sent;
    }
    node.cycle = DecodedSetpoint{.node = node.r.node,
                                 .sync = node.r.syncs - 1,
                                 .sync_counter = counter,
                                 .setpoint = {},
                                 .actual_position = node.r.actual_position};
    node.cycle_open = true;
  }
}

void DriveSim::on_nmt(NmtCommand command, std::uint8_t target, hal::Nanoseconds now) {
  for (Node& node : nodes_) {
    if ((target != 0 && target != node.r.node) || node.r.silent) {
      continue;
    }
    NmtState next = node.r.state;
    switch (command) {
      case NmtCommand::start: next = NmtState::operational; break;
      case NmtCommand::stop: next = NmtState::stopped; break;
      case NmtCommand::enter_pre_operational: next = NmtState::pre_operational; break;
      case NmtCommand::reset_node:
      case NmtCommand::reset_communication: next = NmtState::pre_operational; break;
    }
    if (next != NmtState::operational) {
      close_cycle(node);
    }
    if (next == NmtState::operational) {
      node.was_operational = true;
    }
    if (next != node.r.state) {
      node.r.state = next;
      heartbeat(node, now);  // a state change is announced at once, not at the next period
    }
  }
}

}  // namespace mqrbf::sim
