// mqrbf run: the Linux controller. Parses and checks a blob, reads the bus
// configuration, runs the firmware's control loop (the CANopen master for CiA 402
// drives) over SocketCAN with the POSIX clock, and prints what happened.

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "blob_report.hpp"
#include "can_options.hpp"
#include "commands.hpp"
#include "input_kind.hpp"
#include "mqrbf/blob.hpp"
#include "mqrbf/bus_load.hpp"
#include "mqrbf/control_loop.hpp"
#include "mqrbf/hal/linux/posix_clock.hpp"
#include "mqrbf/hal/linux/socketcan_bus.hpp"
#include "mqrbf/planner/blob_evaluator.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/verified_blob.hpp"
#include "mqrbf/planner/scalar_type.hpp"
#include "mqrbf/run/bus_config.hpp"

namespace mqrbf::cli {
namespace {

using canopen::PdoLayout;
using control::ConfigStatus;
using control::LoopState;
using control::StopReason;

// Exit statuses beyond commands.hpp's: why the loop did not finish as planned.
constexpr int kExitStopped = 3;     // a fault during the run (controlled stop), or an end off target
constexpr int kExitNotStarted = 4;  // start-up failed (drives not heard, SDO, NMT): nothing moved

struct RunOptions {
  std::string blob_path;
  std::string bus_path;
  std::string iface = "vcan0";
  std::string period = "1ms";
  std::string profile = "fd";
  std::string nodes = "1-6";
  std::string log_path;
  double budget_percent = 70.0;
  double tick_budget_percent = 90.0;
  std::vector<double> scale{1000.0};
  std::uint32_t bitrate = 1'000'000;
  std::uint32_t data_bitrate = 5'000'000;
  unsigned feedback_every = 10;
  std::string heartbeat_timeout = "250ms";
  std::string heartbeat_period = "50ms";
  std::string master_timeout = "500ms";
  std::string startup_timeout = "5s";
  std::uint32_t hold_ticks = 100;
  std::uint32_t max_missed = 10;
  bool approach = false;
  bool no_realtime = false;  // a plain flag: CLI11 shows "!--no-realtime" as "--no-realtime{false}"
  // Which of the flags were given: they override the bus file.
  CLI::App* command = nullptr;
  bool was_given(const std::string& flag) const { return command->count(flag) > 0; }
};

// The one loop of this process, for the signal handler.
control::ControlLoop* g_loop = nullptr;
extern "C" void request_stop(int) {
  if (g_loop != nullptr) g_loop->request_stop();
}

// One row of run.csv, kept in memory during the run and written afterwards: no file
// I/O inside the loop's period.
struct TickRow {
  control::TickRecord record;
  std::array<canopen::DriveCommand, kMaxJoints> commands;
};

struct Recorder {
  std::vector<TickRow> rows;
  static void on_tick(void* self, const control::TickRecord& r) {
    auto& recorder = *static_cast<Recorder*>(self);
    if (recorder.rows.size() == recorder.rows.capacity()) return;  // never allocate inside the loop
    TickRow row{r, {}};
    for (std::size_t i = 0; i < r.joint_count; ++i) row.commands[i] = r.commands[i];
    row.record.joints = nullptr;
    row.record.commands = nullptr;
    recorder.rows.push_back(row);
  }
};

std::optional<PdoLayout> parse_layout(const std::string& text) {
  if (text == "cia402") return PdoLayout::cia402;
  if (text == "cia402-ff") return PdoLayout::cia402_ff;
  if (text == "fd") return PdoLayout::fd;
  return std::nullopt;
}

std::string percent(std::uint64_t ppm) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << static_cast<double>(ppm) / 1e4 << " %";
  return out.str();
}

std::string bitrate_text(std::uint32_t bits_per_second) {
  std::ostringstream out;
  out << bits_per_second / 1e6 << " Mbit/s";
  return out.str();
}

// "1ms", "1.21ms", "250us": a period as --period takes it.
std::string period_flag(hal::Nanoseconds ns) {
  std::ostringstream out;
  out << std::setprecision(9);
  if (ns >= hal::kNanosecondsPerMillisecond) {
    out << static_cast<double>(ns) / 1e6 << "ms";
  } else {
    out << static_cast<double>(ns) / 1e3 << "us";
  }
  return out.str();
}

// "bus load 83.9 % … exceeds …; would fit: --period 1.25ms or longer, or CAN FD: --profile fd (…)".
std::string over_budget_message(const control::TrafficConfig& traffic, const control::Budget& budget) {
  const control::BusLoad load = control::bus_load(traffic);
  const control::FitAdvice advice = control::advise_fit(traffic, budget);
  std::ostringstream out;
  out << "--budget: bus load " << percent(load.total_ppm()) << " of " << bitrate_text(traffic.timing.nominal_bitrate)
      << " (layout " << canopen::to_string(traffic.layout) << ", " << int(traffic.drives) << " drives, period "
      << format_duration(traffic.period) << ", TPDO1 every " << int(traffic.feedback_every) << " SYNC), worst tick "
      << percent(load.worst_tick_ppm) << " of the period; the budgets are " << percent(budget.average_ppm)
      << " on average and " << percent(budget.tick_ppm) << " in the worst tick; would fit:";
  const char* separator = " ";
  if (advice.min_period > 0) {
    out << separator << "--period " << period_flag(advice.min_period) << " or longer";
    separator = ", or ";
  }
  if (advice.single_pdo_ppm > 0 && advice.single_pdo_ppm <= budget.average_ppm) {
    out << separator << "one PDO: --profile cia402 (" << percent(advice.single_pdo_ppm) << ")";
    separator = ", or ";
  }
  if (advice.fd_fits) {
    out << separator << "CAN FD: --profile fd (" << percent(advice.fd_ppm) << " at "
        << bitrate_text(traffic.timing.data_bitrate) << " data)";
    separator = ", or ";
  }
  if (advice.feedback_every > 0) {
    out << separator << "fewer TPDO1: --feedback-every " << int(advice.feedback_every);
  }
  return out.str();
}

std::string unit_name(AngleUnits units) { return units == AngleUnits::deg ? "deg" : "rad"; }

std::string joint_name(const run::BusConfig& bus, std::size_t i) {
  return bus.joints[i].empty() ? "q" + std::to_string(i + 1) : bus.joints[i];
}

std::string hex(std::uint32_t value, int digits) {
  std::ostringstream out;
  out << "0x" << std::uppercase << std::hex << std::setw(digits) << std::setfill('0') << value;
  return out.str();
}

// "node 3 (q3): writing 0x1019:00 synchronous counter overflow value = 240 refused: 0x06090030 invalid value …"
std::string describe_fault(const canopen::Fault& f, const run::BusConfig& bus, const control::LoopConfig& config) {
  std::ostringstream out;
  out << canopen::to_string(f.reason);
  if (f.reason == canopen::FaultReason::emcy) {
    out << " " << hex(f.emcy.error_code, 4) << " " << canopen::describe_emcy(f.emcy.error_code);
  }
  if (f.node != 0) {
    out << " (node " << int(f.node);
    for (std::size_t i = 0; i < config.master.drive_count; ++i) {
      if (config.master.drives[i].node == f.node) out << ", " << joint_name(bus, i);
    }
    out << ")";
  }
  switch (f.reason) {
    case canopen::FaultReason::setup_failed: {
      const canopen::SetupFailure& s = f.setup;
      out << ": " << (s.write ? "writing " : "reading ") << hex(s.index, 4) << ":" << hex(s.subindex, 2).substr(2)
          << " " << canopen::object_name(s.index);
      if (s.write) out << " = " << s.value;
      switch (s.kind) {
        case canopen::SetupFailure::Kind::aborted:
          out << ": refused, abort code " << hex(s.abort_code, 8) << " (" << canopen::describe_sdo_abort(s.abort_code) << ")";
          break;
        case canopen::SetupFailure::Kind::timed_out: out << ": no answer within the SDO time-out"; break;
        case canopen::SetupFailure::Kind::protocol:
          out << ": the drive broke the SDO protocol (" << canopen::describe_sdo_abort(s.abort_code) << ")";
          break;
        case canopen::SetupFailure::Kind::wrong_value:
          out << ": read " << hex(s.value, 8) << ", expected " << hex(s.expected, 8);
          if (s.index == 0x1000) out << " (CiA 402 drives have profile 402 = 0x0192 in the low 16 bits)";
          break;
        case canopen::SetupFailure::Kind::not_supported:
          out << ": " << hex(s.value, 8) << " has no cyclic synchronous position mode (bit 7)";
          break;
        case canopen::SetupFailure::Kind::none: break;
      }
      break;
    }
    case canopen::FaultReason::emcy:
      out << ": error register " << hex(f.emcy.error_register, 2) << ", in " << canopen::cia402::to_string(f.power_state);
      break;
    case canopen::FaultReason::nmt_state: out << ": its heartbeat says " << canopen::to_string(f.nmt_state); break;
    case canopen::FaultReason::power_state:
    case canopen::FaultReason::transition_timeout:
      out << ": " << canopen::cia402::to_string(f.power_state);
      break;
    case canopen::FaultReason::mode_changed: out << ": 0x6061 = " << int(f.mode); break;
    case canopen::FaultReason::tracking_error: {
      for (std::size_t i = 0; i < config.master.drive_count; ++i) {
        if (config.master.drives[i].node != f.node) continue;
        const double scale = config.drives[i].counts_per_unit;
        out << ": " << f.tracking_error / scale << " " << unit_name(bus.units == run::Units::deg ? AngleUnits::deg : AngleUnits::rad)
            << ", limit " << config.master.drives[i].tracking_limit / scale;
      }
      break;
    }
    case canopen::FaultReason::send_failed:
    case canopen::FaultReason::bus_off:
      if (f.send_status != hal::Status::ok) out << " (" << hal::to_string(f.send_status) << ")";
      break;
    default: break;
  }
  return out.str();
}

std::string why_stopped(const control::RunSummary& s, const run::BusConfig& bus, const control::LoopConfig& config,
                        AngleUnits units) {
  const std::string u = " " + unit_name(units);
  std::ostringstream out;
  out << std::setprecision(6);
  switch (s.reason) {
    case StopReason::drive: return describe_fault(s.drive_fault, bus, config);
    case StopReason::start_position: {
      out << "the drives are not where the trajectory starts:";
      const char* separator = " ";
      for (std::size_t i = 0; i < s.drive_count; ++i) {
        const double d = s.start_position[i] - s.trajectory_start[i];
        if (std::fabs(d) <= config.drives[i].position_window) continue;
        out << separator << joint_name(bus, i) << " (node " << int(config.master.drives[i].node) << ") is at "
            << s.start_position[i] << u << ", the trajectory starts at " << s.trajectory_start[i] << u;
        separator = "; ";
      }
      out << " (window " << config.drives[0].position_window << u << "); --approach moves them there first";
      return out.str();
    }
    case StopReason::final_position: {
      out << "the run ended off target:";
      const char* separator = " ";
      for (std::size_t i = 0; i < s.drive_count; ++i) {
        if (std::fabs(s.final_position[i] - s.final_target[i]) <= config.drives[i].position_window) continue;
        out << separator << joint_name(bus, i) << " (node " << int(config.master.drives[i].node) << ") ended at "
            << s.final_position[i] << u << ", its last target was " << s.final_target[i] << u;
        separator = "; ";
      }
      return out.str();
    }
    case StopReason::not_at_rest:
      for (std::size_t i = 0; i < s.drive_count; ++i) {
        if (config.master.drives[i].node == s.node) {
          out << "--approach: the trajectory does not start at rest (" << joint_name(bus, i)
              << " starts moving), so no approach can lead into it";
        }
      }
      return out.str();
    default:
      out << control::to_string(s.reason);
      if (s.node != 0) out << " (node " << int(s.node) << ")";
      return out.str();
  }
}

void write_log(const std::string& path, const Recorder& recorder, std::uint8_t joints) {
  std::ofstream out(path);
  out << "tick,sync,skipped,state,lateness_ns,sync_sent,targets_sent";
  for (int i = 1; i <= joints; ++i) {
    out << ",controlword" << i << ",position" << i << ",velocity" << i << ",acceleration" << i << ",jerk" << i;
  }
  out << '\n';
  for (const TickRow& row : recorder.rows) {
    const control::TickRecord& r = row.record;
    out << r.tick << ',' << r.sync << ',' << r.skipped << ',' << control::to_string(r.state) << ',' << r.lateness << ','
        << (r.sync_sent ? 1 : 0) << ',' << r.targets_sent;
    for (std::size_t i = 0; i < joints; ++i) {
      const canopen::DriveCommand& c = row.commands[i];
      out << ',' << c.controlword << ',' << c.position << ',' << c.velocity << ',' << c.acceleration << ',' << c.jerk;
    }
    out << '\n';
  }
}

// "wake-up latency p50 12.1 us, p99 40.2 us, max 310.0 us; work per tick median 2.1 us, max 30.5 us":
// the same numbers bench/control_tick_bench.cpp sets beside cyclictest's.
std::string timing_line(const Recorder& recorder) {
  std::vector<double> latency;
  std::vector<double> work;
  latency.reserve(recorder.rows.size());
  work.reserve(recorder.rows.size());
  for (const TickRow& row : recorder.rows) {
    latency.push_back(static_cast<double>(row.record.wake_lateness) / 1e3);
    work.push_back(static_cast<double>(row.record.work.total()) / 1e3);
  }
  if (latency.empty()) return "wake-up latency: no ticks";
  const auto at = [](std::vector<double>& v, double p) {
    const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << "wake-up latency: p50 " << at(latency, 0.5) << " us, p99 "
      << at(latency, 0.99) << " us, max " << *std::max_element(latency.begin(), latency.end())
      << " us; work per tick: median " << at(work, 0.5) << " us, max " << *std::max_element(work.begin(), work.end())
      << " us";
  return out.str();
}

void print_summary(std::ostream& out, const RunOptions& options, const run::BusConfig& bus,
                   const control::LoopConfig& config, const control::RunSummary& s, AngleUnits units,
                   const std::string& realtime, const Recorder& recorder) {
  const std::string u = unit_name(units);
  const canopen::MasterConfig& m = config.master;
  out << "run: " << options.blob_path << " on " << options.iface << ", layout " << canopen::to_string(m.layout)
      << ", period " << format_duration(m.period) << ", " << int(m.drive_count) << " drives"
      << (options.bus_path.empty() ? "" : " (" + options.bus_path + ")") << '\n';
  out << "realtime: " << realtime << '\n';
  out << "bus load: " << percent(s.load.total_ppm()) << " of " << bitrate_text(config.timing.nominal_bitrate);
  if (canopen::is_fd(m.layout)) out << " (data phase " << bitrate_text(config.timing.data_bitrate) << ")";
  out << ", budget " << percent(config.budget.average_ppm) << ": SYNC " << percent(s.load.sync_ppm) << ", RPDOs "
      << percent(s.load.setpoint_ppm) << ", TPDO1 " << percent(s.load.feedback_ppm) << ", heartbeats "
      << percent(s.load.heartbeat_ppm) << "; worst tick " << percent(s.load.worst_tick_ppm) << " of the period (budget "
      << percent(config.budget.tick_ppm) << ")\n";
  out << "state: " << control::to_string(s.state);
  if (s.reason != StopReason::none) {
    out << " (" << why_stopped(s, bus, config, units);
    if (s.state == LoopState::fault && s.ticks > 0) out << "; controlled stop from tick " << s.stop_tick;
    out << ")";
  }
  out << '\n';
  out << "ticks: " << s.ticks << " (trajectory from tick " << s.trajectory_start_tick << ", approach " << s.approach_ticks
      << "), skipped ticks: " << s.skipped_ticks << " (most in a row " << s.most_skipped_in_a_row
      << "), late ticks: " << s.late_ticks << " (later than " << format_duration(m.period / 10)
      << "), worst lateness: " << format_duration(s.worst_lateness) << " at tick " << s.worst_tick << '\n';
  out << timing_line(recorder) << '\n';
  out << "frames: sent " << s.frames_sent << ", received " << s.frames_received << ", send failures " << s.send_failures
      << ", back-offs " << s.bus.tx_backoffs << ", queue full " << s.bus.tx_queue_full << ", receive overflows "
      << s.bus.rx_overflows << "; bus " << hal::to_string(s.bus.state) << ", bus-off " << s.bus.bus_off_count << '\n';
  out << "drive  node  device                  nmt              402 state               position [" << u
      << "]  target [" << u << "]  max tracking [" << u << "]  final [" << u << "]  TPDO1  EMCY  warnings\n";
  for (std::size_t i = 0; i < s.drive_count; ++i) {
    const canopen::DriveReport& d = s.drives[i];
    const double scale = config.drives[i].counts_per_unit;
    out << std::left << std::setw(5) << joint_name(bus, i) << "  " << std::setw(4) << int(d.node) << "  " << std::setw(22)
        << (d.device_name[0] != '\0' ? std::string(d.device_name) : std::string("-")) << "  " << std::setw(15)
        << (d.heard ? canopen::to_string(d.nmt_state) : "not heard") << "  " << std::setw(22)
        << (d.have_feedback ? canopen::cia402::to_string(d.power_state) : "-") << std::right << std::fixed
        << std::setprecision(4) << "  " << std::setw(13) << s.final_position[i] << "  " << std::setw(11)
        << s.final_target[i] << "  " << std::setw(17) << d.max_tracking_error / scale << "  " << std::setw(10)
        << d.final_tracking_error / scale << "  " << std::setw(5) << d.feedback_paired << "  " << std::setw(4)
        << d.emcy_count << "  " << std::setw(8) << d.warnings << std::defaultfloat << '\n';
  }
  for (std::size_t i = 0; i < s.drive_count; ++i) {
    const canopen::DriveReport& d = s.drives[i];
    out << "402 states " << joint_name(bus, i) << ":";
    for (std::size_t k = 0; k < d.state_count; ++k) {
      out << (k == 0 ? " " : " -> ") << canopen::cia402::to_string(d.states[k].state) << " @" << d.states[k].sync;
    }
    if (d.state_count == 0) out << " (no statusword received)";
    if (d.emcy_count > 0) {
      out << "; last EMCY " << hex(d.last_emcy.error_code, 4) << " (" << canopen::describe_emcy(d.last_emcy.error_code) << ")";
    }
    out << '\n';
  }
}

// Flags override the bus file; without one they are the whole configuration.
planner::Result<run::BusConfig> configure_bus(const RunOptions& options, AngleUnits blob_units) {
  const run::Units units = blob_units == AngleUnits::deg ? run::Units::deg : run::Units::rad;
  run::BusConfig bus;
  if (!options.bus_path.empty()) {
    // load_bus_config reads regular files only, so reading one twice is safe: first its kind.
    if (std::error_code ignored; std::filesystem::is_regular_file(options.bus_path, ignored)) {
      const planner::Result<std::vector<std::byte>> kind =
          read_input(options.bus_path, {InputKind::bus}, "mqrbf run --bus");
      if (!kind) return kind.error();
    }
    planner::Result<run::BusConfig> loaded = run::load_bus_config(options.bus_path);
    if (!loaded) return loaded.error();
    bus = std::move(*loaded);
    if (bus.units != units) {
      return planner::Error{options.bus_path + ": units " + (bus.units == run::Units::deg ? "deg" : "rad") +
                            ", but " + options.blob_path + " is in " + unit_name(blob_units)};
    }
    if (options.was_given("--nodes")) {
      return planner::Error{"--nodes: the drives are the bus file's (" + options.bus_path + ")"};
    }
  } else {
    const planner::Result<std::vector<std::uint8_t>> nodes = parse_nodes(options.nodes, "--nodes");
    if (!nodes) return nodes.error();
    if (nodes->size() > kMaxJoints) {
      return planner::Error{"--nodes: at most " + std::to_string(kMaxJoints) + " drives"};
    }
    bus = run::default_bus_config(*nodes, units);
  }
  control::LoopConfig& loop = bus.loop;
  canopen::MasterConfig& master = loop.master;
  const bool file = !options.bus_path.empty();
  const auto use = [&](const char* flag) { return !file || options.was_given(flag); };
  if (options.was_given("--iface") || bus.interface.empty()) bus.interface = options.iface;
  if (use("--profile")) {
    const std::optional<PdoLayout> layout = parse_layout(options.profile);
    if (!layout) return planner::Error{"--profile: '" + options.profile + "' is not cia402, cia402-ff or fd"};
    master.layout = *layout;
  }
  const auto duration = [&](const char* flag, const std::string& text, hal::Nanoseconds& out) -> std::optional<planner::Error> {
    if (!use(flag)) return std::nullopt;
    const planner::Result<hal::Nanoseconds> value = parse_duration(text, flag);
    if (!value) return value.error();
    out = *value;
    return std::nullopt;
  };
  if (auto e = duration("--period", options.period, master.period)) return *e;
  if (auto e = duration("--heartbeat-timeout", options.heartbeat_timeout, master.heartbeat_timeout)) return *e;
  if (auto e = duration("--heartbeat-period", options.heartbeat_period, master.drive_heartbeat_period)) return *e;
  if (auto e = duration("--master-timeout", options.master_timeout, master.master_timeout)) return *e;
  if (auto e = duration("--startup-timeout", options.startup_timeout, master.startup_timeout)) return *e;
  if (use("--budget")) {
    if (!(options.budget_percent > 0.0 && options.budget_percent <= 100.0)) {
      return planner::Error{"--budget: must be a percentage in (0, 100]"};
    }
    loop.budget.average_ppm = static_cast<std::uint64_t>(options.budget_percent * 1e4 + 0.5);
  }
  if (use("--tick-budget")) {
    if (!(options.tick_budget_percent > 0.0 && options.tick_budget_percent <= 100.0)) {
      return planner::Error{"--tick-budget: must be a percentage in (0, 100]"};
    }
    loop.budget.tick_ppm = static_cast<std::uint64_t>(options.tick_budget_percent * 1e4 + 0.5);
  }
  if (use("--feedback-every")) {
    if (options.feedback_every < 1 || options.feedback_every > 240) {
      return planner::Error{"--feedback-every: must be 1-240 (CiA 301 synchronous transmission types)"};
    }
    master.feedback_every = static_cast<std::uint8_t>(options.feedback_every);
  }
  if (use("--bitrate")) loop.timing.nominal_bitrate = options.bitrate;
  if (use("--data-bitrate")) loop.timing.data_bitrate = options.data_bitrate;
  if (loop.timing.nominal_bitrate == 0 || loop.timing.data_bitrate == 0) {
    return planner::Error{"--bitrate/--data-bitrate: must be positive"};
  }
  if (use("--hold")) loop.hold_ticks = options.hold_ticks;
  if (use("--max-missed-ticks")) loop.max_missed_ticks = options.max_missed;
  if (options.approach) loop.approach = true;
  if (use("--scale")) {
    if (options.scale.size() != 1 && options.scale.size() != master.drive_count) {
      return planner::Error{"--scale: one value, or one per drive (" + std::to_string(master.drive_count) + ")"};
    }
    for (std::size_t i = 0; i < master.drive_count; ++i) {
      const double s = options.scale.size() == 1 ? options.scale[0] : options.scale[i];
      if (!(s > 0.0) || !std::isfinite(s)) return planner::Error{"--scale: counts per unit must be positive"};
      // The tracking limit is a distance: it keeps its size in plan units.
      const double limit = master.drives[i].tracking_limit / loop.drives[i].counts_per_unit;
      loop.drives[i].counts_per_unit = s;
      master.drives[i].tracking_limit = static_cast<std::uint32_t>(std::round(limit * s));
    }
  }
  return bus;
}

std::string describe_config_error(ConfigStatus status, canopen::MasterConfigStatus master_status,
                                  const run::BusConfig& bus, const RunOptions& options, std::uint8_t joints) {
  const std::string where = options.bus_path.empty() ? std::string("configuration") : options.bus_path;
  switch (status) {
    case ConfigStatus::over_budget:
      return over_budget_message(control::traffic_of(bus.loop), bus.loop.budget);
    case ConfigStatus::joint_count_mismatch:
      return where + ": " + std::to_string(bus.loop.master.drive_count) + " drives for a blob of " +
             std::to_string(joints) + " joints";
    case ConfigStatus::master:
      if (master_status == canopen::MasterConfigStatus::fd_not_enabled) {
        return "--profile: " + bus.interface + " carries classic frames only (set its MTU to 72 for CAN FD)";
      }
      return where + ": " + canopen::to_string(master_status);
    default: return where + ": " + control::to_string(status);
  }
}

// The evaluator is the blob's format's (blob_evaluator.cpp instantiates them all); the
// loop is not a template, it asks the SetpointSource interface.
int run_with(const RunOptions& options, const BlobView& view, planner::BlobEvaluator& evaluator) {
  planner::Result<run::BusConfig> configured = configure_bus(options, view.units);
  if (!configured) return report_error(configured.error().message, kExitBadInput);
  run::BusConfig& bus = *configured;
  control::LoopConfig& config = bus.loop;
  if (const Status status = evaluator.init(view, config.master.period); !status.ok()) {
    return report_error(options.blob_path + ": " + status.str() + " (" + describe(status.code()) + ")", kExitBadInput);
  }
  std::array<control::JointLimits, kMaxJoints> limits{};
  if (!evaluator.limits(view, limits.data())) {
    return report_error(options.blob_path + ": the blob has no limits; the controlled stop needs them "
                        "(export from a plan with limits)", kExitBadInput);
  }
  for (std::size_t i = 0; i < kMaxJoints; ++i) config.drives[i].limits = limits[i];
  // verify's verdict at this run's period: every tick the loop will evaluate is finite
  // and the motion keeps the blob's limits, or no drive is touched.
  planner::VerifyOptions at_this_period;
  at_this_period.period_ns = static_cast<std::int64_t>(config.master.period);
  const planner::Result<planner::SafetyReport> certified = planner::certify_blob(view, at_this_period);
  if (!certified) return report_error(options.blob_path + ": " + certified.error().message, kExitBadInput);
  if (!certified->safe()) {
    return report_error(options.blob_path + ": not run, not safe to run at this period: " +
                            certified->first_failure(),
                        kExitRejected);
  }
  const control::SetpointSource& source = evaluator;

  // Arithmetic only: refused before the bus is opened.
  canopen::MasterConfigStatus master_status{};
  if (const ConfigStatus status = control::validate(config, source.joint_count(), master_status);
      status != ConfigStatus::ok) {
    return report_error(describe_config_error(status, master_status, bus, options, source.joint_count()), kExitBadInput);
  }
  hal::linux_host::SocketCanBus::OpenResult opened = hal::linux_host::SocketCanBus::open(bus.interface);
  if (!opened.bus) {
    return report_error("--iface: " + opened.message, kExitBadInput);
  }
  hal::linux_host::PosixClock clock;
  control::ControlLoop loop(*opened.bus, clock, source);
  config.profile = true;  // six clock reads a tick, for the work figures of the summary
  if (const ConfigStatus status = loop.configure(config); status != ConfigStatus::ok) {
    return report_error(describe_config_error(status, loop.master_status(), bus, options, source.joint_count()),
                        kExitBadInput);
  }

  Recorder recorder;
  const std::uint64_t expected_ticks = static_cast<std::uint64_t>(source.last_tick()) + 1 + config.hold_ticks;
  recorder.rows.reserve(static_cast<std::size_t>(expected_ticks * 2 + 10'000));
  loop.set_observer({.on_tick = &Recorder::on_tick, .context = &recorder});

  const hal::linux_host::RealtimeRequest request;
  std::string realtime = "not requested (--no-realtime)";
  if (!options.no_realtime) {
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
    write_log(options.log_path, recorder, config.master.drive_count);
  }
  RunOptions shown = options;
  shown.iface = bus.interface;
  print_summary(std::cout, shown, bus, config, summary, view.units, realtime, recorder);
  std::cout.flush();
  const bool clean = summary.drive_fault.reason == canopen::FaultReason::none;
  if (summary.state == LoopState::finished && summary.reason == StopReason::none && clean) {
    return kExitOk;
  }
  const std::string why = summary.reason == StopReason::none ? describe_fault(summary.drive_fault, bus, config)
                                                             : why_stopped(summary, bus, config, view.units);
  if (summary.state == LoopState::finished) {
    return report_error("run finished, but " + why, static_cast<ExitCode>(kExitStopped));
  }
  if (summary.ticks == 0) {
    const bool refused = summary.reason == StopReason::start_position || summary.reason == StopReason::not_at_rest;
    return report_error("run " + std::string(refused ? "refused" : "did not start") + ": " + why,
                        refused ? kExitRejected : static_cast<ExitCode>(kExitNotStarted));
  }
  return report_error("run stopped: " + why + "; controlled stop from tick " + std::to_string(summary.stop_tick),
                      static_cast<ExitCode>(kExitStopped));
}

int run(const RunOptions& options) {
  // The blob is checked in full before anything touches the bus: a bad CRC never starts the loop.
  const planner::Result<std::vector<std::byte>> bytes = read_input(options.blob_path, {InputKind::blob}, "mqrbf run");
  if (!bytes) return report_error(bytes.error().message, kExitBadInput);
  BlobView view;
  if (const Status status = parse_blob(*bytes, view); !status.ok()) {
    return report_error(invalid_blob_message(options.blob_path, status), kExitBadInput);
  }
  const planner::ScalarChoice scalar{view.scalar, view.fraction_bits};
  const std::unique_ptr<planner::BlobEvaluator> evaluator = planner::make_blob_evaluator(scalar);
  if (!evaluator) {
    return report_error(options.blob_path + ": scalar format " + planner::to_string(scalar) + ": the host runs " +
                            planner::host_scalar_formats(),
                        kExitBadInput);
  }
  return run_with(options, view, *evaluator);
}

}  // namespace

Runner add_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* command = app.add_subcommand(
      "run", "Run a trajectory blob on CiA 402 drives over SocketCAN: the firmware's control loop and CANopen master");
  options->command = command;
  command->footer(
      "Example:\n  mqrbf drive-sim --iface vcan0 --nodes 1-6 &\n  mqrbf run puma.mqt --bus examples/bus/puma560-fd.yaml\n"
      "The bus file (docs/bus-config.md) names the drives, layout, period and times; the flags above\n"
      "override it, or make the whole configuration without one.\n"
      "Exit status: 0 finished on target, 1 refused (drives not at the start; --approach moves them),\n"
      "2 bad input (blob, bus file, flags, bus load over budget), 3 stopped by a fault (controlled stop)\n"
      "or ended off target, 4 the drives did not start (nothing moved). Frames: docs/can-protocol.md.");
  command->add_option("blob", options->blob_path, "Trajectory blob (.mqt): float, double or fixed point")->required();
  command->add_option("--bus", options->bus_path, "Bus configuration (YAML, docs/bus-config.md)");
  command->add_option("--iface", options->iface, "SocketCAN interface")->capture_default_str();
  command->add_option("--period", options->period, "Loop period, a duration (1ms, 500us)")
      ->type_name("DURATION")
      ->capture_default_str();
  command->add_option("--profile", options->profile, "PDO layout: cia402, cia402-ff or fd")->capture_default_str();
  command->add_option("--nodes", options->nodes, "Drive node-ids, joint 1 first (1-6, 1,3,5)")->capture_default_str();
  command->add_flag("--approach", options->approach,
                    "Move the drives to the trajectory's start first (jerk-limited, within the limits)");
  command->add_option("--log", options->log_path, "CSV of every tick: SYNC, state, lateness, controlword and setpoints in counts");
  command->add_option("--budget", options->budget_percent, "Average bus-load budget in percent")->capture_default_str();
  command->add_option("--tick-budget", options->tick_budget_percent, "Worst-tick budget, percent of the period")
      ->capture_default_str();
  command->add_option("--scale", options->scale, "Drive counts per plan unit: one value or one per drive")
      ->delimiter(',')
      ->capture_default_str();
  command->add_option("--bitrate", options->bitrate, "Nominal bit rate, bit/s")->capture_default_str();
  command->add_option("--data-bitrate", options->data_bitrate, "CAN FD data-phase bit rate, bit/s")->capture_default_str();
  command->add_option("--feedback-every", options->feedback_every, "TPDO1 after every N-th SYNC (0x1800:2)")
      ->capture_default_str();
  command->add_option("--heartbeat-timeout", options->heartbeat_timeout, "A drive silent this long is lost")
      ->type_name("DURATION")
      ->capture_default_str();
  command->add_option("--heartbeat-period", options->heartbeat_period, "The drives' heartbeat (0x1017)")
      ->type_name("DURATION")
      ->capture_default_str();
  command
      ->add_option("--master-timeout", options->master_timeout,
                   "The drives' time-out for the master's heartbeat (0x1016)")
      ->type_name("DURATION")
      ->capture_default_str();
  command->add_option("--startup-timeout", options->startup_timeout, "For each start-up step")
      ->type_name("DURATION")
      ->capture_default_str();
  command->add_option("--hold", options->hold_ticks, "Ticks of the end state after the trajectory")->capture_default_str();
  command->add_option("--max-missed-ticks", options->max_missed, "Ticks skipped in a row before a controlled stop")
      ->capture_default_str();
  command->add_flag("--no-realtime", options->no_realtime, "Do not ask for SCHED_FIFO and mlockall");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
