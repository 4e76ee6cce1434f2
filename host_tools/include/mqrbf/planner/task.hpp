#pragma once
// A planning task as read from a task file (YAML). The schema is documented in
// docs/task-format.md and is a contract: fields may be added, never renamed.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mqrbf/kernel.hpp"
#include "mqrbf/planner/result.hpp"

namespace mqrbf::planner {

enum class Units { deg, rad };
enum class Form { paper, hermite };

// One value per joint, or a single value that holds for every joint: what a scalar in a
// task file means, and what `EndConditions{0.0, 0.0, 0.0}` says in code without knowing
// the number of joints. validate(Task) accepts 1 or joint_count() values.
class JointValues {
 public:
  JointValues(double every_joint) : values_{every_joint} {}  // NOLINT: implicit, a scalar is all joints
  JointValues(std::vector<double> per_joint) : values_(std::move(per_joint)) {}
  JointValues(std::initializer_list<double> per_joint) : values_(per_joint) {}

  template <std::integral Index>
  double operator[](Index joint) const {
    return values_.size() == 1 ? values_[0] : values_[static_cast<std::size_t>(joint)];
  }
  // What was given: one value, or one per joint.
  const std::vector<double>& values() const { return values_; }
  bool is_single() const { return values_.size() == 1; }
  JointValues& operator*=(double factor) {
    for (double& x : values_) x *= factor;
    return *this;
  }
  // The same value at every joint: a single 0 equals six 0s, and `v == 0.0` says that
  // every joint's value is 0.
  friend bool operator==(const JointValues& a, const JointValues& b) {
    if (a.values_.empty() || b.values_.empty()) return a.values_.empty() && b.values_.empty();
    if (a.values_.size() != b.values_.size() && !a.is_single() && !b.is_single()) return false;
    const std::size_t joints = std::max(a.values_.size(), b.values_.size());
    for (std::size_t j = 0; j < joints; ++j) {
      if (a[j] != b[j]) return false;
    }
    return true;
  }

 private:
  std::vector<double> values_;
};

// Prescribed derivatives at one end of the motion, per joint; an empty optional leaves
// that derivative free at every joint. (Free or prescribed is one choice for all joints:
// they share the rows of one interpolation system, only its right-hand side differs.)
struct EndConditions {
  std::optional<JointValues> velocity;
  std::optional<JointValues> acceleration;
  std::optional<JointValues> jerk;

  // Derivative order k (1 = velocity, 2 = acceleration, 3 = jerk).
  const std::optional<JointValues>& of_order(int k) const;
  // Every prescribed value of this joint is 0 (a free one does not count).
  bool at_rest(int joint) const;
};

struct Boundary {
  // The paper's default: null velocity, acceleration and jerk at both ends.
  EndConditions start{0.0, 0.0, 0.0};
  EndConditions end{0.0, 0.0, 0.0};

  // The joint is at rest (or free) at both ends: stretching a plan in time by s then
  // scales its k-th derivative by exactly 1/s^k.
  bool at_rest(int joint) const { return start.at_rest(joint) && end.at_rest(joint); }
};

struct Limits {
  std::vector<double> velocity;      // one per joint, > 0
  std::vector<double> acceleration;  // one per joint, > 0
  std::vector<double> jerk;          // one per joint, > 0

  // Derivative order k (1 = velocity, 2 = acceleration, 3 = jerk).
  const std::vector<double>& of_order(int k) const { return k == 1 ? velocity : k == 2 ? acceleration : jerk; }
};

struct InterpolationSettings {
  KernelType kernel = KernelType::multiquadric;
  Form form = Form::hermite;
  double delta = 0.02;          // paper form: virtual centres at x_1 + kδh_1 (Eq. 21)
  double max_condition = 1e10;  // refuse systems whose condition estimate exceeds this
};

// What the planner minimises (Eq. 1): K_T·T + K_J·JM, or JM at a fixed T, or T alone.
//   Objective::min_time()          the shortest T within the limits
//   Objective::fixed_time(9.0971)  the least JM at T = 9.0971 s
//   Objective::weighted(1.0, 0.01) K_T·T + K_J·JM
struct Objective {
  enum class Mode { weighted, total_time, min_time };
  Mode mode = Mode::min_time;
  double time_weight = 1.0;  // K_T
  double jerk_weight = 0.0;  // K_J
  double total_time = 0.0;   // total_time mode

  static Objective min_time() { return {}; }
  static Objective fixed_time(double seconds) { return {Mode::total_time, 0.0, 1.0, seconds}; }
  static Objective weighted(double time_weight, double jerk_weight) {
    return {Mode::weighted, time_weight, jerk_weight, 0.0};
  }
};

// Box bounds on the optimisation variables, in seconds, when the task gives them. By
// default there are none: the optimiser's own bounds are relative to the motion's time
// scale (RelativeBounds, optimize.hpp), so that a task means the same in any unit.
struct ParameterBounds {
  std::pair<double, double> interval{0.0, HUGE_VAL};
  std::pair<double, double> sigma{0.0, HUGE_VAL};
};

struct Task {
  std::string source;  // file the task came from, for messages
  std::string name;
  Units units = Units::deg;
  std::vector<std::string> joints;
  std::optional<Limits> limits;
  Eigen::MatrixXd waypoints;     // one row per knot, one column per joint
  std::vector<double> intervals;  // h_1 … h_{m−1}; empty when the file gives none
  std::vector<double> sigma;      // one per joint (a single value in the file is repeated)
  Boundary boundary;
  InterpolationSettings interpolation;
  Objective objective;  // default: minimum time
  ParameterBounds bounds;

  int joint_count() const { return static_cast<int>(joints.size()); }
  int knot_count() const { return static_cast<int>(waypoints.rows()); }
  // Every joint at rest (or free) at both ends: stretching a plan in time by s then
  // scales its k-th derivative by exactly 1/s^k, so T by s and JM by 1/s^3.
  bool stretches_exactly() const {
    for (int j = 0; j < joint_count(); ++j) {
      if (!boundary.at_rest(j)) return false;
    }
    return true;
  }
};

// Hard limits of a task file, checked before anything proportional to them is built.
// Far beyond the firmware (8 joints, 24 knots: blob.hpp) and any robot task, so that
// planning stays a matter of seconds; a file beyond them is refused naming the limit.
inline constexpr std::size_t kMaxTaskJoints = 64;
inline constexpr std::size_t kMaxTaskWaypoints = 256;

// Checks a task however it was made (a task file, or code): shapes agree (a waypoint
// column, a limit, a σ per joint; an interval per segment), every number is finite and
// in its range, the hard limits above hold. An Error (ErrorCode::bad_input) names the
// field ("limits.jerk: expected 6 values, got 5"). load_task's tasks always pass;
// interpolate(Task) and optimize call it before reading anything.
Result<bool> validate(const Task& task);
// The objective alone ("objective.total_time: must be a positive finite number of seconds").
Result<bool> validate(const Objective& objective);

// Reads and validates a task file. Every failure is one line naming the file, the key
// (and line, where known) and what is wrong.
Result<Task> load_task(const std::filesystem::path& path);
// The same from text; source_name stands for the file in messages.
Result<Task> parse_task(std::string_view yaml_text, std::string_view source_name);

std::string_view to_string(Units units);
std::string_view to_string(Form form);
std::string_view to_string(KernelType kernel);  // "mq", "ga", "imq", "iq"
std::optional<Form> parse_form(std::string_view text);
std::optional<KernelType> parse_kernel(std::string_view text);

}  // namespace mqrbf::planner
