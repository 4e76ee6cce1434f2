// Task files: the shipped examples, the schema's defaults, and one line per kind of bad input.

#include "mqrbf/planner/task.hpp"

#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/trajectory.hpp"

#include <filesystem>
#include <fstream>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace mqrbf::planner {
namespace {

std::string example(std::string_view file) {
  return std::string(MQRBF_SOURCE_DIR) + "/examples/" + std::string(file);
}

Task parse_ok(std::string_view yaml, std::string_view source = "t.yaml") {
  Result<Task> task = parse_task(yaml, source);
  EXPECT_TRUE(task.ok()) << task.error().message;
  return task.ok() ? std::move(task).value() : Task{};
}

// Two joints, two knots: the smallest valid task. Line numbers below count from here.
constexpr std::string_view kMinimal =
    "units: deg\n"      // 1
    "joints: [a, b]\n"  // 2
    "waypoints:\n"      // 3
    "  - [0, 1]\n"      // 4
    "  - [2, 3]\n";     // 5

std::string minimal_with(std::string_view extra) {
  return std::string(kMinimal) + std::string(extra);
}

void expect_all_zero(const EndConditions& end) {
  for (int k = 1; k <= 3; ++k) {
    ASSERT_TRUE(end.of_order(k).has_value()) << "order " << k;
    EXPECT_EQ(*end.of_order(k), 0.0) << "order " << k;
  }
}

const std::vector<double> kPumaVelocity{100, 95, 100, 150, 130, 110};
const std::vector<double> kPumaAcceleration{60, 60, 75, 70, 90, 80};
const std::vector<double> kPumaJerk{60, 66, 85, 70, 75, 70};
const std::vector<double> kPumaIntervals{3.4197, 2.3798, 3.2976};
const std::vector<double> kPumaSigma{1.5312, 1.6210, 1.5216, 1.8624, 1.6740, 1.5347};

TEST(TaskExamples, Puma560MatchesTables4And5AndTheSqpOptimum) {
  const std::string path = example("puma560.yaml");
  const Result<Task> task = load_task(path);
  ASSERT_TRUE(task.ok()) << task.error().message;
  EXPECT_EQ(task->source, path);
  EXPECT_EQ(task->name, "PUMA 560, Tables 4 and 5");
  EXPECT_EQ(task->units, Units::deg);
  EXPECT_EQ(task->joints, (std::vector<std::string>{"q1", "q2", "q3", "q4", "q5", "q6"}));
  Eigen::MatrixXd knots(4, 6);
  knots << -10, 20, 15, 150, 30, 120,  //
      60, 50, 100, 100, 110, 60,       //
      20, 120, -10, 40, 90, 100,       //
      55, 35, 30, 10, 70, 25;
  EXPECT_EQ(task->waypoints, knots);
  ASSERT_TRUE(task->limits.has_value());
  EXPECT_EQ(task->limits->velocity, kPumaVelocity);
  EXPECT_EQ(task->limits->acceleration, kPumaAcceleration);
  EXPECT_EQ(task->limits->jerk, kPumaJerk);
  EXPECT_EQ(task->intervals, kPumaIntervals);
  EXPECT_EQ(task->sigma, kPumaSigma);
  expect_all_zero(task->boundary.start);
  expect_all_zero(task->boundary.end);
  EXPECT_EQ(task->interpolation.kernel, KernelType::multiquadric);
  EXPECT_EQ(task->interpolation.form, Form::hermite);
  EXPECT_EQ(task->interpolation.delta, 0.02);
}

TEST(TaskExamples, SingleLinkIsSection5) {
  const Result<Task> task = load_task(example("single_link.yaml"));
  ASSERT_TRUE(task.ok()) << task.error().message;
  EXPECT_EQ(task->joint_count(), 1);
  ASSERT_EQ(task->knot_count(), 5);
  EXPECT_EQ(task->waypoints, (Eigen::MatrixXd(5, 1) << 120, 60, 80, 120, 0).finished());
  EXPECT_EQ(task->intervals, (std::vector<double>{2, 2, 2, 2}));
  EXPECT_EQ(task->sigma, (std::vector<double>{1.0}));
  EXPECT_FALSE(task->limits.has_value());
  expect_all_zero(task->boundary.start);
  expect_all_zero(task->boundary.end);
  EXPECT_EQ(task->interpolation.kernel, KernelType::multiquadric);
  EXPECT_EQ(task->interpolation.form, Form::paper);
}

TEST(TaskExamples, Ur5eIsThePumaTaskWithJoints2To4Inverted) {
  const Result<Task> ur5e = load_task(example("ur5e.yaml"));
  const Result<Task> puma = load_task(example("puma560.yaml"));
  ASSERT_TRUE(ur5e.ok()) << ur5e.error().message;
  ASSERT_TRUE(puma.ok()) << puma.error().message;
  EXPECT_EQ(ur5e->joints, (std::vector<std::string>{"shoulder_pan", "shoulder_lift", "elbow",
                                                    "wrist_1", "wrist_2", "wrist_3"}));
  Eigen::MatrixXd expected = puma->waypoints;
  expected.middleCols(1, 3) *= -1.0;
  EXPECT_EQ(ur5e->waypoints, expected);
  // Section 7 lists the modified knots of joint 2 explicitly.
  EXPECT_EQ(ur5e->waypoints.col(1), (Eigen::VectorXd(4) << -20, -50, -120, -35).finished());
  ASSERT_TRUE(ur5e->limits.has_value());
  EXPECT_EQ(ur5e->limits->velocity, kPumaVelocity);
  EXPECT_EQ(ur5e->limits->jerk, kPumaJerk);
  EXPECT_EQ(ur5e->intervals, kPumaIntervals);
  EXPECT_EQ(ur5e->sigma, kPumaSigma);
}

TEST(TaskExamples, MovingStartIsThePumaTaskFromEachJointsOwnState) {
  const Result<Task> moving = load_task(example("puma560_moving_start.yaml"));
  const Result<Task> puma = load_task(example("puma560.yaml"));
  ASSERT_TRUE(moving.ok()) << moving.error().message;
  ASSERT_TRUE(puma.ok()) << puma.error().message;
  EXPECT_EQ(moving->waypoints, puma->waypoints);
  EXPECT_EQ(moving->limits->jerk, kPumaJerk);
  EXPECT_EQ(moving->boundary.start.velocity->values(), (std::vector<double>{20, -15, 10, 0, -25, 5}));
  EXPECT_EQ(moving->boundary.start.acceleration->values(), (std::vector<double>{10, -8, 0, 15, -5, 3}));
  EXPECT_EQ(moving->boundary.start.jerk, 0.0);
  expect_all_zero(moving->boundary.end);
  EXPECT_EQ(moving->objective.mode, Objective::Mode::min_time);
}

TEST(Task, OptionalKeysTakeTheirDefaults) {
  const Task task = parse_ok(kMinimal, "some/dir/minimal.yaml");
  EXPECT_EQ(task.source, "some/dir/minimal.yaml");
  EXPECT_EQ(task.name, "minimal");
  EXPECT_FALSE(task.limits.has_value());
  EXPECT_TRUE(task.intervals.empty());
  EXPECT_EQ(task.sigma, (std::vector<double>{1.0, 1.0}));
  expect_all_zero(task.boundary.start);
  expect_all_zero(task.boundary.end);
  const InterpolationSettings defaults;
  EXPECT_EQ(task.interpolation.kernel, defaults.kernel);
  EXPECT_EQ(task.interpolation.form, defaults.form);
  EXPECT_EQ(task.interpolation.delta, defaults.delta);
  EXPECT_EQ(task.interpolation.max_condition, defaults.max_condition);
}

TEST(Task, ScalarSigmaIsRepeatedPerJoint) {
  EXPECT_EQ(parse_ok(minimal_with("sigma: 1.25\n")).sigma, (std::vector<double>{1.25, 1.25}));
}

TEST(Task, BoundaryListsExactlyTheConstrainedDerivatives) {
  // The paper's other case: null velocity and acceleration, free jerk.
  const Task task =
      parse_ok(minimal_with("boundary:\n"
                            "  start: {velocity: 0, acceleration: 0}\n"
                            "  end: {velocity: 0, acceleration: 0, jerk: ~}\n"));
  for (const EndConditions* end : {&task.boundary.start, &task.boundary.end}) {
    EXPECT_EQ(end->velocity, 0.0);
    EXPECT_EQ(end->acceleration, 0.0);
    EXPECT_FALSE(end->jerk.has_value());
  }
}

TEST(Task, BoundaryValuesAreKeptAndAnOmittedEndKeepsTheDefault) {
  const Task task = parse_ok(minimal_with("boundary:\n  start: {velocity: -12.5}\n"));
  EXPECT_EQ(task.boundary.start.velocity, -12.5);
  EXPECT_FALSE(task.boundary.start.acceleration.has_value());
  EXPECT_FALSE(task.boundary.start.jerk.has_value());
  expect_all_zero(task.boundary.end);
}

// A robot's moving state: one value per joint; a scalar is the same for every joint.
TEST(Task, EndConditionsAreOnePerJointOrOneForAll) {
  const Task task = parse_ok(minimal_with("boundary:\n"
                                          "  start: {velocity: [1.5, -2], acceleration: 0.25, jerk: [0, 0]}\n"
                                          "  end: {velocity: [0, 3], acceleration: ~}\n"));
  const EndConditions& start = task.boundary.start;
  ASSERT_TRUE(start.velocity && start.acceleration && start.jerk);
  EXPECT_EQ(start.velocity->values(), (std::vector<double>{1.5, -2.0}));
  EXPECT_EQ((*start.velocity)[0], 1.5);
  EXPECT_EQ((*start.velocity)[1], -2.0);
  EXPECT_TRUE(start.acceleration->is_single());
  EXPECT_EQ((*start.acceleration)[1], 0.25);
  EXPECT_EQ(start.jerk, 0.0);  // every joint's value is 0
  EXPECT_FALSE(start.at_rest(0));
  EXPECT_EQ((*task.boundary.end.velocity)[1], 3.0);
  EXPECT_FALSE(task.boundary.end.acceleration);
  EXPECT_FALSE(task.boundary.end.jerk);
  EXPECT_TRUE(task.boundary.end.at_rest(0));
  EXPECT_FALSE(task.boundary.end.at_rest(1));
}

TEST(Task, EmptyEndLeavesEveryDerivativeFree) {
  const Task task = parse_ok(minimal_with("boundary: {end: {}}\n"));
  for (int k = 1; k <= 3; ++k) EXPECT_FALSE(task.boundary.end.of_order(k).has_value());
  expect_all_zero(task.boundary.start);
}

TEST(Task, ReadsEveryInterpolationSettingAndLongKernelNames) {
  const Task task = parse_ok(
      "name: radians\n"
      "units: rad\n"
      "joints: [j]\n"
      "waypoints: [[0], [+1.5], [2], [-3e-1]]\n"
      "intervals: [1, 0.5, 2e0]\n"
      "interpolation:\n"
      "  kernel: inverse_multiquadric\n"
      "  form: paper\n"
      "  delta: 0.05\n"
      "  max_condition: 1e8\n");
  EXPECT_EQ(task.name, "radians");
  EXPECT_EQ(task.units, Units::rad);
  EXPECT_EQ(task.waypoints, (Eigen::MatrixXd(4, 1) << 0, 1.5, 2, -0.3).finished());
  EXPECT_EQ(task.intervals, (std::vector<double>{1, 0.5, 2}));
  EXPECT_EQ(task.interpolation.kernel, KernelType::inverse_multiquadric);
  EXPECT_EQ(task.interpolation.form, Form::paper);
  EXPECT_EQ(task.interpolation.delta, 0.05);
  EXPECT_EQ(task.interpolation.max_condition, 1e8);
}

TEST(Task, NamesRoundTrip) {
  for (const KernelType kernel : {KernelType::multiquadric, KernelType::gaussian,
                                  KernelType::inverse_multiquadric, KernelType::inverse_quadric}) {
    EXPECT_EQ(parse_kernel(to_string(kernel)), kernel);
  }
  EXPECT_EQ(to_string(KernelType::gaussian), "ga");
  EXPECT_EQ(parse_kernel("gaussian"), KernelType::gaussian);
  EXPECT_EQ(parse_kernel("inverse_quadric"), KernelType::inverse_quadric);
  EXPECT_EQ(parse_kernel("spline"), std::nullopt);
  EXPECT_EQ(parse_form(to_string(Form::paper)), Form::paper);
  EXPECT_EQ(parse_form(to_string(Form::hermite)), Form::hermite);
  EXPECT_EQ(parse_form("literal"), std::nullopt);
  EXPECT_EQ(to_string(Units::deg), "deg");
  EXPECT_EQ(to_string(Units::rad), "rad");
}

TEST(Task, OfOrderMapsOneToThreeAndNothingElse) {
  const EndConditions end{1.0, 2.0, std::nullopt};
  EXPECT_EQ(end.of_order(1), 1.0);
  EXPECT_EQ(end.of_order(2), 2.0);
  EXPECT_FALSE(end.of_order(3).has_value());
  EXPECT_FALSE(end.of_order(0).has_value());
  EXPECT_FALSE(end.of_order(4).has_value());
}

void expect_one_line_from(const std::string& message, const std::string& prefix) {
  EXPECT_EQ(message.rfind(prefix, 0), 0U) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(TaskFiles, MissingFileNamesThePathAndTheReason) {
  const Result<Task> task = load_task("no/such/dir/task.yaml");
  ASSERT_FALSE(task.ok());
  EXPECT_EQ(task.error().message,
            "no/such/dir/task.yaml: cannot open file (No such file or directory)");
}

TEST(TaskFiles, DirectoryIsReportedAsOne) {
  const std::string path = std::string(MQRBF_SOURCE_DIR) + "/examples";
  const Result<Task> task = load_task(path);
  ASSERT_FALSE(task.ok());
  EXPECT_EQ(task.error().message, path + ": is a directory, not a file to read");
}

TEST(TaskFiles, QuotedNumbersAreStringsNotNumbers) {
  const Result<Task> task = parse_task(
      "units: deg\njoints: [a]\nlimits: {velocity: [\"12\"], acceleration: [1], jerk: [1]}\nwaypoints: [[0], [1]]\n",
      "q.yaml");
  ASSERT_FALSE(task.ok());
  EXPECT_EQ(task.error().message,
            "q.yaml:3: limits.velocity[0]: expected a number, got '12' (a quoted string; write the number without "
            "quotes)");
  EXPECT_FALSE(parse_task("units: deg\njoints: [a]\nsigma: '1.5'\nwaypoints: [[0], [1]]\n", "s.yaml").ok());
  EXPECT_TRUE(parse_task("units: deg\njoints: [a]\nsigma: 1.5\nwaypoints: [[0], [1]]\n", "s.yaml").ok());
}

TEST(TaskFiles, SizesBeyondTheLimitsAreRefusedBeforeTheyAreBuilt) {
  std::string rows;
  for (std::size_t i = 0; i <= kMaxTaskWaypoints; ++i) rows += "  - [1]\n";
  const Result<Task> long_task = parse_task("units: deg\njoints: [a]\nwaypoints:\n" + rows, "long.yaml");
  ASSERT_FALSE(long_task.ok());
  EXPECT_NE(long_task.error().message.find("257 waypoints; at most 256 are supported"), std::string::npos)
      << long_task.error().message;
  std::string joints = "j0";
  for (std::size_t i = 1; i <= kMaxTaskJoints; ++i) joints += ", j" + std::to_string(i);
  const Result<Task> wide = parse_task("units: deg\njoints: [" + joints + "]\nwaypoints: [[0], [1]]\n", "wide.yaml");
  ASSERT_FALSE(wide.ok());
  EXPECT_NE(wide.error().message.find("65 joints; at most 64 are supported"), std::string::npos)
      << wide.error().message;
}

TEST(TaskFiles, ErrorsInAFileNameThePathGiven) {
  const std::filesystem::path path =
      std::filesystem::path(testing::TempDir()) / "mqrbf_bad_task.yaml";
  std::ofstream(path) << minimal_with("sigma: -1\n");
  const Result<Task> task = load_task(path);
  std::filesystem::remove(path);
  ASSERT_FALSE(task.ok());
  EXPECT_EQ(task.error().message, path.string() + ":6: sigma: must be > 0, got -1");
}

// One bad input per row: the message must start with `t.yaml:<line>: <key path>: ` (no
// line where yaml-cpp has none), contain `fragment`, and be one line.
struct BadInput {
  const char* label;
  std::string yaml;
  std::string prefix;
  std::string fragment;
};

void PrintTo(const BadInput& input, std::ostream* out) { *out << input.label; }

class TaskBadInput : public testing::TestWithParam<BadInput> {};

TEST_P(TaskBadInput, IsOneLineNamingFileLineAndKey) {
  const BadInput& input = GetParam();
  const Result<Task> task = parse_task(input.yaml, "t.yaml");
  ASSERT_FALSE(task.ok()) << "accepted:\n" << input.yaml;
  const std::string& message = task.error().message;
  expect_one_line_from(message, input.prefix);
  EXPECT_NE(message.find(input.fragment), std::string::npos) << message;
}

const BadInput kBadInputs[] = {
    // Missing and misspelt keys.
    {"MissingWaypoints", "units: deg\njoints: [a]\n", "t.yaml: waypoints: ", "missing (required)"},
    {"MissingUnits", "joints: [a]\nwaypoints: [[0], [1]]\n",
     "t.yaml: units: ", "missing (required)"},
    {"MissingJoints", "units: deg\nwaypoints: [[0], [1]]\n",
     "t.yaml: joints: ", "missing (required)"},
    {"MisspeltWaypoints", "units: deg\njoints: [a]\nwaypoint:\n  - [0]\n  - [1]\n",
     "t.yaml:3: waypoint: ", "unknown key, did you mean 'waypoints'? (allowed: name, units,"},
    {"MisspeltBoundary", minimal_with("boundry:\n  start: {velocity: 0}\n"),
     "t.yaml:6: boundry: ", "did you mean 'boundary'?"},
    {"MisspeltEndKey", minimal_with("boundary:\n  start: {velocity: 0, jrek: 0}\n"),
     "t.yaml:7: boundary.start.jrek: ", "(allowed: velocity, acceleration, jerk)"},
    {"UnknownBoundaryEnd", minimal_with("boundary:\n  middle: {velocity: 0}\n"),
     "t.yaml:7: boundary.middle: ", "unknown key (allowed: start, end)"},
    {"MisspeltLimitsKey", minimal_with("limits:\n  velocty: [1, 1]\n"),
     "t.yaml:7: limits.velocty: ", "did you mean 'velocity'?"},
    {"MisspeltInterpolationKey", minimal_with("interpolation: {kernal: mq}\n"),
     "t.yaml:6: interpolation.kernal: ", "did you mean 'kernel'?"},
    {"ObjectiveUnknownMode", minimal_with("objective: {time: 1}\n"),
     "t.yaml:6: objective.time: ", "unknown key"},
    {"ObjectiveTwoModes", minimal_with("objective: {total_time: 9, min_time: true}\n"),
     "t.yaml:6: objective: ", "expected exactly one of weights, total_time, min_time"},
    {"ObjectiveNegativeTotalTime", minimal_with("objective: {total_time: -1}\n"),
     "t.yaml:6: objective.total_time: ", "must be > 0"},
    {"ObjectiveMinTimeNotTrue", minimal_with("objective: {min_time: 3}\n"),
     "t.yaml:6: objective.min_time: ", "expected true"},
    {"ObjectiveWeightsBothZero", minimal_with("objective: {weights: {time: 0, jerk: 0}}\n"),
     "t.yaml:6: objective.weights: ", "nothing to minimise"},
    {"BoundsInverted", minimal_with("bounds: {sigma: [2, 1]}\n"),
     "t.yaml:6: bounds.sigma: ", "minimum must be below maximum"},
    {"MissingLimitsList", minimal_with("limits:\n  velocity: [1, 1]\n  acceleration: [1, 1]\n"),
     "t.yaml:6: limits.jerk: ", "missing (required)"},
    {"DuplicateKey", minimal_with("units: rad\n"), "t.yaml:6: units: ", "duplicate key"},
    {"KeyWithLineBreakStaysOneLine", minimal_with("\"bad\\nkey\": 1\n"),
     "t.yaml:6: bad\\nkey: ", "unknown key"},

    // Wrong shapes and row lengths.
    {"ShortWaypointRow", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1]\n  - [2]\n",
     "t.yaml:5: waypoints[1]: ", "expected 2 values (one per joint), got 1"},
    {"LongWaypointRow", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1, 2]\n  - [2, 3]\n",
     "t.yaml:4: waypoints[0]: ", "expected 2 values (one per joint), got 3"},
    {"WaypointRowNotAList", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1]\n  - 3\n",
     "t.yaml:5: waypoints[1]: ", "expected a list of 2 values (one per joint), got '3'"},
    {"WaypointsNotAList", "units: deg\njoints: [a]\nwaypoints: 5\n",
     "t.yaml:3: waypoints: ", "expected a list of rows"},
    {"LimitsWrongLength",
     minimal_with("limits:\n  velocity: [1, 1]\n  acceleration: [1, 1]\n  jerk: [1, 1, 1]\n"),
     "t.yaml:9: limits.jerk: ", "expected 2 values (one per joint), got 3"},
    {"LimitNegative",
     minimal_with("limits:\n  velocity: [1, -1]\n  acceleration: [1, 1]\n  jerk: [1, 1]\n"),
     "t.yaml:7: limits.velocity[1]: ", "must be >= 0, got -1"},
    {"SigmaWrongLength", minimal_with("sigma: [1, 2, 3]\n"),
     "t.yaml:6: sigma: ", "expected 2 values (one per joint, or a single number), got 3"},
    {"EndNotAMapping", minimal_with("boundary:\n  start:\n"), "t.yaml:7: boundary.start: ",
     "expected a mapping with keys velocity, acceleration, jerk, got nothing"},
    {"TopLevelNotAMapping", "- units\n- deg\n", "t.yaml:1: ", "expected a mapping with keys name,"},
    {"EmptyDocument", "", "t.yaml: ", "expected a mapping with keys name, units,"},

    // Intervals, sigma and the other bounded numbers.
    {"ZeroInterval", minimal_with("intervals: [0]\n"),
     "t.yaml:6: intervals[0]: ", "must be > 0, got 0"},
    {"NegativeInterval", minimal_with("intervals: [-1.5]\n"),
     "t.yaml:6: intervals[0]: ", "must be > 0, got -1.5"},
    {"TooManyIntervals", minimal_with("intervals: [1, 2]\n"),
     "t.yaml:6: intervals: ", "expected 1 value (one per interval between 2 waypoints), got 2"},
    {"TooFewIntervals", "units: deg\njoints: [a]\nwaypoints: [[0], [1], [2]]\nintervals:\n  - 1\n",
     "t.yaml:4: intervals: ", "expected 2 values (one per interval between 3 waypoints), got 1"},
    {"ZeroSigma", minimal_with("sigma: 0\n"), "t.yaml:6: sigma: ", "must be > 0, got 0"},
    {"NegativeSigmaInList", minimal_with("sigma: [1, -2]\n"),
     "t.yaml:6: sigma[1]: ", "must be > 0, got -2"},
    {"DeltaTooLarge", minimal_with("interpolation: {form: paper, delta: 0.2}\n"),
     "t.yaml:6: interpolation.delta: ", "must be below 1/6"},
    {"DeltaZero", minimal_with("interpolation: {delta: 0}\n"),
     "t.yaml:6: interpolation.delta: ", "must be > 0"},
    {"MaxConditionNotAboveOne", minimal_with("interpolation:\n  max_condition: 1\n"),
     "t.yaml:7: interpolation.max_condition: ", "must be > 1, got 1"},

    // Numbers that are not finite numbers.
    {"NaN", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1]\n  - [.nan, 3]\n",
     "t.yaml:5: waypoints[1][0]: ", "expected a finite number, got '.nan'"},
    {"Infinity", minimal_with("intervals: [.inf]\n"),
     "t.yaml:6: intervals[0]: ", "expected a finite number, got '.inf'"},
    {"NegativeInfinity",
     minimal_with("limits:\n  velocity: [1, 1]\n  acceleration: [-.Inf, 1]\n  jerk: [1, 1]\n"),
     "t.yaml:8: limits.acceleration[0]: ", "expected a finite number, got '-.Inf'"},
    {"Overflow", minimal_with("sigma: 1e999\n"),
     "t.yaml:6: sigma: ", "number out of range, got '1e999'"},
    {"NotANumber", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1]\n  - [2, abc]\n",
     "t.yaml:5: waypoints[1][1]: ", "expected a number, got 'abc'"},
    {"EmptyNumber", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1]\n  - [2, ~]\n",
     "t.yaml:5: waypoints[1][1]: ", "expected a number, got nothing"},
    {"BoundaryValueNotANumber", minimal_with("boundary: {end: {jerk: fast}}\n"),
     "t.yaml:6: boundary.end.jerk: ", "expected a number, got 'fast'"},
    {"BoundaryListTooLong", minimal_with("boundary:\n  start: {velocity: [1, 2, 3]}\n"),
     "t.yaml:7: boundary.start.velocity: ", "expected 2 values (one per joint, or a single number), got 3"},
    {"BoundaryListNotFinite", minimal_with("boundary:\n  end: {acceleration: [0, .nan]}\n"),
     "t.yaml:7: boundary.end.acceleration[1]: ", "expected a finite number, got '.nan'"},
    {"BoundaryListFreeAtOneJoint", minimal_with("boundary:\n  start: {jerk: [0, ~]}\n"),
     "t.yaml:7: boundary.start.jerk[1]: ", "~ (free) applies to every joint"},
    {"BoundaryAboveItsJointsLimit",
     minimal_with("limits: {velocity: [10, 20], acceleration: [10, 20], jerk: [10, 20]}\n"
                  "boundary:\n  start: {velocity: [5, -20.5]}\n"),
     "t.yaml: boundary.start.velocity[1]: ", "-20.5 is beyond joint b's velocity limit 20"},
    {"BoundaryScalarAboveALimit",
     minimal_with("limits: {velocity: [10, 20], acceleration: [10, 20], jerk: [10, 20]}\n"
                  "boundary:\n  end: {jerk: 15}\n"),
     "t.yaml: boundary.end.jerk: ", "15 is beyond joint a's jerk limit 10"},

    // Names from a fixed set.
    {"UnknownKernel", minimal_with("interpolation: {kernel: spline}\n"),
     "t.yaml:6: interpolation.kernel: ", "unknown kernel 'spline' (expected mq, ga, imq or iq)"},
    {"UnknownForm", minimal_with("interpolation: {form: literal}\n"),
     "t.yaml:6: interpolation.form: ", "unknown form 'literal' (expected paper or hermite)"},
    {"UnknownUnits", "units: degrees\njoints: [a]\nwaypoints: [[0], [1]]\n",
     "t.yaml:1: units: ", "unknown units 'degrees' (expected deg or rad)"},
    {"EmptyName", minimal_with("name: ''\n"), "t.yaml:6: name: ", "expected a non-empty string"},

    // Waypoints and joints.
    {"OneWaypoint", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1]\n",
     "t.yaml:3: waypoints: ", "expected at least 2 rows (knots), got 1"},
    {"NoWaypoints", "units: deg\njoints: [a]\nwaypoints: []\n",
     "t.yaml:3: waypoints: ", "expected at least 2 rows (knots), got 0"},
    {"DuplicateJointNames", "units: deg\njoints: [a, b, a]\nwaypoints: [[0, 1, 2], [1, 2, 3]]\n",
     "t.yaml:2: joints[2]: ", "duplicate joint name 'a'"},
    {"NoJoints", "units: deg\njoints: []\nwaypoints: [[0], [1]]\n",
     "t.yaml:2: joints: ", "expected a non-empty list of joint names, got an empty list"},

    // Not YAML at all.
    {"SyntaxError", "units: deg\njoints: [a, b]]\n",
     "t.yaml:2: invalid YAML: ", "illegal flow end"},
    {"BadIndentation", "units: deg\njoints: [a, b]\nwaypoints:\n  - [0, 1]\n - [2, 3]\n",
     "t.yaml:5: invalid YAML: ", "end of map not found"},
};

INSTANTIATE_TEST_SUITE_P(Task, TaskBadInput, testing::ValuesIn(kBadInputs),
                         [](const testing::TestParamInfo<BadInput>& param) {
                           return std::string(param.param.label);
                         });

// ------------------------------------------------------------ tasks made in code

Task puma_from_file() {
  Result<Task> task = load_task(std::filesystem::path(MQRBF_SOURCE_DIR) / "examples" / "puma560.yaml");
  EXPECT_TRUE(task.ok()) << task.error().message;
  return std::move(task).value();
}

TEST(TaskValidation, EveryExampleFilePasses) {
  for (const char* name : {"puma560.yaml", "single_link.yaml", "ur5e.yaml", "puma560_moving_start.yaml"}) {
    const Result<Task> task = load_task(std::filesystem::path(MQRBF_SOURCE_DIR) / "examples" / name);
    ASSERT_TRUE(task.ok()) << task.error().message;
    const Result<bool> valid = validate(*task);
    EXPECT_TRUE(valid.ok()) << name << ": " << valid.error().message;
  }
}

// A task built in code can be wrong in ways a file cannot reach: the planner refuses it
// by name (bad input) instead of reading past a vector's end.
TEST(TaskValidation, ShapesThatDisagreeAreBadInputNamingTheField) {
  struct Case {
    const char* what;
    void (*edit)(Task&);
    const char* message;
  };
  const Case cases[] = {
      {"a waypoint column short", [](Task& t) { t.waypoints.conservativeResize(Eigen::NoChange, 5); },
       "waypoints: rows of 5 values for 6 joints"},
      {"one jerk limit short", [](Task& t) { t.limits->jerk.pop_back(); }, "limits.jerk: expected 6 values, got 5"},
      {"sigma for two joints", [](Task& t) { t.sigma = {1.0, 1.0}; }, "sigma: expected 6 values, got 2"},
      {"an interval too many", [](Task& t) { t.intervals.push_back(1.0); }, "intervals: expected 3 values, got 4"},
      {"a NaN waypoint", [](Task& t) { t.waypoints(1, 2) = std::nan(""); }, "waypoints: not every value is a finite"},
      {"a negative velocity limit", [](Task& t) { t.limits->velocity[3] = -1.0; },
       "limits.velocity[3]: must be a finite number >= 0"},
      {"one knot", [](Task& t) { t.waypoints.conservativeResize(1, Eigen::NoChange); },
       "waypoints: expected at least 2 rows"},
      {"two joints of one name", [](Task& t) { t.joints[4] = t.joints[1]; }, "joints[4]: duplicate joint name"},
      {"an infinite end velocity", [](Task& t) { t.boundary.end.velocity = HUGE_VAL; }, "boundary.end.velocity: not a finite"},
      {"a start velocity short", [](Task& t) { t.boundary.start.velocity = std::vector<double>(5, 0.0); },
       "boundary.start.velocity: expected 6 values (one per joint, or a single number), got 5"},
      {"a NaN end jerk of one joint",
       [](Task& t) { t.boundary.end.jerk = std::vector<double>{0, 0, 0, std::nan(""), 0, 0}; },
       "boundary.end.jerk[3]: not a finite number"},
      {"a start acceleration over q5's limit",
       [](Task& t) { t.boundary.start.acceleration = std::vector<double>{0, 0, 0, 0, -90.5, 0}; },
       "boundary.start.acceleration[4]: -90.5 is beyond joint q5's acceleration limit 90"},
      {"bounds upside down", [](Task& t) { t.bounds.sigma = {2.0, 1.0}; }, "bounds.sigma: minimum must be"},
  };
  for (const Case& c : cases) {
    Task task = puma_from_file();
    task.intervals = {3.0, 3.0, 3.0};
    task.sigma.assign(6, 1.0);
    c.edit(task);
    const Result<bool> valid = validate(task);
    ASSERT_FALSE(valid.ok()) << c.what;
    EXPECT_EQ(valid.error().code, ErrorCode::bad_input) << c.what;
    EXPECT_NE(valid.error().message.find(c.message), std::string::npos) << c.what << ": " << valid.error().message;
    EXPECT_NE(valid.error().message.find("puma560.yaml"), std::string::npos) << valid.error().message;
    // Each entry point that reads a task says the same, without touching the data.
    const Result<Optimized> planned = optimize(task, Objective::fixed_time(9.0971));
    ASSERT_FALSE(planned.ok()) << c.what;
    EXPECT_EQ(planned.error().message, valid.error().message);
    const Result<Trajectory> interpolated = interpolate(task);
    ASSERT_FALSE(interpolated.ok()) << c.what;
    EXPECT_EQ(interpolated.error().message, valid.error().message);
  }
}

TEST(TaskValidation, ObjectivesAreNamedAndChecked) {
  EXPECT_EQ(Objective::min_time().mode, Objective::Mode::min_time);
  const Objective fixed = Objective::fixed_time(9.0971);
  EXPECT_EQ(fixed.mode, Objective::Mode::total_time);
  EXPECT_EQ(fixed.total_time, 9.0971);
  const Objective weighted = Objective::weighted(1.0, 0.05);
  EXPECT_EQ(weighted.mode, Objective::Mode::weighted);
  EXPECT_EQ(weighted.time_weight, 1.0);
  EXPECT_EQ(weighted.jerk_weight, 0.05);
  EXPECT_TRUE(validate(fixed).ok());
  EXPECT_TRUE(validate(weighted).ok());
  for (const Objective& bad : {Objective::fixed_time(0.0), Objective::fixed_time(-1.0), Objective::fixed_time(HUGE_VAL),
                               Objective::weighted(0.0, 0.0), Objective::weighted(-1.0, 1.0)}) {
    const Result<bool> valid = validate(bad);
    ASSERT_FALSE(valid.ok());
    EXPECT_EQ(valid.error().code, ErrorCode::bad_input);
    EXPECT_EQ(valid.error().message.rfind("objective.", 0), 0u) << valid.error().message;
    const Result<Optimized> planned = optimize(puma_from_file(), bad);
    ASSERT_FALSE(planned.ok());
    EXPECT_EQ(planned.error().message, valid.error().message);
  }
}

}  // namespace
}  // namespace mqrbf::planner
