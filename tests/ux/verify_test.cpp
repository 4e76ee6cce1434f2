// mqrbf verify, the safety report: the library check against independent truth (a
// dense grid, edits whose effect is known exactly), and the command as a user meets
// it, including every way its input can be wrong.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/sampling.hpp"
#include "mqrbf/planner/verified_blob.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace mqrbf;
using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;
using mqrbf::testing::slurp;

planner::Plan puma_plan() {
  const planner::Task task = mqrbf::testing::load_example("puma560.yaml");
  return planner::make_plan(task, mqrbf::testing::build(task));
}

planner::SafetyExpectations expectations_of(const planner::Plan& plan) {
  return {plan.limits, plan.waypoints, plan.boundary};
}

// ---------------------------------------------------------------- the library check

TEST(Safety, PeaksAreExactAndNoGridSampleExceedsThem) {
  const planner::Plan plan = puma_plan();
  const planner::SafetyReport report = planner::check_safety(plan.trajectory, expectations_of(plan));
  ASSERT_EQ(report.limits.size(), 18u);
  for (const planner::LimitCheck& check : report.limits) {
    // A 0.1 ms grid never beats the located peak, and comes within its curvature of it.
    double sampled = 0.0;
    for (double t = 0.0; t <= plan.trajectory.duration(); t += 1e-4) {
      sampled = std::max(sampled, std::abs(plan.trajectory.derivative(check.joint, check.order, t)));
    }
    EXPECT_LE(sampled, check.peak * (1 + 1e-12)) << check.joint << " " << check.order;
    EXPECT_NEAR(sampled, check.peak, 1e-5 * check.peak) << check.joint << " " << check.order;
    EXPECT_NEAR(std::abs(plan.trajectory.derivative(check.joint, check.order, check.time)), check.peak, 1e-9);
  }
  EXPECT_TRUE(report.safe()) << report.first_failure();
  EXPECT_EQ(report.ends.size(), 36u);  // v, a, j at both ends of six joints
  EXPECT_EQ(report.waypoints.size(), 24u);
}

TEST(Safety, ALimitJustBelowAPeakFailsNamingJointQuantityAndTime) {
  const planner::Plan plan = puma_plan();
  planner::SafetyExpectations expectations = expectations_of(plan);
  const planner::SafetyReport before = planner::check_safety(plan.trajectory, expectations);
  const planner::LimitCheck& q3_jerk = before.limits[2 * 3 + 2];
  ASSERT_EQ(q3_jerk.joint, 2);
  ASSERT_EQ(q3_jerk.order, 3);
  expectations.limits->jerk[2] = q3_jerk.peak * 0.999;
  const planner::SafetyReport after = planner::check_safety(plan.trajectory, expectations);
  EXPECT_FALSE(after.safe());
  EXPECT_NEAR(after.limits[2 * 3 + 2].margin(), 1.0 - 1.0 / 0.999, 1e-12);
  const std::string failure = after.first_failure();
  EXPECT_NE(failure.find("joint 'q3' jerk"), std::string::npos) << failure;
  char time[32];
  std::snprintf(time, sizeof time, "%.4g", q3_jerk.time);
  EXPECT_NE(failure.find(time), std::string::npos) << failure;
}

TEST(Safety, TheNumericErrorOfTheTargetIsAddedToEveryPeak) {
  const planner::Plan plan = puma_plan();
  planner::VerifyReport numeric;
  numeric.max_error[1] = 1.5;  // deg/s
  const planner::SafetyReport report = planner::check_safety(plan.trajectory, expectations_of(plan), {}, numeric);
  const planner::SafetyReport exact = planner::check_safety(plan.trajectory, expectations_of(plan));
  for (std::size_t i = 0; i < report.limits.size(); ++i) {
    const double added = report.limits[i].order == 1 ? 1.5 : 0.0;
    EXPECT_NEAR(report.limits[i].margin(), exact.limits[i].margin() - added / exact.limits[i].limit, 1e-12);
  }
}

// ------------------------------------------------ a trajectory to a verified blob

TEST(VerifiedBlob, APumaPlanBecomesBytesThatStartAndEndOnItsWaypoints) {
  const planner::Plan plan = puma_plan();
  const planner::Result<planner::VerifiedBlob> blob =
      planner::verified_blob(plan.trajectory, expectations_of(plan), {ScalarFormat::f32, 0});
  ASSERT_TRUE(blob.ok()) << blob.error().message;
  ASSERT_FALSE(blob->bytes.empty()) << blob->safety.first_failure();
  EXPECT_TRUE(blob->safety.safe());
  EXPECT_TRUE(blob->numeric.within_tolerance());
  // The bytes, read as the controller reads them, start at the first waypoint and end at
  // the last (Table 4's rows, not anything the encoder says of itself).
  BlobView view;
  ASSERT_TRUE(parse_blob(blob->bytes, view).ok());
  const planner::Result<planner::Samples> samples = planner::sample(view, 1000.0);
  ASSERT_TRUE(samples.ok()) << samples.error().message;
  const Eigen::MatrixXd& q = samples->values[planner::kPosition];
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(q(0, j), (*plan.waypoints)(0, j), 1e-3) << j;
    EXPECT_NEAR(q(q.rows() - 1, j), (*plan.waypoints)(3, j), 1e-3) << j;
  }
  // And verify's verdict on the blob alone, at the grid run uses, agrees.
  for (const std::int64_t period_ns : {1'000'000, 2'000'000}) {
    planner::VerifyOptions options;
    options.period_ns = period_ns;
    const planner::Result<planner::SafetyReport> alone = planner::certify_blob(view, options);
    ASSERT_TRUE(alone.ok()) << alone.error().message;
    EXPECT_TRUE(alone->safe()) << alone->first_failure();
  }
}

TEST(VerifiedBlob, NoBytesForAPlanOverItsLimitsOrAFormatTooSmall) {
  const planner::Plan plan = puma_plan();
  planner::SafetyExpectations tighter = expectations_of(plan);
  const planner::SafetyReport exact = planner::check_safety(plan.trajectory, tighter);
  tighter.limits->jerk[1] = exact.limits[1 * 3 + 2].peak * 0.99;  // q2's jerk
  const planner::Result<planner::VerifiedBlob> over =
      planner::verified_blob(plan.trajectory, tighter, {ScalarFormat::f32, 0});
  ASSERT_TRUE(over.ok()) << over.error().message;
  EXPECT_TRUE(over->bytes.empty());
  EXPECT_NE(over->safety.first_failure().find("joint 'q2' jerk"), std::string::npos) << over->safety.first_failure();
  // q3.28 holds ±8: the PUMA's weights do not fit, which is a result (exit 1), not bad input.
  const planner::Result<planner::VerifiedBlob> small =
      planner::verified_blob(plan.trajectory, expectations_of(plan), {ScalarFormat::q32, 28});
  ASSERT_FALSE(small.ok());
  EXPECT_FALSE(small.error().message.empty());
}

TEST(Safety, AMovedWaypointIsMissedByExactlyTheMove) {
  const planner::Plan plan = puma_plan();
  planner::SafetyExpectations expectations = expectations_of(plan);
  (*expectations.waypoints)(2, 4) += 0.25;
  const planner::SafetyReport report = planner::check_safety(plan.trajectory, expectations);
  const planner::WaypointCheck* worst = report.worst_waypoint();
  ASSERT_NE(worst, nullptr);
  EXPECT_EQ(worst->joint, 4);
  EXPECT_EQ(worst->knot, 2);
  EXPECT_NEAR(worst->residual, 0.25, 1e-9);
  EXPECT_NE(report.first_failure().find("joint 'q5' misses waypoint 3 by 0.25"), std::string::npos)
      << report.first_failure();
}

TEST(Safety, AnEndConditionTheTrajectoryDoesNotMeetFails) {
  const planner::Plan plan = puma_plan();
  planner::SafetyExpectations expectations = expectations_of(plan);
  expectations.boundary->end.velocity = 5.0;  // deg/s; the plan stops at rest
  const planner::SafetyReport report = planner::check_safety(plan.trajectory, expectations);
  const planner::EndCheck* worst = report.worst_end();
  ASSERT_NE(worst, nullptr);
  EXPECT_TRUE(worst->at_end);
  EXPECT_EQ(worst->order, 1);
  EXPECT_NEAR(worst->deviation(), 5.0, 1e-9);
  EXPECT_NE(report.first_failure().find("velocity at the end"), std::string::npos) << report.first_failure();
  // A derivative left free is not checked at all (end conditions are the same for every joint).
  expectations.boundary->end.velocity.reset();
  EXPECT_EQ(planner::check_safety(plan.trajectory, expectations).ends.size(), 30u);
}

TEST(Safety, WithoutLimitsNothingIsSafe) {
  const planner::Plan plan = puma_plan();
  planner::SafetyExpectations expectations = expectations_of(plan);
  expectations.limits.reset();
  const planner::SafetyReport report = planner::check_safety(plan.trajectory, expectations);
  EXPECT_FALSE(report.safe());
  EXPECT_NE(report.first_failure().find("no limits"), std::string::npos);
}

TEST(Safety, PlanFileKeepsWaypointsAndEndConditions) {
  planner::Plan plan = puma_plan();
  plan.boundary->start.jerk.reset();
  const planner::Result<planner::Plan> read = planner::parse_plan(planner::plan_to_json(plan), "puma.plan.json");
  ASSERT_TRUE(read) << read.error().message;
  ASSERT_TRUE(read->waypoints && read->boundary);
  EXPECT_EQ(*read->waypoints, *plan.waypoints);
  EXPECT_FALSE(read->boundary->start.jerk);
  EXPECT_EQ(read->boundary->end.acceleration, 0.0);
}

// ---------------------------------------------------------------- the command

class Verify : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("mqrbf_verify_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    ASSERT_EQ(run("plan " + task() + " --as-given -o " + path("puma.plan.json")).status, 0);
    ASSERT_EQ(run("export " + path("puma.plan.json") + " --scalar float -o " + path("puma.mqt")).status, 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string task() { return mqrbf::testing::example_path("puma560.yaml"); }
  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static Outcome run(const std::string& arguments) {
    return run_command(std::string(MQRBF_TOOL) + " " + arguments, dir_);
  }
  // The PUMA task with one piece of text replaced.
  static std::string task_with(const std::string& name, const std::string& from, const std::string& to) {
    std::string text = slurp(task());
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    std::ofstream(path(name)) << text;
    return path(name);
  }

  static void expect_bad_input(const Outcome& r, const std::string& mention) {
    EXPECT_EQ(r.status, 2) << r.err << r.out;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find(mention), std::string::npos) << "expected '" << mention << "' in: " << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.rfind("mqrbf: ", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }

  static inline fs::path dir_;
};

TEST_F(Verify, APlanAgainstItsTaskIsSafeAndEveryLimitIsListed) {
  const Outcome r = run("verify " + path("puma.plan.json") + " --limits " + task());
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;  // no progress bar off a terminal
  // Every limit row's peak is the analysis' peak (analyze --json), its margin 1 − peak/limit.
  const Outcome analyzed = run("analyze " + task() + " --json");
  ASSERT_EQ(analyzed.status, 0) << analyzed.err;
  const std::regex row(R"(\n  (q\d)\s+(velocity|acceleration|jerk)\s+\S+\s+(\S+)\s+(\S+)\s+(\S+) %\s+(\S+))");
  int rows = 0;
  for (std::sregex_iterator it(r.out.begin(), r.out.end(), row), end; it != end; ++it, ++rows) {
    const double peak = std::stod((*it)[3]);
    const double limit = std::stod((*it)[4]);
    EXPECT_NEAR(std::stod((*it)[5]), 100.0 * (1.0 - peak / limit), 0.051) << it->str();
  }
  EXPECT_EQ(rows, 18) << r.out;
  for (const char* text : {"limits from " , "tightest: ", "end conditions: 36 of 36 met", "waypoints: 24 of 24 met",
                           "numeric error: not checked", "verdict: safe to run"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r.out;
  }
}

TEST_F(Verify, TheControllersFormatIsCheckedAndAddedToThePeaks) {
  const Outcome r = run("verify " + path("puma.plan.json") + " --limits " + task() + " --scalar float");
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("peak includes the numeric error"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("scalar float"), std::string::npos) << r.out;
  // The blob as exported, against the plan it came from: the same verdict.
  const Outcome blob = run("verify " + path("puma.mqt") + " --plan " + path("puma.plan.json"));
  ASSERT_EQ(blob.status, 0) << blob.err << blob.out;
  EXPECT_NE(blob.out.find("waypoints: 24 of 24 met"), std::string::npos) << blob.out;
  EXPECT_NE(blob.out.find("numeric error against " + path("puma.plan.json")), std::string::npos) << blob.out;
}

TEST_F(Verify, AFormatThatCannotHoldThePlanFailsTheVerification) {
  // q3.28 holds ±8: the weights do not fit. Valid input, failed verification.
  const Outcome r = run("verify " + path("puma.plan.json") + " --scalar q3.28");
  EXPECT_EQ(r.status, 1) << r.err << r.out;
  EXPECT_NE(r.err.find("q3.28"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  // q8.23 (|x| < 256) holds every number and every value of the plan, and the 32-bit
  // evaluator sums in 64 bits, so nothing saturates on the way: safe, its error measured.
  const Outcome q8 = run("verify " + path("puma.mqt") + " --scalar q8.23");
  EXPECT_EQ(q8.status, 0) << q8.out << q8.err;
  EXPECT_NE(q8.out.find("scalar q8.23"), std::string::npos) << q8.out;
  EXPECT_NE(q8.out.find("verdict: safe to run"), std::string::npos) << q8.out;
}

TEST_F(Verify, TighterLimitsMovedWaypointsOrOtherEndConditionsFail) {
  const Outcome tighter = run("verify " + path("puma.plan.json") + " --limits " +
                              task_with("tight.yaml", "jerk:         [60, 66, 85", "jerk:         [60, 66, 70"));
  EXPECT_EQ(tighter.status, 1) << tighter.err << tighter.out;
  EXPECT_NE(tighter.out.find("EXCEEDED"), std::string::npos) << tighter.out;
  EXPECT_NE(tighter.out.find("NOT SAFE TO RUN: joint 'q3' jerk peak"), std::string::npos) << tighter.out;

  const Outcome moved = run("verify " + path("puma.plan.json") + " --limits " +
                            task_with("moved.yaml", "[ 20, 120, -10", "[ 20, 121, -10"));
  EXPECT_EQ(moved.status, 1) << moved.out;
  EXPECT_NE(moved.out.find("joint 'q2' misses waypoint 3 by 1"), std::string::npos) << moved.out;

  const Outcome ends = run("verify " + path("puma.plan.json") + " --limits " +
                           task_with("ends.yaml", "end:   {velocity: 0,", "end:   {velocity: 2,"));
  EXPECT_EQ(ends.status, 1) << ends.out;
  EXPECT_NE(ends.out.find("velocity at the end is"), std::string::npos) << ends.out;
}

// The shipped moving-start example (each joint its own velocity and acceleration at
// t = 0) plans, meets its task and exports; against a task that asks q3 for another
// start velocity, verify names that joint, and the JSON report carries each joint's
// required value.
TEST_F(Verify, PerJointEndConditionsAreCheckedJointByJoint) {
  const std::string moving = mqrbf::testing::example_path("puma560_moving_start.yaml");
  ASSERT_EQ(run("plan " + moving + " -q -o " + path("moving.plan.json")).status, 0);
  const Outcome met = run("verify " + path("moving.plan.json") + " --limits " + moving);
  EXPECT_EQ(met.status, 0) << met.err << met.out;
  EXPECT_NE(met.out.find("end conditions: 36 of 36 met"), std::string::npos) << met.out;
  const Outcome exported = run("export " + path("moving.plan.json") + " --scalar float -o " + path("moving.mqt"));
  EXPECT_EQ(exported.status, 0) << exported.err << exported.out;

  std::string text = slurp(moving);
  const std::string from = "velocity: [20, -15, 10,";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "velocity: [20, -15, 12,");
  std::ofstream(path("other.yaml")) << text;
  const Outcome missed = run("verify " + path("moving.plan.json") + " --limits " + path("other.yaml"));
  EXPECT_EQ(missed.status, 1) << missed.err << missed.out;
  EXPECT_NE(missed.out.find("end conditions: 35 of 36 met"), std::string::npos) << missed.out;
  EXPECT_NE(missed.out.find("joint 'q3' velocity at the start is 10, not 12"), std::string::npos) << missed.out;
  const Outcome json = run("verify " + path("moving.plan.json") + " --limits " + path("other.yaml") + " --json");
  const nlohmann::json report = nlohmann::json::parse(json.out);
  int checked = 0;
  for (const auto& end : report["end_conditions"]) {
    if (end["at"] != "start" || end["quantity"] != "velocity") continue;
    ++checked;
    const double required = end["required"].get<double>();
    EXPECT_EQ(end["holds"].get<bool>(), end["joint"] != "q3") << end;
    if (end["joint"] == "q5") {
      EXPECT_EQ(required, -25.0);
    }
    EXPECT_NEAR(end["actual"].get<double>(), end["joint"] == "q3" ? 10.0 : required, 1e-6) << end;
  }
  EXPECT_EQ(checked, 6);
}

TEST_F(Verify, JsonCarriesTheSameChecksForScripts) {
  const std::string tight = task_with("tight_json.yaml", "jerk:         [60, 66, 85", "jerk:         [60, 66, 70");
  const Outcome r = run("verify " + path("puma.mqt") + " --plan " + path("puma.plan.json") + " --limits " + tight +
                        " --json");
  EXPECT_EQ(r.status, 1) << r.err;
  const nlohmann::json report = nlohmann::json::parse(r.out);
  EXPECT_FALSE(report["safe"].get<bool>());
  EXPECT_NE(report["failure"].get<std::string>().find("joint 'q3' jerk"), std::string::npos) << report["failure"];
  EXPECT_EQ(report["limits_from"], tight);
  ASSERT_EQ(report["limits"].size(), 18u);
  for (const auto& limit : report["limits"]) {
    EXPECT_NEAR(limit["margin"].get<double>(), 1.0 - limit["peak"].get<double>() / limit["limit"].get<double>(), 1e-12);
    EXPECT_EQ(limit["holds"].get<bool>(), limit["peak"].get<double>() <= limit["limit"].get<double>());
  }
  const auto& q3_jerk = report["limits"][8];
  EXPECT_EQ(q3_jerk["joint"], "q3");
  EXPECT_EQ(q3_jerk["quantity"], "jerk");
  EXPECT_FALSE(q3_jerk["holds"].get<bool>());
  EXPECT_EQ(report["end_conditions"].size(), 36u);
  EXPECT_EQ(report["waypoints"].size(), 24u);
  EXPECT_EQ(report["numeric"]["scalar"], "float");
  EXPECT_GT(report["numeric"]["max_error"]["q"].get<double>(), 0.0);  // float rounds
  // Without a recorded boundary, and in double: not checked is null, not empty.
  const Outcome bare = run("verify " + path("puma.mqt") + " --json");
  EXPECT_EQ(bare.status, 0) << bare.err;
  const nlohmann::json plain = nlohmann::json::parse(bare.out);
  EXPECT_TRUE(plain["end_conditions"].is_null());
  EXPECT_TRUE(plain["waypoints"].is_null());
}

TEST_F(Verify, APlanWithoutLimitsIsNotCalledSafe) {
  nlohmann::ordered_json json = nlohmann::ordered_json::parse(slurp(path("puma.plan.json")));
  json.erase("limits");
  std::ofstream(path("unlimited.plan.json")) << json.dump(2);
  const Outcome r = run("verify " + path("unlimited.plan.json"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("limits: none"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NOT SAFE TO RUN: no limits"), std::string::npos) << r.out;
  EXPECT_EQ(run("verify " + path("unlimited.plan.json") + " --limits " + task()).status, 0);
}

TEST_F(Verify, ATaskThatDoesNotDescribeThePlanIsBadInput) {
  const std::string plan = path("puma.plan.json");
  expect_bad_input(run("verify " + plan + " --limits " + task_with("rad.yaml", "units: deg", "units: rad")),
                   "rad.yaml: units: the task is in rad, the plan in deg");
  expect_bad_input(run("verify " + path("puma.mqt") + " --limits " + path("rad.yaml")), "rad.yaml: units");
  expect_bad_input(run("verify " + plan + " --limits " + task_with("names.yaml", "[q1, q2,", "[base, q2,")),
                   "names.yaml: joints[0]: the task names it 'base', the plan 'q1'");
  expect_bad_input(run("verify " + plan + " --limits " + mqrbf::testing::example_path("ur5e.yaml")), "ur5e.yaml: ");
  std::string text = slurp(task());
  text = std::regex_replace(text, std::regex("limits:[^\\n]*\\n(  [^\\n]*\\n){3}"), "");
  std::ofstream(path("nolimits.yaml")) << text;
  expect_bad_input(run("verify " + plan + " --limits " + path("nolimits.yaml")), "nolimits.yaml: limits: missing");
  text = slurp(task());
  text.replace(text.find("  - [ 55, 35, 30, 10, 70, 25]\n"), 30, "");
  text.replace(text.find(", 3.2976]"), 9, "]");
  std::ofstream(path("knots.yaml")) << text;
  expect_bad_input(run("verify " + plan + " --limits " + path("knots.yaml")),
                   "knots.yaml: waypoints: the task has 3, the plan 4 knots");
}

TEST_F(Verify, BadInput) {
  expect_bad_input(run("verify " + path("nope.plan.json")), "nope.plan.json: cannot open");
  expect_bad_input(run("verify " + path("puma.plan.json") + " --limits " + path("nope.yaml")), "nope.yaml");
  expect_bad_input(run("verify " + path("puma.plan.json") + " --scalar half"), "--scalar: 'half'");
  expect_bad_input(run("verify " + path("puma.plan.json") + " --period 0"), "--period");
  expect_bad_input(run("verify " + path("puma.plan.json") + " --plan " + path("puma.plan.json")), "--plan: only with a blob");
  expect_bad_input(run("verify " + path("puma.mqt") + " --plan " + path("nope.json")), "nope.json");
  std::string bytes = slurp(path("puma.mqt"));
  bytes[100] = static_cast<char>(bytes[100] ^ 0x10);
  std::ofstream(path("corrupt.mqt"), std::ios::binary) << bytes;
  expect_bad_input(run("verify " + path("corrupt.mqt")), "corrupt.mqt: invalid blob: crc_mismatch");
  nlohmann::ordered_json json = nlohmann::ordered_json::parse(slurp(path("puma.plan.json")));
  json["waypoints"][1].erase(0);
  std::ofstream(path("short_row.plan.json")) << json.dump(2);
  expect_bad_input(run("verify " + path("short_row.plan.json")), "short_row.plan.json: waypoints[1]: expected 6 values");
}

TEST_F(Verify, ShowsProgressOnATerminalOnly) {
  // A 0.1 ms grid in 64-bit fixed point: long enough to draw. `script` gives it a terminal.
  const std::string command = std::string(MQRBF_TOOL) + " verify " + path("puma.plan.json") +
                              " --scalar q31.32 --period 0.1ms";
  const Outcome on_terminal = run_command("script -qec '" + command + " >/dev/null' /dev/null", dir_);
  EXPECT_EQ(on_terminal.status, 0) << on_terminal.out << on_terminal.err;
  EXPECT_NE(on_terminal.out.find("verify ["), std::string::npos) << on_terminal.out;
  EXPECT_NE(on_terminal.out.find("s left"), std::string::npos) << on_terminal.out;
  const Outcome quiet = run_command("script -qec '" + command + " --quiet >/dev/null' /dev/null", dir_);
  EXPECT_EQ(quiet.out.find("verify ["), std::string::npos) << quiet.out;
}

// Every command that reads a file says which one is missing, in one line, with exit 2.
TEST_F(Verify, EveryCommandNamesAMissingInputFile) {
  const std::string missing = path("missing.input");
  for (const std::string& arguments :
       {"analyze " + missing, "plan " + missing, "pareto " + missing + " -q", "compare " + missing + " --total-time 9",
        "export " + missing + " -o " + path("x.mqt"), "inspect " + missing, "verify " + missing, "sample " + missing,
        "plot " + missing + " -o " + path("x.png"), "run " + missing}) {
    SCOPED_TRACE(arguments);
    expect_bad_input(run(arguments), "missing.input: cannot open");
  }
}

}  // namespace

// ---------------------------------------------------------------- one verdict

// The README's walk-through: whatever plan writes with exit 0, verify calls safe (in
// double and in the controller's float), and export writes it.
TEST_F(Verify, EveryWalkThroughPlanIsSafeInVerifyAndExports) {
  const std::string plans[][2] = {{"--total-time 9.0971", "puma2.plan.json"},
                                  {"--min-time", "fast.plan.json"},
                                  {"--weights 1,0.05", "w.plan.json"},
                                  {"--total-time 9.0971 --starts 8", "best.plan.json"}};
  for (const auto& [mode, name] : plans) {
    const Outcome planned = run("plan " + task() + " " + mode + " -q -o " + path(name));
    ASSERT_EQ(planned.status, 0) << mode << ": " << planned.err;
    const Outcome exact = run("verify " + path(name) + " --limits " + task());
    EXPECT_EQ(exact.status, 0) << mode << ": " << exact.out;
    const Outcome in_float = run("verify " + path(name) + " --scalar float");
    EXPECT_EQ(in_float.status, 0) << mode << ": " << in_float.out;
    const Outcome exported = run("export " + path(name) + " --scalar float -o " + path(name + ".mqt"));
    EXPECT_EQ(exported.status, 0) << mode << ": " << exported.err << exported.out;
    EXPECT_EQ(exported.out.find("FAILED"), std::string::npos) << exported.out;
    EXPECT_TRUE(fs::exists(path(name + ".mqt"))) << mode;
  }
}

// A plan over its limits (the task's own parameters with σ = 3 in the paper form) is
// refused by plan --as-given, and a plan file edited past its limits by export: exit 1,
// one line that says by how much, no file.
TEST_F(Verify, NothingOverItsLimitsIsWrittenWithExitZero) {
  const Outcome as_given =
      run("plan " + task() + " --as-given --form paper --sigma 3 --intervals 3.4197,2.3798,3.2976 -o " +
          path("over.plan.json"));
  EXPECT_EQ(as_given.status, 1) << as_given.err;
  EXPECT_NE(as_given.err.find("not safe to run"), std::string::npos) << as_given.err;
  EXPECT_NE(as_given.err.find("exceeds its limit"), std::string::npos) << as_given.err;
  EXPECT_NE(as_given.err.find(" % at t = "), std::string::npos) << as_given.err;
  EXPECT_FALSE(fs::exists(path("over.plan.json")));

  // The same parameters without limits in the task are written; with the task's limits
  // written into the plan, export refuses them.
  std::string text = slurp(path("puma.plan.json"));
  nlohmann::json plan = nlohmann::json::parse(text);
  for (auto& limit : plan["limits"]["jerk"]) limit = limit.get<double>() * 0.5;
  std::ofstream(path("halved.plan.json")) << plan.dump();
  const Outcome exported = run("export " + path("halved.plan.json") + " --scalar float -o " + path("halved.mqt"));
  EXPECT_EQ(exported.status, 1) << exported.err << exported.out;
  EXPECT_NE(exported.err.find("not exported"), std::string::npos) << exported.err;
  EXPECT_FALSE(fs::exists(path("halved.mqt")));
  const Outcome yaml = run("export " + path("halved.plan.json") + " --format ros-yaml -o " + path("halved.yaml"));
  EXPECT_EQ(yaml.status, 1) << yaml.err;
  EXPECT_FALSE(fs::exists(path("halved.yaml")));
}

// A tiny excess is shown with the digits that tell it from the limit.
TEST(Safety, ATinyExcessIsPrintedWithEnoughDigits) {
  const auto [peak, limit] = planner::distinguishable(66.0000000035, 66.0);
  EXPECT_EQ(peak, "66.000000004");
  EXPECT_EQ(limit, "66");
}
