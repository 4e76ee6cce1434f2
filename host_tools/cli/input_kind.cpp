#include "input_kind.hpp"

#include <algorithm>

#include "blob_report.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/files.hpp"

namespace mqrbf::cli {
namespace {

// A key at the start of a line of block YAML: "waypoints:" is what every task has.
bool has_block_key(std::string_view text, std::string_view key) {
  for (std::size_t at = text.find(key); at != std::string_view::npos; at = text.find(key, at + 1)) {
    const bool line_start = at == 0 || text[at - 1] == '\n';
    if (line_start && text.substr(at + key.size()).starts_with(":")) return true;
  }
  return false;
}

}  // namespace

InputKind kind_of(std::span<const std::byte> bytes) {
  if (looks_like_blob(bytes)) return InputKind::blob;
  std::string_view text = text_of(bytes);
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // a BOM an editor added
  if (text.starts_with("T,JM")) return InputKind::front;        // pareto's header row
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && text[first] == '{') {
    // JSON is YAML too: only a plan's own keys make it a plan.
    return text.find("\"knots\"") != std::string_view::npos || text.find("\"basis\"") != std::string_view::npos
               ? InputKind::plan
               : InputKind::unknown;
  }
  if (has_block_key(text, "waypoints")) return InputKind::task;
  if (has_block_key(text, "drives") || has_block_key(text, "bus")) return InputKind::bus;  // docs/bus-config.md
  if (has_block_key(text, "joints")) return InputKind::task;
  return InputKind::unknown;
}

std::string_view describe(InputKind kind) {
  switch (kind) {
    case InputKind::task:
      return "a task (YAML)";
    case InputKind::plan:
      return "a PLAN.json";
    case InputKind::blob:
      return "a trajectory blob";
    case InputKind::front:
      return "a Pareto front (CSV)";
    case InputKind::bus:
      return "a bus configuration (YAML)";
    case InputKind::unknown:
      break;
  }
  return "an unrecognised file";
}

planner::Result<std::vector<std::byte>> read_input(const std::string& path, std::initializer_list<InputKind> takes,
                                                   std::string_view command) {
  planner::Result<std::vector<std::byte>> bytes = planner::read_input_bytes(path);
  if (!bytes) return bytes;
  const InputKind kind = kind_of(*bytes);
  if (kind == InputKind::unknown || std::find(takes.begin(), takes.end(), kind) != takes.end()) return bytes;
  std::string wanted;
  for (const InputKind take : takes) wanted += (wanted.empty() ? "" : " or ") + std::string(describe(take));
  return planner::Error{planner::path_for_message(path) + ": this is " + std::string(describe(kind)) + "; `" +
                        std::string(command) + "` takes " + wanted};
}

planner::Result<planner::Task> load_task_for(const std::string& path, std::string_view command) {
  const planner::Result<std::vector<std::byte>> bytes = read_input(path, {InputKind::task}, command);
  if (!bytes) return bytes.error();
  return planner::parse_task(text_of(*bytes), path);
}

planner::Result<planner::Plan> load_plan_for(const std::string& path, std::string_view command) {
  const planner::Result<std::vector<std::byte>> bytes = read_input(path, {InputKind::plan}, command);
  if (!bytes) return bytes.error();
  return planner::parse_plan(text_of(*bytes), path);
}

}  // namespace mqrbf::cli
