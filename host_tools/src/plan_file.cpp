#include "mqrbf/planner/plan_file.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/text_format.hpp"

namespace mqrbf::planner {

using json = nlohmann::ordered_json;

namespace {

json metrics_object(const Metrics& metrics, const Trajectory& trajectory) {
  json joints = json::array();
  for (const JointMetrics& m : metrics.joints) {
    joints.push_back({{"name", m.name},
                      {"sigma", m.sigma},
                      {"q_max", m.position.value},
                      {"v_max", m.velocity.value},
                      {"a_max", m.acceleration.value},
                      {"j_max", m.jerk.value},
                      {"v_mean", m.velocity_mean},
                      {"a_mean", m.acceleration_mean},
                      {"j_mean", m.jerk_mean},
                      {"j_rms", m.jerk_rms},
                      {"cond", m.condition}});
  }
  return {{"units", to_string(trajectory.units)},
          {"kernel", to_string(trajectory.kernel)},
          {"form", to_string(trajectory.form)},
          {"T", metrics.duration},
          {"JM", metrics.jerk_index},
          {"joints", std::move(joints)}};
}

// The first problem found ends parsing; thrown inside this file only.
struct Invalid {
  std::string path;
  std::string what;
};

const json& member(const json& object, const std::string& key, const std::string& path) {
  if (!object.is_object()) throw Invalid{path, "expected an object"};
  const auto it = object.find(key);
  if (it == object.end()) throw Invalid{path.empty() ? key : path + "." + key, "missing (required)"};
  return *it;
}

std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

constexpr const char* kEndKeys[3] = {"velocity", "acceleration", "jerk"};

double number(const json& value, const std::string& path, double largest = kMaxPlanMagnitude) {
  if (!value.is_number()) throw Invalid{path, "expected a number"};
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw Invalid{path, "must be finite"};
  if (!(std::abs(x) <= largest)) {
    throw Invalid{path, significant(x, 6) + " is beyond " + significant(largest, 6) + ", the limit of a plan"};
  }
  return x;
}

// Knots, centres and σ: seconds, within kMaxPlanTime.
double seconds(const json& value, const std::string& path) { return number(value, path, kMaxPlanTime); }

// Counts are checked before the lists they size are read.
void check_count(std::size_t count, std::size_t limit, const std::string& path, const char* noun) {
  if (count > limit) {
    throw Invalid{path, std::to_string(count) + " " + noun + "; at most " + std::to_string(limit) + " are supported"};
  }
}

// The solver's report is informative; a count that is not a small whole number is
// shown as 0 rather than converted (a double beyond int's range would be undefined).
int count_or_zero(const json& solver, const char* key) {
  const auto it = solver.find(key);
  if (it == solver.end() || !it->is_number_integer()) return 0;
  const auto value = it->get<std::int64_t>();
  return value >= 0 && value <= std::numeric_limits<int>::max() ? static_cast<int>(value) : 0;
}

double finite_or_zero(const json& solver, const char* key) {
  const auto it = solver.find(key);
  if (it == solver.end() || !it->is_number()) return 0.0;
  const double value = it->get<double>();
  return std::isfinite(value) ? value : 0.0;
}

std::string string_or(const json& solver, const char* key, const char* otherwise) {
  const auto it = solver.find(key);
  return it != solver.end() && it->is_string() ? it->get<std::string>() : std::string(otherwise);
}

std::string text(const json& value, const std::string& path) {
  if (!value.is_string()) throw Invalid{path, "expected a string"};
  return value.get<std::string>();
}

const json& array(const json& value, const std::string& path) {
  if (!value.is_array()) throw Invalid{path, "expected an array"};
  return value;
}

std::vector<double> positive_list(const json& value, const std::string& path, std::size_t expected) {
  const json& list = array(value, path);
  if (list.size() != expected) {
    throw Invalid{path, "expected " + std::to_string(expected) + " values, got " + std::to_string(list.size())};
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string item = path + "[" + std::to_string(i) + "]";
    const double x = number(list[i], item);
    if (!(x > 0.0)) throw Invalid{item, "must be positive"};
    out.push_back(x);
  }
  return out;
}

// A single value for every joint is written as a number, as plans always were; one
// per joint as a list.
json end_object(const EndConditions& end) {
  json object = json::object();
  for (int k = 1; k <= 3; ++k) {
    const std::optional<JointValues>& value = end.of_order(k);
    object[kEndKeys[k - 1]] = !value ? json(nullptr) : value->is_single() ? json(value->values()[0]) : json(value->values());
  }
  return object;
}

EndConditions parse_end(const json& object, const std::string& path, std::size_t joints) {
  if (!object.is_object()) throw Invalid{path, "expected an object"};
  for (const auto& [key, value] : object.items()) {
    if (key != "velocity" && key != "acceleration" && key != "jerk") {
      throw Invalid{join(path, key), "unknown key (expected velocity, acceleration, jerk)"};
    }
  }
  EndConditions end{std::nullopt, std::nullopt, std::nullopt};
  std::optional<JointValues>* slots[3] = {&end.velocity, &end.acceleration, &end.jerk};
  for (int k = 0; k < 3; ++k) {
    const auto it = object.find(kEndKeys[k]);
    if (it == object.end() || it->is_null()) continue;
    const std::string key_path = join(path, kEndKeys[k]);
    if (!it->is_array()) {
      *slots[k] = JointValues(number(*it, key_path));
      continue;
    }
    if (it->size() != joints) {
      throw Invalid{key_path, "expected " + std::to_string(joints) + " values (one per joint), got " +
                                  std::to_string(it->size())};
    }
    std::vector<double> values;
    for (std::size_t j = 0; j < joints; ++j) values.push_back(number((*it)[j], key_path + "[" + std::to_string(j) + "]"));
    *slots[k] = JointValues(std::move(values));
  }
  return end;
}

Plan parse_document(const json& root) {
  Plan plan;
  plan.name = root.contains("name") ? text(root["name"], "name") : std::string();
  Trajectory& trajectory = plan.trajectory;

  const std::string kernel = text(member(root, "kernel", ""), "kernel");
  const auto kernel_type = parse_kernel(kernel);
  if (!kernel_type) throw Invalid{"kernel", "unknown kernel '" + kernel + "' (expected mq, ga, imq or iq)"};
  trajectory.kernel = *kernel_type;
  const std::string form = text(member(root, "form", ""), "form");
  const auto form_type = parse_form(form);
  if (!form_type) throw Invalid{"form", "unknown form '" + form + "' (expected paper or hermite)"};
  trajectory.form = *form_type;
  const std::string units = text(member(root, "units", ""), "units");
  if (units != "deg" && units != "rad") throw Invalid{"units", "expected deg or rad, got '" + units + "'"};
  trajectory.units = units == "deg" ? Units::deg : Units::rad;

  const json& knots = array(member(root, "knots", ""), "knots");
  if (knots.size() < 2) throw Invalid{"knots", "at least two knots are needed"};
  check_count(knots.size(), kMaxPlanKnots, "knots", "knots");
  for (std::size_t i = 0; i < knots.size(); ++i) {
    const std::string path = "knots[" + std::to_string(i) + "]";
    const double t = seconds(knots[i], path);
    if (i == 0 && t != 0.0) throw Invalid{path, "the first knot must be at t = 0"};
    if (i > 0 && !(t > trajectory.knots.back())) throw Invalid{path, "knots must increase"};
    trajectory.knots.push_back(t);
  }
  const double duration = seconds(member(root, "T", ""), "T");
  if (std::abs(duration - trajectory.knots.back()) > 1e-9 * std::max(1.0, duration)) {
    throw Invalid{"T", "does not equal the last knot"};
  }

  const json& joints = array(member(root, "joints", ""), "joints");
  if (joints.empty()) throw Invalid{"joints", "at least one joint is needed"};
  check_count(joints.size(), kMaxPlanJoints, "joints", "joints");
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const std::string path = "joints[" + std::to_string(j) + "]";
    JointTrajectory joint;
    joint.name = text(member(joints[j], "name", path), join(path, "name"));
    for (const JointTrajectory& earlier : trajectory.joints) {
      // Limits, tasks and reports match joints by name.
      if (earlier.name == joint.name) throw Invalid{join(path, "name"), "duplicate joint name " + escape::for_message(joint.name)};
    }
    joint.sigma = seconds(member(joints[j], "sigma", path), join(path, "sigma"));
    if (!(joint.sigma >= kMinPlanSigma)) {
      throw Invalid{join(path, "sigma"), "must be at least " + significant(kMinPlanSigma, 3) + " s"};
    }
    const std::string basis_path = join(path, "basis");
    const json& basis = array(member(joints[j], "basis", path), basis_path);
    if (basis.empty()) throw Invalid{basis_path, "at least one basis term is needed"};
    check_count(basis.size(), kMaxPlanTermsPerJoint, basis_path, "basis terms");
    for (std::size_t b = 0; b < basis.size(); ++b) {
      const std::string term_path = basis_path + "[" + std::to_string(b) + "]";
      const double order = number(member(basis[b], "order", term_path), join(term_path, "order"));
      if (order != std::floor(order) || order < 0 || order > kMaxBasisOrder) {
        throw Invalid{join(term_path, "order"), "must be an integer 0 … " + std::to_string(kMaxBasisOrder)};
      }
      joint.basis.push_back({seconds(member(basis[b], "center", term_path), join(term_path, "center")),
                             number(member(basis[b], "weight", term_path), join(term_path, "weight")),
                             static_cast<std::uint8_t>(order)});
    }
    trajectory.joints.push_back(std::move(joint));
  }
  if (root.contains("metrics") && root["metrics"].is_object() && root["metrics"].contains("joints")) {
    // The condition estimate cannot be recomputed from the basis alone; keep it.
    const json& reported = root["metrics"]["joints"];
    for (std::size_t j = 0; j < trajectory.joints.size() && reported.is_array() && j < reported.size(); ++j) {
      if (reported[j].is_object() && reported[j].contains("cond") && reported[j]["cond"].is_number()) {
        const double condition = reported[j]["cond"].get<double>();
        if (std::isfinite(condition) && condition >= 0.0) trajectory.joints[j].condition = condition;
      }
    }
  }

  const std::size_t n = trajectory.joints.size();
  if (root.contains("limits")) {
    const json& limits = root["limits"];
    plan.limits = Limits{positive_list(member(limits, "velocity", "limits"), "limits.velocity", n),
                         positive_list(member(limits, "acceleration", "limits"), "limits.acceleration", n),
                         positive_list(member(limits, "jerk", "limits"), "limits.jerk", n)};
  }
  if (root.contains("waypoints")) {
    const json& rows = array(root["waypoints"], "waypoints");
    check_count(rows.size(), kMaxPlanKnots, "waypoints", "rows");
    if (rows.size() != trajectory.knots.size()) {
      throw Invalid{"waypoints", "expected one row per knot (" + std::to_string(trajectory.knots.size()) + "), got " +
                                     std::to_string(rows.size())};
    }
    Eigen::MatrixXd waypoints(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const std::string row_path = "waypoints[" + std::to_string(i) + "]";
      const json& row = array(rows[i], row_path);
      if (row.size() != n) {
        throw Invalid{row_path, "expected " + std::to_string(n) + " values (one per joint), got " +
                                    std::to_string(row.size())};
      }
      for (std::size_t j = 0; j < n; ++j) {
        waypoints(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
            number(row[j], row_path + "[" + std::to_string(j) + "]");
      }
    }
    plan.waypoints = std::move(waypoints);
  }
  if (root.contains("boundary")) {
    const json& boundary = root["boundary"];
    plan.boundary = Boundary{parse_end(member(boundary, "start", "boundary"), "boundary.start", n),
                             parse_end(member(boundary, "end", "boundary"), "boundary.end", n)};
  }
  if (root.contains("solver") && root["solver"].is_object()) {
    const json& solver = root["solver"];
    plan.solver.method = string_or(solver, "method", "unknown");
    plan.solver.status = string_or(solver, "status", "");
    plan.solver.iterations = count_or_zero(solver, "iterations");
    plan.solver.evaluations = count_or_zero(solver, "evaluations");
    plan.solver.objective = finite_or_zero(solver, "objective");
    plan.solver.seconds = finite_or_zero(solver, "seconds");
  }
  plan.metrics = analyze(trajectory);
  return plan;
}

// Checked while the document is parsed, before it is built: nesting depth (the DOM and
// everything that walks it recurse) and duplicate keys, which JSON leaves to the reader
// and nlohmann would resolve silently, the last one winning (a second "limits" object
// could hide the first).
class DocumentShape {
 public:
  bool check(int depth, json::parse_event_t event, const json& parsed) {
    using Event = json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        count_element();
        if (depth >= kMaxJsonDepth) {
          throw Invalid{path(), "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels, the limit of a plan"};
        }
        open_.push_back({event == Event::object_start, {}, {}, 0});
        break;
      case Event::key: {
        Level& level = open_.back();
        level.key = parsed.get<std::string>();
        if (!level.keys.insert(level.key).second) throw Invalid{path(), "duplicate key"};
        break;
      }
      case Event::object_end:
      case Event::array_end:
        open_.pop_back();
        break;
      case Event::value:
        count_element();
        break;
    }
    return true;
  }

 private:
  struct Level {
    bool object = false;
    std::set<std::string> keys;  // a set: an object of 10⁵ keys must not cost 10¹⁰ compares
    std::string key;             // the member being read
    std::size_t elements = 0;    // array elements seen
  };

  // An array's element begins: count it, for the path of what is inside.
  void count_element() {
    if (!open_.empty() && !open_.back().object) ++open_.back().elements;
  }

  std::string path() const {
    std::string out;
    for (const Level& level : open_) {
      if (level.object) {
        if (!out.empty()) out += '.';
        out += escape::visible(level.key);
      } else {
        out += "[" + std::to_string(level.elements == 0 ? 0 : level.elements - 1) + "]";
      }
    }
    return out;
  }

  std::vector<Level> open_;
};

}  // namespace

Plan make_plan(const Task& task, Trajectory trajectory, SolverReport solver) {
  Plan plan;
  plan.name = task.name;
  plan.limits = task.limits;
  plan.waypoints = task.waypoints;
  plan.boundary = task.boundary;
  plan.metrics = analyze(trajectory);
  plan.trajectory = std::move(trajectory);
  plan.solver = std::move(solver);
  return plan;
}

std::string metrics_to_json(const Metrics& metrics, const Trajectory& trajectory, int indent) {
  // A name from a task built in code may hold any bytes; JSON holds Unicode only, so a
  // byte that is not UTF-8 is written as U+FFFD (task files refuse such names).
  return metrics_object(metrics, trajectory).dump(indent, ' ', false, json::error_handler_t::replace);
}

std::string plan_to_json(const Plan& plan) {
  const Trajectory& trajectory = plan.trajectory;
  json joints = json::array();
  for (const JointTrajectory& joint : trajectory.joints) {
    json basis = json::array();
    for (const BasisTerm<double>& term : joint.basis) {
      basis.push_back({{"center", term.center}, {"order", term.order}, {"weight", term.weight}});
    }
    joints.push_back({{"name", joint.name}, {"sigma", joint.sigma}, {"basis", std::move(basis)}});
  }
  json root = {{"name", plan.name},
               {"form", to_string(trajectory.form)},
               {"kernel", to_string(trajectory.kernel)},
               {"units", to_string(trajectory.units)},
               {"T", trajectory.duration()},
               {"knots", trajectory.knots},
               {"joints", std::move(joints)},
               {"metrics", metrics_object(plan.metrics, trajectory)},
               {"solver",
                {{"method", plan.solver.method},
                 {"status", plan.solver.status},
                 {"iterations", plan.solver.iterations},
                 {"evaluations", plan.solver.evaluations},
                 {"objective", plan.solver.objective},
                 {"seconds", plan.solver.seconds}}}};
  if (plan.waypoints) {
    json rows = json::array();
    for (Eigen::Index i = 0; i < plan.waypoints->rows(); ++i) {
      json row = json::array();
      for (Eigen::Index j = 0; j < plan.waypoints->cols(); ++j) row.push_back((*plan.waypoints)(i, j));
      rows.push_back(std::move(row));
    }
    root["waypoints"] = std::move(rows);
  }
  if (plan.boundary) {
    root["boundary"] = {{"start", end_object(plan.boundary->start)}, {"end", end_object(plan.boundary->end)}};
  }
  if (plan.limits) {
    root["limits"] = {{"velocity", plan.limits->velocity},
                      {"acceleration", plan.limits->acceleration},
                      {"jerk", plan.limits->jerk}};
  }
  return root.dump(2, ' ', false, json::error_handler_t::replace) + "\n";  // as in metrics_to_json
}

Result<Plan> parse_plan(std::string_view json_text, std::string_view source_name) {
  const std::string source = path_for_message(std::string(source_name));
  json root;
  try {
    DocumentShape shape;
    root = json::parse(json_text, [&shape](int depth, json::parse_event_t event, json& parsed) {
      return shape.check(depth, event, parsed);
    });
  } catch (const Invalid& invalid) {
    return Error{source + ": " + (invalid.path.empty() ? "" : invalid.path + ": ") + invalid.what};
  } catch (const json::exception& error) {
    // parse_error, and out_of_range for a number that overflows a double (1e999).
    return Error{source + ": invalid JSON: " + error.what()};
  }
  if (!root.is_object()) {
    return Error{source + ": expected a JSON object at the top level"};
  }
  try {
    return parse_document(root);
  } catch (const Invalid& invalid) {
    return Error{source + ": " + invalid.path + ": " + invalid.what};
  } catch (const json::exception& error) {
    return Error{source + ": " + error.what()};
  }
}

Result<Plan> load_plan(const std::filesystem::path& path) {
  Result<std::string> text = read_input_file(path);
  if (!text) return text.error();
  return parse_plan(*text, path.string());
}

}  // namespace mqrbf::planner
