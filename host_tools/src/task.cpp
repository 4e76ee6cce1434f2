// Task files: YAML text in, a validated Task out. The schema is docs/task-format.md.

#include "mqrbf/planner/task.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <span>
#include <system_error>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "mqrbf/planner/did_you_mean.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/files.hpp"

namespace mqrbf::planner {
namespace {

using Keys = std::span<const std::string_view>;

constexpr std::array<std::string_view, 11> kTaskKeys{
    "name",  "units",    "joints",        "limits",    "waypoints", "intervals",
    "sigma", "boundary", "interpolation", "objective", "bounds"};
constexpr std::array<std::string_view, 3> kObjectiveKeys{"weights", "total_time", "min_time"};
constexpr std::array<std::string_view, 2> kWeightKeys{"time", "jerk"};
constexpr std::array<std::string_view, 2> kBoundsKeys{"interval", "sigma"};
constexpr std::array<std::string_view, 3> kDerivativeKeys{"velocity", "acceleration", "jerk"};
constexpr std::array<std::string_view, 2> kBoundaryKeys{"start", "end"};
constexpr std::array<std::string_view, 4> kInterpolationKeys{"kernel", "form", "delta",
                                                             "max_condition"};

struct KernelName {
  KernelType type;
  std::string_view short_name;
  std::string_view long_name;
};
constexpr std::array<KernelName, 4> kKernelNames{{
    {KernelType::multiquadric, "mq", "multiquadric"},
    {KernelType::gaussian, "ga", "gaussian"},
    {KernelType::inverse_multiquadric, "imq", "inverse_multiquadric"},
    {KernelType::inverse_quadric, "iq", "inverse_quadric"},
}};

// Thrown by the readers below and caught only in parse_task. Validation nests deep and
// the first problem ends it, so unwinding lets every reader simply return its value.
struct Failure {
  std::string message;
};

// Messages quote the user's text, which YAML lets contain line breaks; the contract is
// one line per error.
std::string one_line(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      out += c;
    }
  }
  return out;
}

std::string located(std::string_view source, const YAML::Mark& mark) {
  std::string out(source);
  if (!mark.is_null()) out += ":" + std::to_string(mark.line + 1);
  return out;
}

std::string child_path(std::string_view parent, std::string_view key) {
  std::string out(parent);
  if (!out.empty()) out += '.';
  out += key;
  return out;
}

std::string index_path(std::string_view parent, std::size_t index) {
  return std::string(parent) + "[" + std::to_string(index) + "]";
}

std::string count_of(std::size_t count, std::string_view noun) {
  return std::to_string(count) + " " + std::string(noun) + (count == 1 ? "" : "s");
}

std::string join(Keys keys) {
  std::string out;
  for (const std::string_view key : keys) {
    if (!out.empty()) out += ", ";
    out += key;
  }
  return out;
}

// "95.0000001 is beyond ... limit 95": as many digits as tell a value from its limit.
// (safety.hpp's distinguishable() does the same; the task reader is built alone, in
// the fuzzer, and stays free of the verdict.)
std::pair<std::string, std::string> apart(double value, double limit) {
  char a[32];
  char b[32];
  for (int digits = 4;; ++digits) {
    std::snprintf(a, sizeof a, "%.*g", digits, value);
    std::snprintf(b, sizeof b, "%.*g", digits, limit);
    if (std::string_view(a) != std::string_view(b) || digits >= 17) return {a, b};
  }
}

// A near miss is almost always a typo; naming the intended key saves a trip to the docs.
std::string suggestion(std::string_view key, Keys allowed) { return did_you_mean(key, allowed); }

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return escape::for_message(node.Scalar());
    case YAML::NodeType::Sequence:
      return node.size() == 0 ? "an empty list" : "a list";
    case YAML::NodeType::Map:
      return node.size() == 0 ? "an empty mapping" : "a mapping";
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) ==
           std::tolower(static_cast<unsigned char>(y));
  });
}

// YAML's spellings of the non-finite floats, which std::from_chars does not know.
bool is_yaml_non_finite(std::string_view text) {
  if (text.starts_with('+') || text.starts_with('-')) text.remove_prefix(1);
  return equals_ignoring_case(text, ".inf") || equals_ignoring_case(text, ".nan");
}

std::optional<Units> parse_units(std::string_view text) {
  if (text == "deg") return Units::deg;
  if (text == "rad") return Units::rad;
  return std::nullopt;
}

enum class Bound { any, non_negative, positive };

// A node together with what messages call it: its key path and the line of its key.
// The key's line, not the value's: yaml-cpp marks an empty value (`start:` and nothing
// after it) at the next token, which may be lines further down.
struct Field {
  YAML::Node node;
  std::string path;
  YAML::Mark mark;
};

class TaskReader {
 public:
  explicit TaskReader(std::string_view source) : source_(source) {}

  Task read(const YAML::Node& root_node) const {
    const Field root{root_node, "", root_node.Mark()};
    expect_keys(root, kTaskKeys);

    Task task;
    task.source = std::string(source_);
    const std::optional<Field> name = member(root, "name");
    task.name = name ? text(*name) : std::filesystem::path(source_).stem().string();

    const Field units = require(root, "units");
    const std::optional<Units> parsed_units = parse_units(text(units));
    if (!parsed_units) {
      fail(units, "unknown units " + describe(units.node) + " (expected deg or rad)");
    }
    task.units = *parsed_units;

    task.joints = read_joints(require(root, "joints"));
    const std::size_t joints = task.joints.size();
    task.waypoints = read_waypoints(require(root, "waypoints"), joints);
    const auto knots = static_cast<std::size_t>(task.waypoints.rows());

    if (const std::optional<Field> limits = member(root, "limits")) {
      task.limits = read_limits(*limits, joints);
    }
    if (const std::optional<Field> intervals = member(root, "intervals")) {
      task.intervals =
          numbers(*intervals, knots - 1, "one per interval between " + count_of(knots, "waypoint"),
                  Bound::positive);
    }
    const std::optional<Field> sigma = member(root, "sigma");
    task.sigma = sigma ? read_sigma(*sigma, joints) : std::vector<double>(joints, 1.0);
    if (const std::optional<Field> boundary = member(root, "boundary")) {
      task.boundary = read_boundary(*boundary, joints);
    }
    if (const std::optional<Field> interpolation = member(root, "interpolation")) {
      task.interpolation = read_interpolation(*interpolation);
    }
    if (const std::optional<Field> objective = member(root, "objective")) {
      task.objective = read_objective(*objective);
    }
    if (const std::optional<Field> bounds = member(root, "bounds")) {
      task.bounds = read_bounds(*bounds);
    }
    return task;
  }

 private:
  [[noreturn]] void fail(const YAML::Mark& mark, std::string_view path,
                         std::string_view what) const {
    std::string message = located(source_, mark) + ": ";
    if (!path.empty()) message += std::string(path) + ": ";
    message += what;
    throw Failure{one_line(message)};
  }
  [[noreturn]] void fail(const Field& field, std::string_view what) const {
    fail(field.mark, field.path, what);
  }

  // Every mapping is closed: a misspelt optional key would otherwise be ignored and its
  // default used without a word.
  void expect_keys(const Field& map, Keys allowed) const {
    if (!map.node.IsMap()) {
      fail(map, "expected a mapping with keys " + join(allowed) + ", got " + describe(map.node));
    }
    std::vector<std::string> seen;
    for (const auto& entry : map.node) {
      const YAML::Node& key = entry.first;
      if (!key.IsScalar()) fail(key.Mark(), map.path, "expected a key name, got " + describe(key));
      const std::string& name = key.Scalar();
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        fail(key.Mark(), child_path(map.path, name),
             "unknown key" + suggestion(name, allowed) + " (allowed: " + join(allowed) + ")");
      }
      // yaml-cpp keeps both copies of a repeated key and lookups see only the first.
      if (std::find(seen.begin(), seen.end(), name) != seen.end()) {
        fail(key.Mark(), child_path(map.path, name), "duplicate key");
      }
      seen.push_back(name);
    }
  }

  // Only for mappings that passed expect_keys, so every key is a scalar.
  std::optional<Field> member(const Field& map, std::string_view key) const {
    for (const auto& entry : map.node) {
      if (entry.first.Scalar() == key) {
        return Field{entry.second, child_path(map.path, key), entry.first.Mark()};
      }
    }
    return std::nullopt;
  }

  Field require(const Field& map, std::string_view key) const {
    std::optional<Field> field = member(map, key);
    if (!field) {
      // The root's line is that of its first key, which would only mislead.
      fail(map.path.empty() ? YAML::Mark::null_mark() : map.mark, child_path(map.path, key),
           "missing (required)");
    }
    return std::move(*field);
  }

  static Field element(const Field& list, std::size_t index) {
    const YAML::Node node = list.node[index];
    return Field{node, index_path(list.path, index), node.Mark()};
  }

  std::string text(const Field& field) const {
    if (!field.node.IsScalar() || field.node.Scalar().empty()) {
      fail(field, "expected a non-empty string, got " + describe(field.node));
    }
    // YAML is Unicode: other bytes would reach the plan's JSON, which cannot hold them.
    if (!escape::is_utf8(field.node.Scalar())) fail(field, "not UTF-8 text: " + escape::for_message(field.node.Scalar()));
    return field.node.Scalar();
  }

  double number(const Field& field, Bound bound) const {
    // A quoted scalar is a string in YAML ("12"), even when it spells a number: taken
    // as one, a limit typed as text would pass unnoticed where other readers refuse it.
    if (!field.node.IsScalar() || field.node.Tag() == "!") {
      fail(field, "expected a number, got " + describe(field.node) +
                      (field.node.IsScalar() ? " (a quoted string; write the number without quotes)" : ""));
    }
    const std::string& text = field.node.Scalar();
    // from_chars, unlike streams, ignores the global locale; it does not take a '+'.
    std::string_view digits = text;
    if (digits.starts_with('+') && !digits.substr(1).starts_with('-')) digits.remove_prefix(1);
    double value = 0.0;
    const char* const end = digits.data() + digits.size();
    const auto [stop, error] = std::from_chars(digits.data(), end, value);
    if (error == std::errc::result_out_of_range) {
      fail(field, "number out of range, got " + describe(field.node));
    }
    if (error != std::errc() || stop != end) {
      fail(field, std::string(is_yaml_non_finite(text) ? "expected a finite number, got "
                                                       : "expected a number, got ") +
                      describe(field.node));
    }
    if (!std::isfinite(value)) fail(field, "expected a finite number, got " + describe(field.node));
    if (bound == Bound::positive && !(value > 0.0)) fail(field, "must be > 0, got " + text);
    if (bound == Bound::non_negative && !(value >= 0.0)) fail(field, "must be >= 0, got " + text);
    return value;
  }

  std::vector<double> numbers(const Field& list, std::size_t count, std::string_view per,
                              Bound bound) const {
    const std::string expected = count_of(count, "value") + " (" + std::string(per) + ")";
    if (!list.node.IsSequence()) {
      fail(list, "expected a list of " + expected + ", got " + describe(list.node));
    }
    if (list.node.size() != count) {
      fail(list, "expected " + expected + ", got " + std::to_string(list.node.size()));
    }
    std::vector<double> values;
    values.reserve(count);
    for (std::size_t i = 0; i < count; ++i) values.push_back(number(element(list, i), bound));
    return values;
  }

  std::vector<std::string> read_joints(const Field& list) const {
    if (!list.node.IsSequence() || list.node.size() == 0) {
      fail(list, "expected a non-empty list of joint names, got " + describe(list.node));
    }
    if (list.node.size() > kMaxTaskJoints) {
      fail(list, std::to_string(list.node.size()) + " joints; at most " + std::to_string(kMaxTaskJoints) +
                     " are supported");
    }
    std::vector<std::string> joints;
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Field joint = element(list, i);
      std::string name = text(joint);
      if (std::find(joints.begin(), joints.end(), name) != joints.end()) {
        fail(joint, "duplicate joint name " + escape::for_message(name));
      }
      joints.push_back(std::move(name));
    }
    return joints;
  }

  Eigen::MatrixXd read_waypoints(const Field& list, std::size_t joints) const {
    if (!list.node.IsSequence()) {
      fail(list, "expected a list of rows, one per knot, got " + describe(list.node));
    }
    const std::size_t knots = list.node.size();
    if (knots < 2) fail(list, "expected at least 2 rows (knots), got " + std::to_string(knots));
    if (knots > kMaxTaskWaypoints) {
      fail(list, std::to_string(knots) + " waypoints; at most " + std::to_string(kMaxTaskWaypoints) +
                     " are supported");
    }
    Eigen::MatrixXd waypoints(static_cast<Eigen::Index>(knots), static_cast<Eigen::Index>(joints));
    for (std::size_t i = 0; i < knots; ++i) {
      const std::vector<double> row =
          numbers(element(list, i), joints, "one per joint", Bound::any);
      waypoints.row(static_cast<Eigen::Index>(i)) =
          Eigen::Map<const Eigen::RowVectorXd>(row.data(), static_cast<Eigen::Index>(joints));
    }
    return waypoints;
  }

  Limits read_limits(const Field& map, std::size_t joints) const {
    expect_keys(map, kDerivativeKeys);
    const auto list = [&](std::string_view key) {
      // Zero is a valid limit (a joint that must not move); whether the task can meet
      // it is the planner's question, answered with the joint and quantity that bind.
      return numbers(require(map, key), joints, "one per joint", Bound::non_negative);
    };
    // Braced initialisation evaluates left to right, so errors come in schema order.
    return Limits{list("velocity"), list("acceleration"), list("jerk")};
  }

  std::vector<double> read_sigma(const Field& field, std::size_t joints) const {
    if (field.node.IsScalar()) return std::vector<double>(joints, number(field, Bound::positive));
    return numbers(field, joints, "one per joint, or a single number", Bound::positive);
  }

  Boundary read_boundary(const Field& map, std::size_t joints) const {
    expect_keys(map, kBoundaryKeys);
    Boundary boundary;
    if (const std::optional<Field> start = member(map, "start")) boundary.start = read_end(*start, joints);
    if (const std::optional<Field> end = member(map, "end")) boundary.end = read_end(*end, joints);
    return boundary;
  }

  // A listed end constrains exactly the derivatives it names; the rest are free. Each is
  // one number for every joint or a list of one per joint (a robot's moving state).
  EndConditions read_end(const Field& map, std::size_t joints) const {
    expect_keys(map, kDerivativeKeys);
    const auto value = [&](std::string_view key) -> std::optional<JointValues> {
      const std::optional<Field> field = member(map, key);
      if (!field || field->node.IsNull()) return std::nullopt;
      if (field->node.IsScalar()) return JointValues(number(*field, Bound::any));
      if (field->node.IsSequence()) {
        for (std::size_t j = 0; j < field->node.size() && j < joints; ++j) {
          // The joints share the system's rows: a derivative is free at all of them or none.
          if (field->node[j].IsNull()) {
            fail(element(*field, j), "~ (free) applies to every joint: give a number here, or ~ for the whole " +
                                         std::string(key));
          }
        }
      }
      return JointValues(numbers(*field, joints, "one per joint, or a single number", Bound::any));
    };
    return EndConditions{value("velocity"), value("acceleration"), value("jerk")};
  }

  InterpolationSettings read_interpolation(const Field& map) const {
    expect_keys(map, kInterpolationKeys);
    InterpolationSettings settings;
    if (const std::optional<Field> kernel = member(map, "kernel")) {
      const std::optional<KernelType> parsed = parse_kernel(text(*kernel));
      if (!parsed) {
        fail(*kernel, "unknown kernel " + describe(kernel->node) + " (expected mq, ga, imq or iq)");
      }
      settings.kernel = *parsed;
    }
    if (const std::optional<Field> form = member(map, "form")) {
      const std::optional<Form> parsed = parse_form(text(*form));
      if (!parsed) {
        fail(*form, "unknown form " + describe(form->node) + " (expected paper or hermite)");
      }
      settings.form = *parsed;
    }
    if (const std::optional<Field> delta = member(map, "delta")) {
      settings.delta = number(*delta, Bound::positive);
      // Eq. (21) puts the third virtual centre at x_1 + 3*delta*h_1; past mid-interval
      // it would crowd the next knot instead of the boundary.
      if (!(3.0 * settings.delta < 0.5)) {
        fail(*delta, "must be below 1/6, got " + delta->node.Scalar());
      }
    }
    if (const std::optional<Field> max_condition = member(map, "max_condition")) {
      settings.max_condition = number(*max_condition, Bound::any);
      if (!(settings.max_condition > 1.0)) {
        fail(*max_condition, "must be > 1, got " + max_condition->node.Scalar());
      }
    }
    return settings;
  }

  // Exactly one mode: two would leave the planner to guess which one was meant.
  Objective read_objective(const Field& map) const {
    expect_keys(map, kObjectiveKeys);
    if (map.node.size() != 1) fail(map, "expected exactly one of " + join(kObjectiveKeys));
    Objective objective;
    if (const std::optional<Field> weights = member(map, "weights")) {
      expect_keys(*weights, kWeightKeys);
      objective.mode = Objective::Mode::weighted;
      objective.time_weight = number(require(*weights, "time"), Bound::non_negative);
      objective.jerk_weight = number(require(*weights, "jerk"), Bound::non_negative);
      if (objective.time_weight == 0.0 && objective.jerk_weight == 0.0) {
        fail(*weights, "time and jerk weights are both 0; nothing to minimise");
      }
    } else if (const std::optional<Field> total = member(map, "total_time")) {
      objective.mode = Objective::Mode::total_time;
      objective.total_time = number(*total, Bound::positive);
    } else if (const std::optional<Field> min_time = member(map, "min_time")) {
      if (!min_time->node.IsScalar() || min_time->node.Scalar() != "true") {
        fail(*min_time, "expected true, got " + describe(min_time->node));
      }
      objective.mode = Objective::Mode::min_time;
    }
    return objective;
  }

  ParameterBounds read_bounds(const Field& map) const {
    expect_keys(map, kBoundsKeys);
    ParameterBounds bounds;
    const auto range = [&](std::string_view key, std::pair<double, double>& out) {
      const std::optional<Field> field = member(map, key);
      if (!field) return;
      const std::vector<double> values = numbers(*field, 2, "minimum and maximum", Bound::positive);
      if (!(values[0] < values[1])) fail(*field, "minimum must be below maximum");
      out = {values[0], values[1]};
    };
    range("interval", bounds.interval);
    range("sigma", bounds.sigma);
    return bounds;
  }

  std::string_view source_;
};

}  // namespace

const std::optional<JointValues>& EndConditions::of_order(int k) const {
  switch (k) {
    case 1:
      return velocity;
    case 2:
      return acceleration;
    case 3:
      return jerk;
    default:
      break;
  }
  static const std::optional<JointValues> kFree;
  return kFree;
}

bool EndConditions::at_rest(int joint) const {
  for (int k = 1; k <= 3; ++k) {
    if (of_order(k) && (*of_order(k))[joint] != 0.0) return false;
  }
  return true;
}

Result<bool> validate(const Objective& objective) {
  const auto bad = [](const std::string& field, const std::string& what) -> Result<bool> {
    return Error{field + ": " + what, ErrorCode::bad_input};
  };
  switch (objective.mode) {
    case Objective::Mode::total_time:
      if (!(objective.total_time > 0.0) || !std::isfinite(objective.total_time)) {
        return bad("objective.total_time", "must be a positive finite number of seconds");
      }
      break;
    case Objective::Mode::weighted:
      if (!(objective.time_weight >= 0.0) || !(objective.jerk_weight >= 0.0) || !std::isfinite(objective.time_weight) ||
          !std::isfinite(objective.jerk_weight)) {
        return bad("objective.weights", "must be finite and >= 0");
      }
      if (objective.time_weight == 0.0 && objective.jerk_weight == 0.0) {
        return bad("objective.weights", "time and jerk weights are both 0; nothing to minimise");
      }
      break;
    case Objective::Mode::min_time: break;
  }
  return true;
}

Result<bool> validate(const Task& task) {
  const std::string where = task.source.empty() ? std::string("task") : escape::visible(task.source);
  const auto bad = [&where](const std::string& field, const std::string& what) -> Result<bool> {
    return Error{where + ": " + field + ": " + what, ErrorCode::bad_input};
  };
  const auto count = [](std::size_t n) { return std::to_string(n); };
  const std::size_t joints = task.joints.size();
  if (joints == 0) return bad("joints", "no joints");
  if (joints > kMaxTaskJoints) return bad("joints", count(joints) + "; at most " + count(kMaxTaskJoints));
  for (std::size_t j = 0; j < joints; ++j) {
    if (task.joints[j].empty()) return bad("joints[" + count(j) + "]", "empty name");
    for (std::size_t other = 0; other < j; ++other) {
      if (task.joints[other] == task.joints[j]) {
        return bad("joints[" + count(j) + "]", "duplicate joint name " + escape::for_message(task.joints[j]));
      }
    }
  }
  const auto knots = static_cast<std::size_t>(task.waypoints.rows());
  if (knots < 2) return bad("waypoints", "expected at least 2 rows (knots), got " + count(knots));
  if (knots > kMaxTaskWaypoints) return bad("waypoints", count(knots) + "; at most " + count(kMaxTaskWaypoints));
  if (static_cast<std::size_t>(task.waypoints.cols()) != joints) {
    return bad("waypoints", "rows of " + count(static_cast<std::size_t>(task.waypoints.cols())) + " values for " +
                                count(joints) + " joints");
  }
  if (!task.waypoints.allFinite()) return bad("waypoints", "not every value is a finite number");
  // As in a task file: intervals and σ > 0; a limit may be 0 (then the planner says
  // which joint cannot move: infeasible, not bad input).
  const auto list_of = [&](const std::string& field, const std::vector<double>& values, std::size_t expected,
                           bool zero_allowed) -> Result<bool> {
    if (values.size() != expected) {
      return bad(field, "expected " + count(expected) + " values, got " + count(values.size()));
    }
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (!(values[i] > 0.0 || (zero_allowed && values[i] == 0.0)) || !std::isfinite(values[i])) {
        return bad(field + "[" + count(i) + "]", zero_allowed ? "must be a finite number >= 0"
                                                              : "must be a positive finite number");
      }
    }
    return true;
  };
  if (!task.intervals.empty()) {
    if (Result<bool> ok = list_of("intervals", task.intervals, knots - 1, false); !ok) return ok;
  }
  if (!task.sigma.empty()) {
    if (Result<bool> ok = list_of("sigma", task.sigma, joints, false); !ok) return ok;
  }
  if (task.limits) {
    static constexpr const char* kNames[] = {"limits.velocity", "limits.acceleration", "limits.jerk"};
    for (int k = 1; k <= 3; ++k) {
      if (Result<bool> ok = list_of(kNames[k - 1], task.limits->of_order(k), joints, true); !ok) return ok;
    }
  }
  // One value for every joint, or one per joint; each finite and, with limits, within its
  // joint's limit: a motion cannot start or end faster than the joint may move.
  for (const auto& [end, name] : {std::pair{&task.boundary.start, "boundary.start"}, {&task.boundary.end, "boundary.end"}}) {
    static constexpr const char* kKeys[] = {"velocity", "acceleration", "jerk"};
    for (int k = 1; k <= 3; ++k) {
      const std::optional<JointValues>& given = end->of_order(k);
      if (!given) continue;
      const std::string field = std::string(name) + "." + kKeys[k - 1];
      const std::vector<double>& values = given->values();
      if (values.size() != 1 && values.size() != joints) {
        return bad(field, "expected " + count(joints) + " values (one per joint, or a single number), got " +
                              count(values.size()));
      }
      for (std::size_t j = 0; j < joints; ++j) {
        const std::string at = given->is_single() ? field : field + "[" + count(j) + "]";
        const double value = (*given)[j];
        if (!std::isfinite(value)) return bad(at, "not a finite number");
        const double limit = task.limits ? task.limits->of_order(k)[j] : HUGE_VAL;
        if (std::abs(value) > limit) {
          const auto [shown, shown_limit] = apart(std::abs(value), limit);
          return bad(at, (value < 0.0 ? "-" : "") + shown + " is beyond joint " + escape::visible(task.joints[j]) +
                             "'s " + kKeys[k - 1] + " limit " + shown_limit);
        }
      }
    }
  }
  const InterpolationSettings& interpolation = task.interpolation;
  if (!(interpolation.delta > 0.0) || !(3.0 * interpolation.delta < 0.5)) {
    return bad("interpolation.delta", "must be in (0, 1/6)");
  }
  if (!(interpolation.max_condition > 1.0)) return bad("interpolation.max_condition", "must be > 1");
  if (Result<bool> ok = validate(task.objective); !ok) return Error{where + ": " + ok.error().message};
  for (const auto& [range, name] :
       {std::pair{&task.bounds.interval, "bounds.interval"}, {&task.bounds.sigma, "bounds.sigma"}}) {
    if (!(range->first >= 0.0) || !(range->first < range->second)) {
      return bad(name, "minimum must be >= 0 and below maximum");
    }
  }
  return true;
}

Result<Task> parse_task(std::string_view yaml_text, std::string_view source_name) {
  try {
    const YAML::Node root = YAML::Load(std::string(yaml_text));
    Task task = TaskReader(source_name).read(root);
    // The reader's checks name the line; this one holds what every Task must, however made.
    if (Result<bool> valid = validate(task); !valid) return valid.error();
    return task;
  } catch (const Failure& failure) {
    return Error{failure.message};
  } catch (const YAML::ParserException& error) {
    return Error{one_line(located(source_name, error.mark) + ": invalid YAML: " + error.msg)};
  } catch (const YAML::Exception& error) {
    // Not expected once the document has parsed, but the API promises not to throw.
    return Error{one_line(located(source_name, error.mark) + ": " + error.msg)};
  }
}

Result<Task> load_task(const std::filesystem::path& path) {
  Result<std::string> text = read_input_file(path);
  if (!text) return text.error();
  return parse_task(*text, path.string());
}

std::string_view to_string(Units units) {
  switch (units) {
    case Units::deg:
      return "deg";
    case Units::rad:
      return "rad";
  }
  return "?";
}

std::string_view to_string(Form form) {
  switch (form) {
    case Form::paper:
      return "paper";
    case Form::hermite:
      return "hermite";
  }
  return "?";
}

std::string_view to_string(KernelType kernel) {
  for (const KernelName& name : kKernelNames) {
    if (name.type == kernel) return name.short_name;
  }
  return "?";
}

std::optional<Form> parse_form(std::string_view text) {
  if (text == "paper") return Form::paper;
  if (text == "hermite") return Form::hermite;
  return std::nullopt;
}

std::optional<KernelType> parse_kernel(std::string_view text) {
  for (const KernelName& name : kKernelNames) {
    if (text == name.short_name || text == name.long_name) return name.type;
  }
  return std::nullopt;
}

}  // namespace mqrbf::planner
