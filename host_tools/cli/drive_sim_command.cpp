// mqrbf drive-sim: simulated CiA 402 servo drives on a SocketCAN interface
// (sim/drive_sim.hpp, docs/drive-sim.md), for `mqrbf run` to talk to where there is no robot.

#include <algorithm>
#include <atomic>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "can_options.hpp"
#include "commands.hpp"
#include "mqrbf/hal/linux/posix_clock.hpp"
#include "mqrbf/hal/linux/socketcan_bus.hpp"
#include "mqrbf/planner/text_format.hpp"
#include "mqrbf/sim/drive_sim.hpp"

namespace mqrbf::cli {
namespace {

struct DriveSimOptions {
  std::string iface = "vcan0";
  std::string nodes = "1-6";
  std::string log_path;
  std::vector<std::string> faults;
  std::string start_position = "0";
  std::string heartbeat = "0";
  double servo_gain = 0.5;
  bool no_strict_sync = false;
  std::string device_type = "0x00020192";
  std::string identity = "0:0x402:1";
  std::uint32_t max_syncs = 0;
  std::string idle_timeout = "10s";
  int receive_buffer = 8 << 20;
};

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

// Decimal, or hexadecimal with 0x.
bool parse_u32(std::string_view text, std::uint32_t& out) {
  int base = 10;
  if (text.starts_with("0x") || text.starts_with("0X")) {
    text.remove_prefix(2);
    base = 16;
  }
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out, base);
  return !text.empty() && ec == std::errc{} && ptr == text.data() + text.size();
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  for (;;) {
    const std::size_t at = text.find(separator);
    parts.push_back(text.substr(0, at));
    if (at == std::string_view::npos) return parts;
    text.remove_prefix(at + 1);
  }
}

planner::Result<std::vector<std::int32_t>> parse_start_positions(const std::string& text, std::size_t nodes) {
  std::vector<std::int32_t> out;
  for (const std::string_view item : split(text, ',')) {
    std::int32_t v = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc{} || ptr != item.data() + item.size()) {
      return planner::Error{"--start-position: '" + std::string(item) + "' is not a whole number of counts (int32)"};
    }
    out.push_back(v);
  }
  if (out.size() == 1) out.resize(nodes, out.front());
  if (out.size() != nodes) {
    return planner::Error{"--start-position: " + std::to_string(out.size()) + " values for " + std::to_string(nodes) +
                          " nodes (give one for all, or one per node)"};
  }
  return out;
}

// "0" (none, as CiA 301 powers up) or a duration such as "100ms", "0.5s": the initial
// 0x1017. A bare "100" (it used to be milliseconds) is refused with the hint (units.hpp).
planner::Result<std::uint16_t> parse_heartbeat(const std::string& text) {
  if (text == "0") return std::uint16_t{0};
  const planner::Result<hal::Nanoseconds> ns = parse_duration(text, "--heartbeat");
  if (!ns) return ns.error();
  if (*ns % hal::kNanosecondsPerMillisecond != 0 || *ns / hal::kNanosecondsPerMillisecond > 0xFFFF) {
    return planner::Error{"--heartbeat: '" + text + "' is not a whole number of milliseconds up to 65535 (0x1017)"};
  }
  return static_cast<std::uint16_t>(*ns / hal::kNanosecondsPerMillisecond);
}

// VENDOR:PRODUCT:REVISION[:SERIAL]; without a serial, each node's serial is its node-id.
planner::Result<sim::Identity> parse_identity(const std::string& text, bool& has_serial) {
  const std::vector<std::string_view> parts = split(text, ':');
  sim::Identity id;
  std::uint32_t* fields[] = {&id.vendor_id, &id.product_code, &id.revision, &id.serial};
  if (parts.size() < 3 || parts.size() > 4) {
    return planner::Error{"--identity: '" + text + "': expected VENDOR:PRODUCT:REVISION[:SERIAL]"};
  }
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!parse_u32(parts[i], *fields[i])) {
      return planner::Error{"--identity: '" + std::string(parts[i]) + "' is not a 32-bit number (decimal or 0x…)"};
    }
  }
  has_serial = parts.size() == 4;
  return id;
}

std::string csv(const std::vector<sim::SyncRecord>& rows) {
  std::ostringstream out;
  out << "node,sync,counter,state,controlword,target_position,velocity_offset,torque_offset,acceleration,jerk,"
         "actual_position,rpdo_frames\n";
  for (const sim::SyncRecord& r : rows) {
    const std::string controlword = planner::printf_string("0x%04X", r.controlword);
    out << int(r.node) << ',' << r.sync << ',';
    if (r.counter >= 0) out << r.counter;
    out << ',' << to_string(r.state) << ',' << controlword << ',' << r.target_position << ',' << r.velocity_offset
        << ',' << r.torque_offset << ',' << r.acceleration << ',' << r.jerk << ',' << r.actual_position << ','
        << int(r.rpdo_frames) << '\n';
  }
  return out.str();
}

std::string faults_column(const sim::NodeReport& n) {
  std::string text;
  for (const sim::FaultKind kind : n.faults) {
    text += (text.empty() ? "" : ",") + std::string(to_string(kind));
  }
  if (n.error_code != 0) {
    text += planner::printf_string("%sEMCY 0x%04X", text.empty() ? "" : " ", n.error_code);
  }
  if (n.twin) text = "twin" + (text.empty() ? "" : " " + text);
  return text.empty() ? "-" : text;
}

int run(const DriveSimOptions& options) {
  const planner::Result<std::vector<std::uint8_t>> nodes = parse_nodes(options.nodes, "--nodes");
  if (!nodes) return report_error(nodes.error().message, kExitBadInput);
  const planner::Result<hal::Nanoseconds> idle = parse_duration(options.idle_timeout, "--idle-timeout");
  if (!idle) return report_error(idle.error().message, kExitBadInput);
  if (!(options.servo_gain > 0.0 && options.servo_gain <= 1.0)) {
    return report_error("--servo-gain: must be in (0, 1]", kExitBadInput);
  }
  const planner::Result<std::vector<std::int32_t>> starts = parse_start_positions(options.start_position, nodes->size());
  if (!starts) return report_error(starts.error().message, kExitBadInput);
  const planner::Result<std::uint16_t> heartbeat = parse_heartbeat(options.heartbeat);
  if (!heartbeat) return report_error(heartbeat.error().message, kExitBadInput);
  sim::DriveSimConfig config;
  if (!parse_u32(options.device_type, config.device_type)) {
    return report_error("--device-type: '" + options.device_type + "' is not a 32-bit number (decimal or 0x…)",
                        kExitBadInput);
  }
  bool has_serial = false;
  const planner::Result<sim::Identity> identity = parse_identity(options.identity, has_serial);
  if (!identity) return report_error(identity.error().message, kExitBadInput);
  for (std::size_t i = 0; i < nodes->size(); ++i) {
    sim::NodeConfig node{.node = (*nodes)[i], .start_position = (*starts)[i], .identity = *identity};
    if (!has_serial) node.identity.serial = node.node;
    config.nodes.push_back(node);
  }
  config.heartbeat_ms = *heartbeat;
  config.servo_gain = options.servo_gain;
  config.strict_sync_length = !options.no_strict_sync;
  for (const std::string& text : options.faults) {
    planner::Result<sim::FaultInjection> fault = sim::parse_fault(text, nodes->front());
    if (!fault) return report_error(fault.error().message, kExitBadInput);
    if (std::find(nodes->begin(), nodes->end(), fault->node) == nodes->end()) {
      return report_error("--fault: '" + text + "': node " + std::to_string(fault->node) + " is not simulated",
                          kExitBadInput);
    }
    config.faults.push_back(*fault);
  }

  hal::linux_host::SocketCanBus::OpenResult opened =
      hal::linux_host::SocketCanBus::open(options.iface, {.receive_buffer_bytes = options.receive_buffer});
  if (!opened.bus) return report_error("--iface: " + opened.message, kExitBadInput);
  hal::linux_host::SocketCanBus& bus = *opened.bus;

  std::vector<sim::SyncRecord> rows;
  sim::DriveSim drives(bus, config);
  if (!options.log_path.empty()) {
    rows.reserve(1 << 16);
    drives.set_log([&rows](const sim::SyncRecord& r) { rows.push_back(r); });
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  // Readiness for scripts: the drives are on the bus from here on.
  std::cerr << "drive-sim: nodes " << options.nodes << " on " << options.iface << std::endl;

  hal::Nanoseconds now = hal::linux_host::monotonic_now();
  hal::Nanoseconds last_frame = now;
  drives.start(now);
  const char* why = "every node was operational, then disabled and left by NMT";
  for (;;) {
    if (g_stop.load()) { why = "signal"; break; }
    if (drives.done()) break;
    if (options.max_syncs > 0 && drives.max_syncs() >= options.max_syncs) { why = "--max-syncs reached"; break; }
    if (now - last_frame > *idle) { why = "--idle-timeout: no frames"; break; }
    const hal::Nanoseconds wait =
        std::clamp<hal::Nanoseconds>(drives.next_due() - now, 0, 100 * hal::kNanosecondsPerMillisecond);
    hal::CanFrame frame;
    const hal::Status status = bus.receive(frame, wait);
    now = hal::linux_host::monotonic_now();
    if (status == hal::Status::ok) {
      last_frame = now;
      drives.handle(frame, now);
      // Take everything already queued before the timers: a SYNC and its PDOs belong together.
      while (bus.receive(frame, 0) == hal::Status::ok) drives.handle(frame, now);
    } else if (status != hal::Status::timeout) {
      return report_error("--iface: " + options.iface + ": " + hal::to_string(status), kExitBadInput);
    }
    drives.service(now);
  }
  if (!options.log_path.empty()) {
    if (const int code = write_output(options.log_path, csv(rows)); code != kExitOk) return code;
  }

  std::cout << "drive-sim: " << why << "\n";
  std::cout << "node  nmt              402 state               syncs  gaps  setpoints  TPDOs  EMCYs    position  faults\n";
  for (const sim::NodeReport& n : drives.report()) {
    std::cout << planner::printf_string("%-4d  %-15s  %-22s  %5u  %4u  %9u  %5u  %5u  %10d  %s\n", n.node,
                                        to_string(n.nmt), to_string(n.state), n.syncs, n.sync_gaps, n.setpoints,
                                        n.tpdos_sent, n.emcys_sent, n.actual_position, faults_column(n).c_str());
  }
  const hal::BusDiagnostics diagnostics = bus.diagnostics();
  std::cout << "send failures: " << drives.send_failures() << ", back-offs: " << diagnostics.tx_backoffs
            << ", frames dropped before they were read: " << diagnostics.rx_overflows << '\n';
  return kExitOk;
}

}  // namespace

Runner add_drive_sim_command(CLI::App& app) {
  auto options = std::make_shared<DriveSimOptions>();
  CLI::App* command = app.add_subcommand(
      "drive-sim", "Simulated CiA 402 servo drives (CSP) on a SocketCAN interface: SDO, NMT, PDOs, heartbeat, EMCY");
  command->footer(
      "Example:\n  mqrbf drive-sim --iface vcan0 --nodes 1-6 --start-position 0,500,-200,0,0,0 --log sim.csv \\\n"
      "    --fault 3:following-error@2000 --fault 5:sdo-abort=0x6060:0:0x06090030\n"
      "Each node powers up in Switch on disabled with the CiA 402 default PDOs (RPDO1 controlword, TPDO1\n"
      "statusword) and follows 0x607A only in Operation enabled with mode 8; docs/drive-sim.md.\n"
      "Runs until every node has been operational and then left disabled and NMT stopped or pre-operational,\n"
      "or --max-syncs, --idle-timeout or a signal.\n"
      "Faults ([NODE:], default the first node; N counts SYNCs while operational, from 0):\n"
      "  over-current@N, following-error@N, emcy-warning@N, switch-on-disabled@N, silent@N,\n"
      "  heartbeat-stop@N, node-id-collision@N (@0: from power-up), sdo-abort=INDEX:SUB[:CODE] (hex).");
  command->add_option("--iface", options->iface, "SocketCAN interface")->capture_default_str();
  command->add_option("--nodes", options->nodes, "Node-ids to simulate")->capture_default_str();
  command->add_option("--log", options->log_path,
                      "CSV, one row per node and SYNC: counter, 402 state, the values actuated, actual position");
  command->add_option("--fault", options->faults, "Fault to inject (repeatable)");
  command->add_option("--start-position", options->start_position,
                      "Where each axis stands at power-up, counts: one value for all or a comma list per node")
      ->capture_default_str();
  command
      ->add_option("--heartbeat", options->heartbeat,
                   "Initial heartbeat producer time 0x1017, a duration (100ms; 0: off)")
      ->type_name("DURATION")
      ->capture_default_str();
  command->add_option("--servo-gain", options->servo_gain, "Position loop gain per SYNC, (0, 1]")->capture_default_str();
  command->add_flag("--no-strict-sync", options->no_strict_sync,
                    "Accept a SYNC of the wrong length for 0x1019 (default: EMCY 0x8240 and the SYNC is ignored)");
  command->add_option("--device-type", options->device_type, "0x1000 device type")->capture_default_str();
  command->add_option("--identity", options->identity,
                      "0x1018 VENDOR:PRODUCT:REVISION[:SERIAL] (serial default: the node-id)")
      ->capture_default_str();
  command->add_option("--max-syncs", options->max_syncs, "Stop after this many SYNCs (0: no limit)")->capture_default_str();
  command->add_option("--idle-timeout", options->idle_timeout, "Stop after this long without a frame")
      ->type_name("DURATION")
      ->capture_default_str();
  command->add_option("--receive-buffer", options->receive_buffer,
                      "SO_RCVBUF in bytes (capped by net.core.rmem_max): room for a late controller's burst")
      ->capture_default_str();
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
