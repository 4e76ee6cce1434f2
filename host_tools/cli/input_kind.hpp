#pragma once
// What a file the tool reads is, told from its first bytes: a task (YAML), a PLAN.json, a
// trajectory blob (its magic), a Pareto front (CSV) or a bus configuration (YAML, run --bus). A command given a file of
// another kind says so in one line ("puma.mqt: this is a trajectory blob; `mqrbf plot` takes a PLAN.json"), exit 2,
// instead of the words of the parser that choked on it.

#include <cstddef>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::cli {

enum class InputKind { task, plan, blob, front, bus, unknown };

// `unknown` when nothing marks it: the parser of the expected kind then says what is wrong.
InputKind kind_of(std::span<const std::byte> bytes);

// "a task (YAML)", "a PLAN.json", "a trajectory blob", "a Pareto front (CSV)", …
std::string_view describe(InputKind kind);

// The file's bytes, read once (a pipe cannot be read twice), or the one-line error: the
// file's own, or "FILE: this is X; `<command>` takes Y" when it is of a kind not taken.
// `command` is how the user reaches the file: "mqrbf plot", "mqrbf verify --limits".
planner::Result<std::vector<std::byte>> read_input(const std::string& path, std::initializer_list<InputKind> takes,
                                                   std::string_view command);

// read_input of one kind, then its parser.
planner::Result<planner::Task> load_task_for(const std::string& path, std::string_view command);
planner::Result<planner::Plan> load_plan_for(const std::string& path, std::string_view command);

inline std::string_view text_of(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

}  // namespace mqrbf::cli
