// mqrbf drive-sim: simulated joint drives on a SocketCAN interface (sim/drive_sim.hpp),
// for `mqrbf run` to talk to where there is no robot.

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <csignal>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "can_options.hpp"
#include "commands.hpp"
#include "mqrbf/hal/linux/posix_clock.hpp"
#include "mqrbf/hal/linux/socketcan_bus.hpp"
#include "mqrbf/sim/drive_sim.hpp"

namespace mqrbf::cli {
namespace {

struct DriveSimOptions {
  std::string iface = "vcan0";
  std::string nodes = "1-6";
  std::string log_path;
  std::vector<std::string> faults;
  std::uint32_t max_syncs = 0;
  std::string heartbeat_period = "50ms";
  std::string idle_timeout = "10s";
  double servo_gain = 0.5;
  int receive_buffer = 8 << 20;
};

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

void write_log(const std::string& path, const std::vector<sim::DecodedSetpoint>& rows) {
  std::ofstream out(path);
  out << "node,sync,counter,frames,position,velocity,acceleration,jerk,actual\n";
  for (const sim::DecodedSetpoint& r : rows) {
    out << int(r.node) << ',' << r.sync << ',' << int(r.sync_counter) << ',' << int(r.frames) << ','
        << r.setpoint.position << ',' << r.setpoint.velocity << ',' << r.setpoint.acceleration << ','
        << r.setpoint.jerk << ',' << r.actual_position << '\n';
  }
}

int run(const DriveSimOptions& options) {
  const planner::Result<std::vector<std::uint8_t>> nodes = parse_nodes(options.nodes, "--nodes");
  if (!nodes) return report_error(nodes.error().message, kExitBadInput);
  const planner::Result<hal::Nanoseconds> heartbeat = parse_duration(options.heartbeat_period, "--heartbeat-period");
  if (!heartbeat) return report_error(heartbeat.error().message, kExitBadInput);
  const planner::Result<hal::Nanoseconds> idle = parse_duration(options.idle_timeout, "--idle-timeout");
  if (!idle) return report_error(idle.error().message, kExitBadInput);
  if (!(options.servo_gain > 0.0 && options.servo_gain <= 1.0)) {
    return report_error("--servo-gain: must be in (0, 1]", kExitBadInput);
  }
  sim::DriveSimConfig config;
  config.nodes = *nodes;
  config.heartbeat_period = *heartbeat;
  config.servo_gain = options.servo_gain;
  for (const std::string& text : options.faults) {
    planner::Result<sim::FaultInjection> fault = sim::parse_fault(text, config.nodes.front());
    if (!fault) return report_error(fault.error().message, kExitBadInput);
    if (std::find(config.nodes.begin(), config.nodes.end(), fault->node) == config.nodes.end()) {
      return report_error("--fault: '" + text + "': node " + std::to_string(fault->node) + " is not simulated",
                          kExitBadInput);
    }
    config.faults.push_back(*fault);
  }

  hal::linux_host::SocketCanBus::OpenResult opened = hal::linux_host::SocketCanBus::open(
      options.iface, {.receive_buffer_bytes = options.receive_buffer});
  if (!opened.bus) return report_error("--iface: " + opened.message, kExitBadInput);
  hal::linux_host::SocketCanBus& bus = *opened.bus;

  std::vector<sim::DecodedSetpoint> rows;
  rows.reserve(1 << 16);
  sim::DriveSim drives(bus, config);
  if (!options.log_path.empty()) {
    drives.set_log([&rows](const sim::DecodedSetpoint& d) { rows.push_back(d); });
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  // Readiness for scripts: the drives are on the bus from here on.
  std::cerr << "drive-sim: nodes " << options.nodes << " on " << options.iface << std::endl;

  hal::Nanoseconds now = hal::linux_host::monotonic_now();
  hal::Nanoseconds last_frame = now;
  drives.start(now);
  const char* why = "stopped by NMT";
  for (;;) {
    if (g_stop.load()) { why = "signal"; break; }
    if (drives.all_stopped()) break;
    if (options.max_syncs > 0 && drives.max_syncs() >= options.max_syncs) { why = "--max-syncs reached"; break; }
    if (now - last_frame > *idle) { why = "--idle-timeout: no frames"; break; }
    const hal::Nanoseconds wait = std::min<hal::Nanoseconds>(drives.next_due() - now, 100 * hal::kNanosecondsPerMillisecond);
    hal::CanFrame frame;
    const hal::Status status = bus.receive(frame, wait > 0 ? wait : 0);
    now = hal::linux_host::monotonic_now();
    if (status == hal::Status::ok) {
      last_frame = now;
      drives.handle(frame, now);
      // Take everything already queued before the heartbeats: SYNC and its PDOs belong together.
      while (bus.receive(frame, 0) == hal::Status::ok) drives.handle(frame, now);
    } else if (status != hal::Status::timeout) {
      return report_error("--iface: " + options.iface + ": " + hal::to_string(status), kExitBadInput);
    }
    drives.service(now);
  }
  if (!options.log_path.empty()) write_log(options.log_path, rows);

  std::cout << "drive-sim: " << why << "\n";
  std::cout << "node  nmt              syncs  gaps  setpoints  empty  TPDO1  tt  position  fault\n";
  for (const sim::NodeReport& n : drives.report()) {
    char line[160];
    std::snprintf(line, sizeof line, "%-4d  %-15s  %5u  %4u  %9u  %5u  %5u  %2d  %8d  %s\n", n.node,
                  to_string(n.state), n.syncs, n.sync_gaps, n.setpoints, n.empty_cycles, n.feedback_sent,
                  n.transmission_type, n.actual_position,
                  n.silent ? "silent" : n.heartbeat_stopped ? "heartbeat stopped" : n.fault_active ? "fault" : "-");
    std::cout << line;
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
      "drive-sim", "Simulated joint drives on a SocketCAN interface: heartbeat, NMT, setpoints per SYNC, servo, TPDO1");
  command->footer(
      "Example:\n  mqrbf drive-sim --iface vcan0 --nodes 1-6 --log sim.csv --fault 3:heartbeat-stop@2000\n"
      "Runs until every node has been stopped by NMT, --max-syncs, --idle-timeout or a signal.\n"
      "Faults: [NODE:]heartbeat-stop@N (heartbeat stops), [NODE:]fault@N (status word fault bit),\n"
      "[NODE:]silent@N (the node goes silent); N counts SYNCs from NMT start; NODE defaults to the first.");
  command->add_option("--iface", options->iface, "SocketCAN interface")->capture_default_str();
  command->add_option("--nodes", options->nodes, "Node-ids to simulate")->capture_default_str();
  command->add_option("--log", options->log_path, "CSV of every decoded setpoint: node, SYNC number and counter, counts");
  command->add_option("--fault", options->faults, "Fault to inject (repeatable)");
  command->add_option("--max-syncs", options->max_syncs, "Stop after this many SYNCs (0: no limit)")->capture_default_str();
  command->add_option("--heartbeat-period", options->heartbeat_period, "Heartbeat producer time")->capture_default_str();
  command->add_option("--idle-timeout", options->idle_timeout, "Stop after this long without a frame")->capture_default_str();
  command->add_option("--receive-buffer", options->receive_buffer,
                      "SO_RCVBUF in bytes (capped by net.core.rmem_max): room for a late controller's burst")
      ->capture_default_str();
  command->add_option("--servo-gain", options->servo_gain, "Position loop gain per SYNC, (0, 1]")->capture_default_str();
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
