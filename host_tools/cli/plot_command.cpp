#include <unistd.h>

#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "input_kind.hpp"
#include "figures.hpp"
#include "gnuplot.hpp"
#include "mqrbf/planner/plan_file.hpp"

namespace mqrbf::cli {
namespace {

struct PlotOptions {
  std::string plan_path;
  std::vector<std::string> compare;
  std::string output;
  std::string size = "1200,1500";
  std::string format;  // png or svg; default: -o's extension, PNG on stdout
};

int run(const PlotOptions& options) {
  // Flags first: a bad one is reported before any file is read.
  // Without -o: the image on stdout (PNG unless --format svg), not on a terminal.
  const bool to_stdout = options.output.empty() || options.output == "-";
  if (to_stdout && ::isatty(STDOUT_FILENO) == 1) {
    return report_error("-o: an image is binary and stdout is a terminal; give -o FILE.png|.svg or redirect stdout",
                        kExitBadInput);
  }
  const ImageFormat asked = options.format == "svg" ? ImageFormat::svg : ImageFormat::png;
  const planner::Result<ImageFormat> format =
      to_stdout ? planner::Result<ImageFormat>{asked} : image_format_of(options.output, "-o");
  if (!format) return report_error(format.error().message, kExitBadInput);
  if (!options.format.empty() && *format != asked) {
    return report_error(
        "--format: " + options.format + ", but -o names a ." + (*format == ImageFormat::svg ? "svg" : "png") + " file",
        kExitBadInput);
  }
  const planner::Result<ImageSize> size = parse_image_size(options.size, "--size");
  if (!size) return report_error(size.error().message, kExitBadInput);
  if (const int writable = check_output(options.output); writable != kExitOk) return writable;

  std::vector<LabeledPlan> plans;
  std::vector<std::string> paths{options.plan_path};
  paths.insert(paths.end(), options.compare.begin(), options.compare.end());
  for (const std::string& path : paths) {
    planner::Result<planner::Plan> plan =
        load_plan_for(path, path == options.plan_path ? "mqrbf plot" : "mqrbf plot --compare");
    if (!plan) return report_error(plan.error().message, kExitBadInput);
    plans.push_back({path, std::move(plan).value()});
  }
  if (const auto drawn = render_profiles(plans, {options.output, *format, *size, {}}); !drawn) {
    return report_error(drawn.error().message, kExitBadInput);
  }
  return kExitOk;
}

}  // namespace

Runner add_plot_command(CLI::App& app) {
  auto options = std::make_shared<PlotOptions>();
  CLI::App* command = app.add_subcommand(
      "plot", "Draw a plan's position, velocity, acceleration and jerk profiles (PNG or SVG, through gnuplot)");
  command->footer(
      "Four stacked panels with every joint; waypoints marked, each joint's limits (the plan's \"limits\")\n"
      "dashed in its colour and labelled, far ones marked off scale; above each panel the limit verify\n"
      "calls tightest in it, circled on its curve. Plans given with --compare are drawn lighter, keyed\n"
      "with their T, JM and tightest limit. Needs gnuplot (Debian: gnuplot-nox).\n"
      "Examples:\n"
      "  mqrbf plot puma.plan.json -o puma.png\n"
      "  mqrbf plot puma.plan.json --compare puma-min-time.plan.json -o compare.svg --size 1600,1800");
  command->add_option("plan", options->plan_path, "PLAN.json")->required();
  command->add_option("--compare", options->compare, "Further PLAN.json files drawn over the first")->take_all();
  command->add_option("-o,--output", options->output,
                      "Output image: .png or .svg (default: stdout, not to a terminal)");
  command->add_option("--size", options->size, "Image size WIDTH,HEIGHT in pixels")->capture_default_str();
  command->add_option("--format", options->format, "png or svg (default: -o's extension; PNG on stdout)")
      ->check(CLI::IsMember({"png", "svg"}));
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
