#include <algorithm>
#include <iostream>
#include <map>
#include <string_view>
#include <vector>

#include "commands.hpp"
#include "mqrbf/planner/did_you_mean.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/plan_file.hpp"

namespace {

// Every long flag of a command, spelt as typed: "--total-time".
std::vector<std::string> flags_of(const CLI::App& command) {
  std::vector<std::string> flags;
  for (const CLI::Option* option : command.get_options()) {
    for (const std::string& name : option->get_lnames()) flags.push_back("--" + name);
  }
  return flags;
}

// Every default shown one way, at the end of its description: "(default: 1ms)". CLI11
// would print "TEXT=1ms", "FLOAT=[1000] ..." or nothing, depending on how it was given.
void show_defaults_in_descriptions(CLI::App& command) {
  for (CLI::Option* option : command.get_options()) {
    std::string value = option->get_default_str();
    if (value.empty()) continue;
    if (value.size() > 1 && value.front() == '[' && value.back() == ']') value = value.substr(1, value.size() - 2);
    option->description(option->get_description() + " (default: " + value + ")");
    option->default_str("");
  }
}

std::string suggestion(std::string_view word, const std::vector<std::string>& names) {
  const std::vector<std::string_view> candidates(names.begin(), names.end());
  return mqrbf::planner::did_you_mean(word, candidates);
}

// CLI11's own words for a misspelt command or flag ("A subcommand is required", "The
// following arguments were not expected: 9 --total-tme") name neither the word nor what
// was meant; this says both, the way a misspelt task key is reported.
std::vector<std::string> commands_of(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* command : app.get_subcommands({})) names.push_back(command->get_name());
  return names;
}

std::string unknown_command(std::string_view word, const CLI::App& app) {
  const std::vector<std::string> names = commands_of(app);
  return "unknown command " + mqrbf::planner::escape::for_message(word) + suggestion(word, names) +
         " (mqrbf --help lists the commands)";
}

std::string unexpected_argument(const CLI::App& command) {
  const std::string& name = command.get_name();
  const std::vector<std::string> extras = command.remaining();
  for (const std::string& extra : extras) {
    if (extra.size() > 1 && extra.front() == '-') {
      const std::string flag = extra.substr(0, extra.find('='));
      return name + ": unknown option " + mqrbf::planner::escape::for_message(flag) + suggestion(flag, flags_of(command)) +
             " (mqrbf " + name + " --help lists the options)";
    }
  }
  return name + ": unexpected argument " + mqrbf::planner::escape::for_message(extras.front()) + " (mqrbf " + name +
         " --help says what it takes)";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mqrbf::cli;
  CLI::App app{"mqrbf: smooth, jerk-limited joint trajectories from multiquadric radial basis functions"};
  app.set_version_flag("--version", MQRBF_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 ok; 1 valid input but no acceptable result (infeasible, not safe to run, refused);\n"
      "2 bad input (file, field, flag); run only: 3 stopped by a fault (controlled stop) or ended off\n"
      "target, 4 the drives did not start (nothing moved).\n"
      "Durations take a unit (1ms, 250us, 0.001s); times of the motion (--total-time) may be bare\n"
      "seconds, periods and time-outs may not. Rates take Hz or kHz (a bare number is Hz).\n"
      "mqrbf COMMAND --help says more.");

  std::map<const CLI::App*, Runner> runners;
  const auto add = [&](Runner runner) { runners.emplace(app.get_subcommands({}).back(), std::move(runner)); };
  add(add_analyze_command(app));
  add(add_plan_command(app));
  add(add_pareto_command(app));
  add(add_compare_command(app));
  add(add_export_command(app));
  add(add_inspect_command(app));
  add(add_verify_command(app));
  add(add_sample_command(app));
  add(add_plot_command(app));
  add(add_run_command(app));
  add(add_drive_sim_command(app));

  for (CLI::App* command : app.get_subcommands({})) {
    command->allow_extras();
    show_defaults_in_descriptions(*command);
  }
  if (const std::vector<std::string> commands = commands_of(app);
      argc > 1 && argv[1][0] != '-' && std::find(commands.begin(), commands.end(), argv[1]) == commands.end()) {
    return report_error(unknown_command(argv[1], app), kExitBadInput);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& success) {
    return app.exit(success);  // --help, --version
  } catch (const CLI::ParseError& error) {
    return report_error(error.what(), kExitBadInput);
  }
  for (const auto& [subcommand, runner] : runners) {
    if (subcommand->parsed()) {
      if (!subcommand->remaining().empty()) return report_error(unexpected_argument(*subcommand), kExitBadInput);
      return runner();
    }
  }
  return report_error("no command given (try --help)", kExitBadInput);
}

namespace mqrbf::cli {

int report_error(const std::string& message, ExitCode code) {
  std::cerr << "mqrbf: " << message << std::endl;
  return code;
}

int check_output(const std::string& path) {
  if (path.empty() || path == "-") return kExitOk;
  if (const auto writable = planner::check_output_path(path); !writable) {
    return report_error(writable.error().message, kExitBadInput);
  }
  return kExitOk;
}

int write_output(const std::string& path, const std::string& text) {
  if (path.empty() || path == "-") {
    std::cout << text;
    return kExitOk;
  }
  if (const auto written = planner::write_file_atomically(path, text); !written) {
    return report_error(written.error().message, kExitBadInput);
  }
  return kExitOk;
}

}  // namespace mqrbf::cli
