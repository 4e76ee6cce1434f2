#pragma once
// Subcommands of the mqrbf tool. Each adds itself to the application and returns the
// function that main() runs when that subcommand was given.

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace mqrbf::cli {

// Documented in the README; scripts depend on them.
enum ExitCode : int {
  kExitOk = 0,
  kExitRejected = 1,  // valid input, but no acceptable trajectory (or verification failed)
  kExitBadInput = 2,  // unreadable or invalid input: file, field or flag
};

using Runner = std::function<int()>;

Runner add_analyze_command(CLI::App& app);
Runner add_plan_command(CLI::App& app);
Runner add_pareto_command(CLI::App& app);
Runner add_compare_command(CLI::App& app);
Runner add_export_command(CLI::App& app);
Runner add_inspect_command(CLI::App& app);
Runner add_verify_command(CLI::App& app);
Runner add_sample_command(CLI::App& app);
Runner add_plot_command(CLI::App& app);
Runner add_run_command(CLI::App& app);
Runner add_drive_sim_command(CLI::App& app);

// Prints "mqrbf: <message>" as one line on stderr and returns the exit code.
int report_error(const std::string& message, ExitCode code);

// Before any work: kExitOk if -o PATH can be written ("" and "-" are stdout), else the
// one-line error reported and kExitBadInput.
int check_output(const std::string& path);

// Writes text to stdout (path "" or "-") or whole to the file, never half of it;
// returns the exit code.
int write_output(const std::string& path, const std::string& text);

}  // namespace mqrbf::cli
