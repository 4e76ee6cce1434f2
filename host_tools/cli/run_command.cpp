// mqrbf run: the Linux controller. Parses and checks a blob, runs the firmware's control
// loop over SocketCAN with the POSIX clock, and prints what happened.

#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "blob_report.hpp"
#include "can_options.hpp"
#include "commands.hpp"
#include "mqrbf/blob.hpp"
#include "mqrbf/bus_load.hpp"
#include "mqrbf/control_loop.hpp"
#include "mqrbf/hal/linux/posix_clock.hpp"
#include "mqrbf/hal/linux/socketcan_bus.hpp"
#include "mqrbf/planner/blob_evaluator.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/scalar_type.hpp"

namespace mqrbf::cli {
namespace {

using control::ConfigStatus;
using control::LoopState;
using control::Profile;

// Exit statuses beyond commands.hpp's: why the loop did not finish.
constexpr int kExitStopped = 3;       // a fault during the run: controlled stop
constexpr int kExitNotStarted = 4;    // start-up failed (drives not heard, SDO, NMT): nothing moved

struct RunOptions {
  std::string blob_path;
  std::string iface = "vcan0";
  std::string period = "1ms";
  std::string profile = "fd";
  std::string nodes = "1-6";
  std::string log_path;
  double budget_percent = 70.0;
  std::vector<double> scale{1000.0};
  std::uint32_t bitrate = 1'000'000;
  std::uint32_t data_bitrate = 5'000'000;
  unsigned feedback_every = 10;
  std::string heartbeat_timeout = "250ms";
  std::string heartbeat_period = "50ms";
  std::string startup_timeout = "5s";
  std::uint32_t hold_ticks = 100;
  bool realtime = true;
};

// The one loop of this process, for the signal handler.
control::ControlLoop* g_loop = nullptr;
extern "C" void request_stop(int) {
  if (g_loop != nullptr) g_loop->request_stop();
}

// One row of run.csv, kept in memory during the run and written afterwards: no file
// I/O inside the loop's period.
struct TickRow {
  std::uint32_t tick;
  std::uint8_t counter;
  LoopState state;
  hal::Nanoseconds lateness;
  bool sent;
  std::array<control::DriveSetpoint, kMaxJoints> setpoints;
};

struct Recorder {
  std::vector<TickRow> rows;
  std::uint8_t joints = 0;
  static void on_tick(void* self, const control::TickRecord& r) {
    auto& recorder = *static_cast<Recorder*>(self);
    TickRow row{r.tick, r.sync_counter, r.state, r.lateness, r.sent, {}};
    for (std::size_t i = 0; i < r.joint_count; ++i) row.setpoints[i] = r.setpoints[i];
    recorder.rows.push_back(row);
  }
};

std::optional<Profile> parse_profile(const std::string& text) {
  if (text == "cia402") return Profile::cia402;
  if (text == "cia402-ff") return Profile::cia402_ff;
  if (text == "fd") return Profile::fd;
  return std::nullopt;
}

std::string percent(std::uint64_t ppm) {
  char text[16];
  std::snprintf(text, sizeof text, "%.1f %%", static_cast<double>(ppm) / 1e4);
  return text;
}

std::string bitrate(std::uint32_t bits_per_second) {
  char text[24];
  std::snprintf(text, sizeof text, "%g Mbit/s", bits_per_second / 1e6);
  return text;
}

// "bus load 95.8 % exceeds the budget of 70 %: would fit: --period 1.373ms, or --profile fd (58.3 %)".
std::string over_budget_message(const control::TrafficConfig& traffic, std::uint64_t budget_ppm) {
  const control::BusLoad load = control::bus_load(traffic);
  const control::FitAdvice advice = control::advise_fit(traffic, budget_ppm);
  std::ostringstream out;
  out << "--budget: bus load " << percent(load.total_ppm()) << " of " << bitrate(traffic.timing.nominal_bitrate)
      << " (profile " << to_string(traffic.profile) << ", " << int(traffic.drives) << " drives, period "
      << format_duration(traffic.period) << ", TPDO1 every " << int(traffic.feedback_every)
      << " SYNC) exceeds the budget of " << percent(budget_ppm) << "; would fit:";
  const char* separator = " ";
  if (advice.min_period > 0) {
    out << separator << "--period " << static_cast<double>(advice.min_period) / 1e6 << "ms or longer";
    separator = ", or ";
  }
  if (advice.single_pdo_ppm > 0 && advice.single_pdo_ppm <= budget_ppm) {
    out << separator << "one PDO: --profile cia402 (" << percent(advice.single_pdo_ppm) << ")";
    separator = ", or ";
  }
  if (advice.fd_ppm > 0 && advice.fd_ppm <= budget_ppm) {
    out << separator << "CAN FD: --profile fd (" << percent(advice.fd_ppm) << " at "
        << bitrate(traffic.timing.data_bitrate) << " data)";
    separator = ", or ";
  }
  control::TrafficConfig rare_feedback = traffic;
  rare_feedback.feedback_every = control::kMaxTransmissionType;
  if (traffic.feedback_every < control::kMaxTransmissionType &&
      control::bus_load(rare_feedback).total_ppm() <= budget_ppm) {
    out << separator << "fewer TPDO1: a larger --feedback-every";
  }
  return out.str();
}

void write_log(const std::string& path, const Recorder& recorder) {
  std::ofstream out(path);
  out << "tick,sync,state,lateness_ns,sent";
  for (int i = 1; i <= recorder.joints; ++i) {
    out << ",position" << i << ",velocity" << i << ",acceleration" << i << ",jerk" << i;
  }
  out << '\n';
  for (const TickRow& row : recorder.rows) {
    out << row.tick << ',' << int(row.counter) << ',' << to_string(row.state) << ',' << row.lateness << ','
        << (row.sent ? 1 : 0);
    for (std::size_t i = 0; i < recorder.joints; ++i) {
      const control::DriveSetpoint& s = row.setpoints[i];
      out << ',' << s.position << ',' << s.velocity << ',' << s.acceleration << ',' << s.jerk;
    }
    out << '\n';
  }
}

void print_summary(std::ostream& out, const RunOptions& options, const control::LoopConfig& config,
                   const control::RunSummary& s, AngleUnits units, const std::string& realtime) {
  const char* u = units == AngleUnits::deg ? "deg" : "rad";
  out << "run: " << options.blob_path << " on " << options.iface << ", profile " << to_string(config.profile)
      << ", period " << format_duration(config.period) << ", " << int(config.drive_count) << " drives\n";
  out << "realtime: " << realtime << '\n';
  out << "bus load: " << percent(s.load.total_ppm()) << " of " << bitrate(config.timing.nominal_bitrate);
  if (config.profile == Profile::fd) out << " (data phase " << bitrate(config.timing.data_bitrate) << ")";
  out << ", budget " << percent(config.load_budget_ppm) << ": SYNC " << percent(s.load.sync_ppm) << ", setpoints "
      << percent(s.load.setpoint_ppm) << ", TPDO1 " << percent(s.load.feedback_ppm) << ", heartbeats "
      << percent(s.load.heartbeat_ppm) << '\n';
  out << "state: " << to_string(s.state);
  if (s.reason != control::StopReason::none) {
    out << " (" << to_string(s.reason);
    if (s.node != 0) out << ", node " << int(s.node);
    if (s.reason == control::StopReason::send_failed) out << ": " << hal::to_string(s.send_status);
    if (s.ticks > 0) out << ", controlled stop from tick " << s.stop_tick;
    out << ")";
  }
  out << '\n';
  out << "ticks: " << s.ticks << ", late ticks: " << s.late_ticks << " (later than "
      << format_duration(config.late_threshold > 0 ? config.late_threshold : config.period / 10)
      << "), worst lateness: " << format_duration(s.worst_lateness) << " at tick " << s.worst_tick << '\n';
  out << "frames: sent " << s.frames_sent << ", received " << s.frames_received << ", SYNC failures "
      << s.sync_failures << ", send failures " << s.send_failures << ", back-offs " << s.bus.tx_backoffs
      << ", queue full " << s.bus.tx_queue_full << ", receive overflows " << s.bus.rx_overflows << "; bus " << hal::to_string(s.bus.state) << ", bus-off "
      << s.bus.bus_off_count << '\n';
  out << "drive  node  nmt              status  position [" << u << "]  setpoint [" << u
      << "]  max tracking error [" << u << "]  final [" << u << "]  TPDO1\n";
  for (std::size_t i = 0; i < s.drive_count; ++i) {
    const control::DriveSummary& d = s.drives[i];
    const double scale = config.drives[i].counts_per_unit;
    char line[200];
    std::snprintf(line, sizeof line, "q%-4zu  %-4d  %-15s  0x%04X  %13.4f  %13.4f  %24.4f  %10.4f  %u\n", i + 1,
                  d.node, d.heard ? to_string(d.nmt_state) : "not heard", d.statusword,
                  control::from_counts(d.actual_position, scale), control::from_counts(d.last_setpoint.position, scale),
                  d.max_tracking_error, d.final_tracking_error, d.feedback_matched);
    out << line;
  }
}

// The evaluator is the blob's format's (blob_evaluator.cpp instantiates them all); the
// loop is not a template, it asks the SetpointSource interface.
int run_with(const RunOptions& options, const BlobView& view, control::LoopConfig config,
             planner::BlobEvaluator& evaluator) {
  if (const Status status = evaluator.init(view, config.period); !status.ok()) {
    return report_error(options.blob_path + ": " + status.str() + " (" + describe(status.code()) + ")", kExitBadInput);
  }
  std::array<control::JointLimits, kMaxJoints> limits{};
  if (!evaluator.limits(view, limits.data())) {
    return report_error(options.blob_path + ": the blob has no limits; the controlled stop needs them "
                        "(export from a plan with limits)", kExitBadInput);
  }
  for (std::size_t i = 0; i < config.drive_count; ++i) config.drives[i].limits = limits[i];
  const control::SetpointSource& source = evaluator;

  const control::TrafficConfig traffic{.profile = config.profile,
                                       .drives = config.drive_count,
                                       .period = config.period,
                                       .timing = config.timing,
                                       .feedback_every = config.feedback_every,
                                       .heartbeat_period = config.heartbeat_period};
  // Arithmetic only: refused before the bus is opened.
  if (control::bus_load(traffic).total_ppm() > config.load_budget_ppm) {
    return report_error(over_budget_message(traffic, config.load_budget_ppm), kExitBadInput);
  }
  hal::linux_host::SocketCanBus::OpenResult opened = hal::linux_host::SocketCanBus::open(options.iface);
  if (!opened.bus) {
    return report_error("--iface: " + opened.message, kExitBadInput);
  }
  hal::linux_host::SocketCanBus& bus = *opened.bus;
  hal::linux_host::PosixClock clock;
  control::ControlLoop loop(bus, clock, source);
  switch (const ConfigStatus status = loop.configure(config)) {
    case ConfigStatus::ok: break;
    case ConfigStatus::over_budget:
      return report_error(over_budget_message(traffic, config.load_budget_ppm), kExitBadInput);
    case ConfigStatus::fd_not_enabled:
      return report_error("--profile: " + options.iface + " carries classic frames only (set its MTU to 72 for CAN FD)",
                          kExitBadInput);
    case ConfigStatus::joint_count_mismatch:
      return report_error("--nodes: " + std::to_string(config.drive_count) + " drives for a blob of " +
                          std::to_string(source.joint_count()) + " joints", kExitBadInput);
    default: return report_error(std::string("configuration: ") + to_string(status), kExitBadInput);
  }

  Recorder recorder;
  recorder.joints = config.drive_count;
  const std::uint32_t expected_ticks = source.last_tick() + 1 + config.hold_ticks;
  recorder.rows.reserve(expected_ticks + 1024);
  loop.set_observer({.on_tick = &Recorder::on_tick, .on_feedback = nullptr, .context = &recorder});

  const hal::linux_host::RealtimeRequest request;
  std::string realtime = "not requested (--no-realtime)";
  if (options.realtime) {
    realtime = hal::linux_host::describe(hal::linux_host::request_realtime(request), request);
  }
  g_loop = &loop;
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  const control::RunSummary summary = loop.run();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_loop = nullptr;

  if (!options.log_path.empty()) {
    write_log(options.log_path, recorder);
  }
  print_summary(std::cout, options, config, summary, view.units, realtime);
  std::cout.flush();
  if (summary.state == LoopState::finished) {
    return kExitOk;
  }
  std::string why = to_string(summary.reason);
  if (summary.node != 0) why += " (node " + std::to_string(summary.node) + ")";
  // "send failed" alone does not say whether the queue was full or the link went away.
  if (summary.reason == control::StopReason::send_failed) {
    why += std::string(" (") + hal::to_string(summary.send_status) + ")";
  }
  if (summary.ticks == 0) {
    return report_error("run did not start: " + why, static_cast<ExitCode>(kExitNotStarted));
  }
  return report_error("run stopped: " + why + "; controlled stop from tick " + std::to_string(summary.stop_tick),
                      static_cast<ExitCode>(kExitStopped));
}

int run(const RunOptions& options) {
  const std::optional<Profile> profile = parse_profile(options.profile);
  if (!profile) {
    return report_error("--profile: '" + options.profile + "' is not cia402, cia402-ff or fd", kExitBadInput);
  }
  const planner::Result<hal::Nanoseconds> period = parse_duration(options.period, "--period");
  if (!period) return report_error(period.error().message, kExitBadInput);
  const planner::Result<std::vector<std::uint8_t>> nodes = parse_nodes(options.nodes, "--nodes");
  if (!nodes) return report_error(nodes.error().message, kExitBadInput);
  const planner::Result<hal::Nanoseconds> heartbeat_timeout = parse_duration(options.heartbeat_timeout, "--heartbeat-timeout");
  if (!heartbeat_timeout) return report_error(heartbeat_timeout.error().message, kExitBadInput);
  const planner::Result<hal::Nanoseconds> heartbeat_period = parse_duration(options.heartbeat_period, "--heartbeat-period");
  if (!heartbeat_period) return report_error(heartbeat_period.error().message, kExitBadInput);
  const planner::Result<hal::Nanoseconds> startup_timeout = parse_duration(options.startup_timeout, "--startup-timeout");
  if (!startup_timeout) return report_error(startup_timeout.error().message, kExitBadInput);
  if (!(options.budget_percent > 0.0 && options.budget_percent <= 100.0)) {
    return report_error("--budget: must be a percentage in (0, 100]", kExitBadInput);
  }
  if (options.feedback_every < 1 || options.feedback_every > control::kMaxTransmissionType) {
    return report_error("--feedback-every: must be 1-240 (CiA 301 synchronous transmission types)", kExitBadInput);
  }
  if (options.bitrate == 0 || options.data_bitrate == 0) {
    return report_error("--bitrate/--data-bitrate: must be positive", kExitBadInput);
  }
  if (nodes->size() > kMaxJoints) {
    return report_error("--nodes: at most " + std::to_string(kMaxJoints) + " drives", kExitBadInput);
  }
  if (options.scale.size() != 1 && options.scale.size() != nodes->size()) {
    return report_error("--scale: one value, or one per drive (" + std::to_string(nodes->size()) + ")", kExitBadInput);
  }
  for (const double s : options.scale) {
    if (!(s > 0.0) || !std::isfinite(s)) return report_error("--scale: counts per unit must be positive", kExitBadInput);
  }

  // The blob is checked in full before anything touches the bus: a bad CRC never starts the loop.
  const planner::Result<std::vector<std::byte>> bytes = planner::read_binary_file(options.blob_path);
  if (!bytes) return report_error(bytes.error().message, kExitBadInput);
  BlobView view;
  if (const Status status = parse_blob(*bytes, view); !status.ok()) {
    return report_error(invalid_blob_message(options.blob_path, status), kExitBadInput);
  }

  control::LoopConfig config;
  config.profile = *profile;
  config.period = *period;
  config.drive_count = static_cast<std::uint8_t>(nodes->size());
  for (std::size_t i = 0; i < nodes->size(); ++i) {
    config.drives[i].node = (*nodes)[i];
    config.drives[i].counts_per_unit = options.scale.size() == 1 ? options.scale[0] : options.scale[i];
  }
  config.timing = {options.bitrate, options.data_bitrate};
  config.load_budget_ppm = static_cast<std::uint64_t>(options.budget_percent * 1e4 + 0.5);
  config.feedback_every = static_cast<std::uint8_t>(options.feedback_every);
  config.heartbeat_timeout = *heartbeat_timeout;
  config.heartbeat_period = *heartbeat_period;
  config.startup_timeout = *startup_timeout;
  config.hold_ticks = options.hold_ticks;

  const planner::ScalarChoice scalar{view.scalar, view.fraction_bits};
  const std::unique_ptr<planner::BlobEvaluator> evaluator = planner::make_blob_evaluator(scalar);
  if (!evaluator) {
    return report_error(options.blob_path + ": scalar format " + planner::to_string(scalar) + ": the host runs " +
                            planner::host_scalar_formats(),
                        kExitBadInput);
  }
  return run_with(options, view, config, *evaluator);
}

}  // namespace

Runner add_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* command = app.add_subcommand(
      "run", "Run a trajectory blob on joint drives over SocketCAN: the firmware's control loop with the POSIX clock");
  command->footer(
      "Example:\n  mqrbf drive-sim --iface vcan0 --nodes 1-6 &\n  mqrbf run puma.mqt --iface vcan0 --profile fd\n"
      "Exit status: 0 finished, 2 bad input (blob, flags, bus load over budget), 3 stopped by a fault\n"
      "(controlled stop; the reason is on stderr), 4 the drives did not start (nothing moved).\n"
      "Frames and bus-load arithmetic: docs/can-protocol.md.");
  command->add_option("blob", options->blob_path, "Trajectory blob (.mqt): float, double or fixed point")->required();
  command->add_option("--iface", options->iface, "SocketCAN interface")->capture_default_str();
  command->add_option("--period", options->period, "Loop period (1ms, 500us, …)")->capture_default_str();
  command->add_option("--profile", options->profile, "Setpoint frames: cia402, cia402-ff or fd")->capture_default_str();
  command->add_option("--nodes", options->nodes, "Drive node-ids, joint 1 first (1-6, 1,3,5)")->capture_default_str();
  command->add_option("--log", options->log_path, "CSV of every tick: sync counter, state, lateness, setpoints in counts");
  command->add_option("--budget", options->budget_percent, "Bus-load budget in percent")->capture_default_str();
  command->add_option("--scale", options->scale, "Drive counts per plan unit: one value or one per drive")
      ->delimiter(',')
      ->capture_default_str();
  command->add_option("--bitrate", options->bitrate, "Nominal bit rate, bit/s")->capture_default_str();
  command->add_option("--data-bitrate", options->data_bitrate, "CAN FD data-phase bit rate, bit/s")->capture_default_str();
  command->add_option("--feedback-every", options->feedback_every, "TPDO1 after every N-th SYNC (SDO 0x1800:2)")
      ->capture_default_str();
  command->add_option("--heartbeat-timeout", options->heartbeat_timeout, "A drive silent this long is lost")
      ->capture_default_str();
  command->add_option("--heartbeat-period", options->heartbeat_period, "The drives' heartbeat period (bus load)")
      ->capture_default_str();
  command->add_option("--startup-timeout", options->startup_timeout, "For each start-up step")->capture_default_str();
  command->add_option("--hold", options->hold_ticks, "Ticks of the end state after the trajectory")->capture_default_str();
  command->add_flag("!--no-realtime", options->realtime, "Do not ask for SCHED_FIFO and mlockall");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
