#include <iostream>
#include <map>

#include "commands.hpp"
#include "mqrbf/planner/plan_file.hpp"

int main(int argc, char** argv) {
  using namespace mqrbf::cli;
  CLI::App app{"mqrbf: smooth, jerk-limited joint trajectories from multiquadric radial basis functions"};
  app.set_version_flag("--version", MQRBF_VERSION);
  app.require_subcommand(1);
  app.footer("Exit status: 0 ok, 1 no acceptable trajectory, 2 bad input.");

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

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& success) {
    return app.exit(success);  // --help, --version
  } catch (const CLI::ParseError& error) {
    return report_error(error.what(), kExitBadInput);
  }
  for (const auto& [subcommand, runner] : runners) {
    if (subcommand->parsed()) {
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
