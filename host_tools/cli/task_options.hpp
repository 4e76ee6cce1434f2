#pragma once
// Command-line values that override a task file, shared by every command that reads one.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::cli {

struct TaskOverrides {
  std::string kernel;
  std::string form;
  std::vector<double> sigma;
  std::vector<std::string> intervals;  // durations (units.hpp): 2,2.5 or 2s,2500ms
  std::optional<double> delta;
};

void add_task_override_options(CLI::App& command, TaskOverrides& overrides);

// Loads the task and applies the overrides, checked as strictly as the file itself.
// `command` names the command in the message for a file of another kind (input_kind.hpp).
planner::Result<planner::Task> load_task_with_overrides(const std::string& path, const TaskOverrides& overrides,
                                                        std::string_view command);

}  // namespace mqrbf::cli
