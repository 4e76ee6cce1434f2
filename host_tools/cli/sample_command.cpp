#include <iostream>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "blob_report.hpp"
#include "commands.hpp"
#include "input_kind.hpp"
#include "mqrbf/blob.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/sampling.hpp"
#include "units.hpp"

namespace mqrbf::cli {
namespace {

struct SampleOptions {
  std::string input;
  std::string rate = "1kHz";
  std::string output;
};

planner::Result<planner::Samples> sample_file(const SampleOptions& options, double rate) {
  // A --rate error names the flag; any other names the file.
  const auto named = [&options](planner::Result<planner::Samples> samples) -> planner::Result<planner::Samples> {
    if (!samples && samples.error().message.rfind("--rate", 0) != 0) {
      return planner::Error{options.input + ": " + samples.error().message};
    }
    return samples;
  };
  const planner::Result<std::vector<std::byte>> file =
      read_input(options.input, {InputKind::plan, InputKind::blob}, "mqrbf sample");
  if (!file) return file.error();
  const std::span<const std::byte> bytes(*file);
  if (looks_like_blob(bytes)) {
    BlobView view;
    if (const Status status = parse_blob(bytes, view); !status.ok()) {
      return planner::Error{invalid_blob_message(options.input, status)};
    }
    return named(planner::sample(view, rate));
  }
  const planner::Result<planner::Plan> plan =
      planner::parse_plan(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), options.input);
  if (!plan) return plan.error();
  return named(planner::sample(plan->trajectory, rate));
}

int run(const SampleOptions& options) {
  if (const int writable = check_output(options.output); writable != kExitOk) return writable;
  const planner::Result<double> rate = parse_rate(options.rate, "--rate");
  if (!rate) return report_error(rate.error().message, kExitBadInput);
  const planner::Result<planner::Samples> samples = sample_file(options, *rate);
  if (!samples) {
    return report_error(samples.error().message, kExitBadInput);
  }
  return write_output(options.output, planner::samples_to_csv(*samples));
}

}  // namespace

Runner add_sample_command(CLI::App& app) {
  auto options = std::make_shared<SampleOptions>();
  CLI::App* command = app.add_subcommand(
      "sample", "Evaluate a plan or a blob at a fixed rate: time, then q, q', q'', q''' of every joint, as CSV");
  command->footer(
      "Sample k is at t = k / rate exactly, up to the last one at or before T, then one at T itself\n"
      "when T is off the grid: the last row is where the motion ends. Units are the plan's (deg or rad); the header "
      "names them. A blob (.mqt, recognised by\n"
      "its magic) is evaluated by the firmware's Evaluator in its own number format (double, float,\n"
      "or fixed point q3.28 … q23.8 and q7.56 … q47.16 in steps of 4), at a period of whole\n"
      "nanoseconds, as the controller runs it.\n"
      "Examples:\n"
      "  mqrbf sample puma.plan.json --rate 1kHz -o puma.csv\n"
      "  mqrbf sample puma.mqt --rate 500");
  command->add_option("input", options->input, "PLAN.json or trajectory blob")->required();
  command->add_option("--rate", options->rate, "Samples per second, a rate (500Hz, 1kHz)")
      ->type_name("RATE")
      ->capture_default_str();
  command->add_option("-o,--output", options->output, "Output CSV (default: stdout)");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
