#include <unistd.h>

#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "blob_report.hpp"
#include "commands.hpp"
#include "input_kind.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/ros_export.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/verified_blob.hpp"
#include "units.hpp"

namespace mqrbf::cli {
namespace {

struct ExportOptions {
  std::string plan_path;
  std::string format = "blob";
  std::string scalar = "float";
  std::string symbol = "kTrajectoryBlob";
  std::string output;
  double position_tolerance = 1e-3;
  double derivative_tolerance = 0.01;
  std::string rate = "100Hz";            // ros-yaml: points per second
  std::vector<std::string> joint_names;  // ros-yaml: the robot's names for the plan's joints
};

int run(const ExportOptions& options) {
  if (const int writable = check_output(options.output); writable != kExitOk) return writable;
  // Without -o the file goes to stdout and what export says about it to stderr; a blob's
  // bytes are not for a terminal.
  const bool to_stdout = options.output.empty() || options.output == "-";
  if (to_stdout && options.format == "blob" && ::isatty(STDOUT_FILENO) == 1) {
    return report_error("-o: a blob is binary and stdout is a terminal; give -o FILE.mqt or redirect stdout",
                        kExitBadInput);
  }
  std::ostream& said = to_stdout ? std::cerr : std::cout;
  const std::string shown = to_stdout ? std::string("stdout") : options.output;
  const std::optional<planner::ScalarChoice> scalar = planner::parse_scalar(options.scalar);
  if (!scalar) {
    return report_error("--scalar: '" + options.scalar +
                            "' is not a number format (double, float, q<I>.<F> with I+F = 31 and 8 <= F <= 28, "
                            "or I+F = 63 and F a multiple of 4 from 16 to 56)",
                        kExitBadInput);
  }
  if (options.format == "header") {
    if (const planner::Result<bool> ok = planner::check_header_symbol(options.symbol); !ok) {
      return report_error("--symbol: " + ok.error().message, kExitBadInput);
    }
  }
  const planner::Result<double> rate = parse_rate(options.rate, "--rate");  // ros-yaml's; checked as any flag
  if (!rate) return report_error(rate.error().message, kExitBadInput);
  planner::Result<planner::Plan> plan = load_plan_for(options.plan_path, "mqrbf export");
  if (!plan) {
    return report_error(plan.error().message, kExitBadInput);
  }
  const std::string& source = options.plan_path;
  if (options.format == "ros-yaml") {  // sampled in double: no target number format to verify
    const planner::SafetyReport safety =
        planner::check_safety(plan->trajectory, {plan->limits, plan->waypoints, plan->boundary},
                              {options.position_tolerance, options.derivative_tolerance});
    if (plan->limits && !safety.safe()) {
      return report_error(source + ": not exported, not safe to run: " + safety.first_failure(), kExitRejected);
    }
    const planner::Result<std::string> yaml =
        planner::ros_trajectory_yaml(plan->trajectory, *rate, options.joint_names);
    if (!yaml) return report_error(yaml.error().message, kExitBadInput);
    if (const int written = write_output(options.output, *yaml); written != kExitOk) return written;
    said << "wrote " << shown << " (ros-yaml, trajectory_msgs/JointTrajectory at " << *rate << " Hz, radians)\n";
    return kExitOk;
  }
  planner::VerifyOptions verify_options;
  verify_options.position_tolerance = options.position_tolerance;
  verify_options.derivative_tolerance = options.derivative_tolerance;
  const auto suggestion = [&] {
    const std::optional<planner::ScalarChoice> better =
        planner::suggest_scalar(plan->trajectory, plan->limits, verify_options);
    return better ? "; " + planner::to_string(*better) + " would do (--scalar " + planner::to_string(*better) + ")"
                  : std::string("; no format meets the tolerance");
  };
  // The same verification as `mqrbf verify PLAN --scalar S`, before anything is written:
  // the exact peaks plus the format's error within every limit, waypoints and ends met.
  const planner::Result<planner::VerifiedBlob> verified = planner::verified_blob(
      plan->trajectory, {plan->limits, plan->waypoints, plan->boundary}, *scalar, verify_options);
  if (!verified) {
    return report_error(source + ": " + verified.error().message + suggestion(), kExitRejected);
  }
  const AngleUnits units = plan->trajectory.units == planner::Units::deg ? AngleUnits::deg : AngleUnits::rad;
  if (!verified->numeric.within_tolerance()) {
    return report_error(source + ": " + planner::to_string(*scalar) + " refused: " +
                            refusal_reason(verified->numeric, units) + suggestion(),
                        kExitRejected);
  }
  if (!verified->safety.safe()) {
    return report_error(source + ": not exported, not safe to run in " + planner::to_string(*scalar) + ": " +
                            verified->safety.first_failure(),
                        kExitRejected);
  }
  const std::vector<std::byte>& blob = verified->bytes;
  std::string bytes;
  if (options.format == "header") {
    planner::Result<std::string> header = planner::blob_header_source(blob, options.symbol, source);
    if (!header) return report_error(header.error().message, kExitBadInput);
    bytes = std::move(header).value();
  } else {
    bytes.assign(reinterpret_cast<const char*>(blob.data()), blob.size());
  }
  if (const int written = write_output(options.output, bytes); written != kExitOk) return written;
  std::ostringstream out;
  out << "wrote " << shown << " (" << options.format << ", " << blob.size() << "-byte blob, "
      << planner::to_string(*scalar) << ")\n";
  print_verify_report(out, verified->numeric, units);
  said << out.str();
  return kExitOk;
}

}  // namespace

Runner add_export_command(CLI::App& app) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* command = app.add_subcommand(
      "export", "Write a plan as a trajectory blob (.mqt) or a C++ header for the firmware, after verifying it in the "
                "target's number format");
  command->footer("Example:\n  mqrbf export puma.plan.json --format blob --scalar float -o puma.mqt\n"
                  "  mqrbf export puma.plan.json --format header --scalar q8.23 -o puma_blob.hpp\n"
                  "  mqrbf export puma.plan.json --format ros-yaml --rate 100 -o puma.yaml   # radians");
  command->add_option("plan", options->plan_path, "PLAN.json")->required();
  command->add_option("--format", options->format, "blob, header or ros-yaml")
      ->check(CLI::IsMember({"blob", "header", "ros-yaml"}))
      ->capture_default_str();
  command->add_option("--scalar", options->scalar, "Number format: double, float, q<I>.<F>")->capture_default_str();
  command->add_option("--rate", options->rate, "ros-yaml: points per second, a rate (100Hz, 1kHz)")
      ->type_name("RATE")
      ->capture_default_str();
  command->add_option("--joint-names", options->joint_names,
                      "ros-yaml: the robot's joint names, one per joint in order (default: the plan's)")
      ->delimiter(',');
  command->add_option("--symbol", options->symbol, "Name of the array in the header")->capture_default_str();
  command->add_option("--position-tolerance", options->position_tolerance,
                      "Largest position error accepted, in the plan's unit")
      ->capture_default_str();
  command->add_option("--derivative-tolerance", options->derivative_tolerance,
                      "Largest error of q', q'', q''' accepted, as a share of the limit")
      ->capture_default_str();
  command->add_option("-o,--output", options->output, "Output file (default: stdout; a blob not to a terminal)");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
