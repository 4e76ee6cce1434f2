#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "blob_report.hpp"
#include "commands.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/plan_file.hpp"

namespace mqrbf::cli {
namespace {

struct VerifyCommandOptions {
  std::string blob_path;
  std::string scalar;  // empty: the blob's own format
  std::string plan_path;
  double period_ms = 1.0;
  double position_tolerance = 1e-3;
  double derivative_tolerance = 0.01;
};

int run(const VerifyCommandOptions& options) {
  std::optional<planner::ScalarChoice> scalar;
  if (!options.scalar.empty()) {
    scalar = planner::parse_scalar(options.scalar);
    if (!scalar) {
      return report_error("--scalar: '" + options.scalar + "' is not a number format (double, float, q<I>.<F>)",
                          kExitBadInput);
    }
  }
  if (!(options.period_ms > 0.0)) {
    return report_error("--period: must be positive", kExitBadInput);
  }
  const planner::Result<std::vector<std::byte>> bytes = planner::read_binary_file(options.blob_path);
  if (!bytes) {
    return report_error(bytes.error().message, kExitBadInput);
  }
  BlobView stored;
  if (const Status status = parse_blob(*bytes, stored); !status.ok()) {
    return report_error(invalid_blob_message(options.blob_path, status), kExitBadInput);
  }
  planner::BlobContents contents = planner::decode_blob(stored);
  // The reference: the plan, or the blob's own numbers, in double.
  planner::Trajectory reference = planner::trajectory_of(contents);
  if (!options.plan_path.empty()) {
    planner::Result<planner::Plan> plan = planner::load_plan(options.plan_path);
    if (!plan) {
      return report_error(plan.error().message, kExitBadInput);
    }
    reference = std::move(plan->trajectory);
  }
  // Another format than the stored one: re-encode the numbers as export would.
  std::vector<std::byte> reencoded;
  BlobView view = stored;
  if (scalar && !(*scalar == planner::ScalarChoice{stored.scalar, stored.fraction_bits})) {
    contents.scalar = *scalar;
    planner::Result<std::vector<std::byte>> encoded = planner::encode_blob(contents);
    if (!encoded) {
      return report_error(options.blob_path + ": " + encoded.error().message, kExitRejected);
    }
    reencoded = std::move(encoded).value();
    if (const Status status = parse_blob(reencoded, view); !status.ok()) {
      return report_error(invalid_blob_message(options.blob_path, status), kExitRejected);
    }
  }
  planner::VerifyOptions verify_options;
  verify_options.period_ns = static_cast<std::int64_t>(options.period_ms * 1e6 + 0.5);
  verify_options.position_tolerance = options.position_tolerance;
  verify_options.derivative_tolerance = options.derivative_tolerance;
  const planner::Result<planner::VerifyReport> report = planner::verify_blob(view, reference, verify_options);
  if (!report) {
    return report_error(options.blob_path + ": " + report.error().message, kExitBadInput);
  }
  std::ostringstream out;
  out << options.blob_path << ": against " << (options.plan_path.empty() ? "its own numbers" : options.plan_path)
      << " in double\n";
  print_verify_report(out, *report, view.units);
  std::cout << out.str();
  return report->within_tolerance() && report->limits_hold ? kExitOk : kExitRejected;
}

}  // namespace

Runner add_verify_command(CLI::App& app) {
  auto options = std::make_shared<VerifyCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "verify", "Evaluate a blob with the firmware evaluator in a number format on a dense grid and compare with "
                "double: max error of q, q', q'', q''' and whether every limit holds");
  command->footer("Example:\n  mqrbf verify puma.mqt --scalar float --plan puma.plan.json\n"
                  "Exit status 1 when the error exceeds the tolerance or a limit no longer holds.");
  command->add_option("blob", options->blob_path, "Trajectory blob (.mqt)")->required();
  command->add_option("--scalar", options->scalar, "Number format (default: the blob's own)");
  command->add_option("--plan", options->plan_path, "PLAN.json to compare with (default: the blob's numbers)");
  command->add_option("--period", options->period_ms, "Grid step in ms")->capture_default_str();
  command->add_option("--position-tolerance", options->position_tolerance, "In the plan's unit")
      ->capture_default_str();
  command->add_option("--derivative-tolerance", options->derivative_tolerance, "Share of the limit")
      ->capture_default_str();
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
