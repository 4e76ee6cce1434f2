// The mqrbf tool as a user meets it: exit status, what goes to stdout and stderr.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;
using mqrbf::testing::slurp;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mqrbf_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Outcome run(const std::string& arguments) const { return run_command(std::string(MQRBF_TOOL) + " " + arguments, dir_); }

  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path;
  }

  static std::string example(const std::string& name) { return std::string(MQRBF_SOURCE_DIR) + "/examples/" + name; }

  static void expect_bad_input(const Outcome& r, const std::string& mention) {
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
    // One line: a single newline, at the end.
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  }

  fs::path dir_;
};

TEST_F(Cli, AnalyzePrintsATablePerJoint) {
  const Outcome r = run("analyze " + example("puma560.yaml"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const char* text : {"q1", "q6", "JM =", "v_max", "peak / limit"}) {
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r.out;
  }
}

TEST_F(Cli, AnalyzeJsonCarriesTheContractFields) {
  const Outcome r = run("analyze " + example("puma560.yaml") + " --form paper --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json json = nlohmann::json::parse(r.out);
  EXPECT_EQ(json.at("units"), "deg");
  EXPECT_NEAR(json.at("T").get<double>(), 9.0971, 1e-9);
  EXPECT_NEAR(json.at("JM").get<double>(), 177.3, 0.5);
  ASSERT_EQ(json.at("joints").size(), 6u);
  for (const auto& joint : json.at("joints")) {
    for (const char* key : {"name", "q_max", "v_max", "a_max", "j_max", "v_mean", "a_mean", "j_mean", "j_rms", "cond"}) {
      EXPECT_TRUE(joint.contains(key)) << key;
    }
  }
  EXPECT_EQ(json.at("joints")[0].at("name"), "q1");
}

TEST_F(Cli, CommandLineOverridesTheTask) {
  const Outcome r = run("analyze " + example("single_link.yaml") + " --kernel ga --sigma 1 --intervals 2,2,2,2 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json json = nlohmann::json::parse(r.out);
  EXPECT_EQ(json.at("kernel"), "ga");
  EXPECT_NEAR(json.at("joints")[0].at("q_max").get<double>(), 148.53, 0.025 * 148.53);  // Table 3, Ga row
}

TEST_F(Cli, HelpAndVersionExitZero) {
  EXPECT_EQ(run("--help").status, 0);
  EXPECT_EQ(run("analyze --help").status, 0);
  const Outcome version = run("--version");
  EXPECT_EQ(version.status, 0);
  EXPECT_FALSE(version.out.empty());
}

TEST_F(Cli, MissingFile) { expect_bad_input(run("analyze " + (dir_ / "nope.yaml").string()), "nope.yaml"); }

TEST_F(Cli, MisspeltKeyNamesFileAndKey) {
  const fs::path task = write("typo.yaml",
                              "units: deg\njoints: [a]\nwaypoint:\n  - [0]\n  - [1]\nintervals: [1]\n");
  expect_bad_input(run("analyze " + task.string()), "typo.yaml");
  expect_bad_input(run("analyze " + task.string()), "waypoint");
}

TEST_F(Cli, BadFlags) {
  const std::string task = example("puma560.yaml");
  expect_bad_input(run("analyze " + task + " --kernel cubic"), "--kernel");
  expect_bad_input(run("analyze " + task + " --form spline"), "--form");
  expect_bad_input(run("analyze " + task + " --intervals 1,2"), "--intervals");
  expect_bad_input(run("analyze " + task + " --intervals 1,0,2"), "--intervals");
  expect_bad_input(run("analyze " + task + " --sigma -1"), "--sigma");
  expect_bad_input(run("analyze " + task + " --sigma 1,2"), "--sigma");
  expect_bad_input(run("analyze " + task + " --sigma abc"), "sigma");
  expect_bad_input(run("analyze " + task + " --no-such-flag"), "no-such-flag");
  expect_bad_input(run(""), "");
}

TEST_F(Cli, TaskWithoutIntervalsIsBadInputForAnalyze) {
  const fs::path task = write("open.yaml", "units: deg\njoints: [a]\nwaypoints:\n  - [0]\n  - [1]\n");
  expect_bad_input(run("analyze " + task.string()), "intervals");
}

TEST_F(Cli, IllConditionedSystemIsRejectedWithExitOne) {
  const Outcome r = run("analyze " + example("puma560.yaml") + " --form paper --sigma 400");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("joint q1"), std::string::npos) << r.err;
}

TEST_F(Cli, PlanWritesAPlanThatMeetsTheLimits) {
  const fs::path plan = dir_ / "puma.plan.json";
  const Outcome r = run("plan " + example("puma560.yaml") + " --total-time 9.0971 -o " + plan.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const nlohmann::json json = nlohmann::json::parse(slurp(plan));
  EXPECT_NEAR(json.at("T").get<double>(), 9.0971, 1e-6);
  EXPECT_LE(json.at("metrics").at("JM").get<double>(), 173.5);
  EXPECT_EQ(json.at("solver").at("method"), "slsqp");
  for (std::size_t j = 0; j < 6; ++j) {
    EXPECT_LE(json["metrics"]["joints"][j]["j_max"].get<double>(), json["limits"]["jerk"][j].get<double>() * (1 + 1e-6));
  }
}

TEST_F(Cli, PlanBadInput) {
  const std::string task = example("puma560.yaml");
  expect_bad_input(run("plan " + task + " --total-time 9 --min-time"), "exclude");
  expect_bad_input(run("plan " + task + " --total-time -3"), "--total-time");
  expect_bad_input(run("plan " + task + " --weights 1"), "--weights");
  expect_bad_input(run("plan " + task + " --front nowhere.csv --front-time 9"), "nowhere.csv");
  expect_bad_input(run("plan " + task + " --front-time 9"), "--front");
  const fs::path open = write("open.yaml", "units: deg\njoints: [a]\nwaypoints:\n  - [0]\n  - [1]\n");
  expect_bad_input(run("plan " + open.string() + " --min-time"), "limits");
}

TEST_F(Cli, PlanStartsMustBeAPositiveCount) {
  const std::string task = example("puma560.yaml");
  expect_bad_input(run("plan " + task + " --min-time --starts 0"), "--starts");
  expect_bad_input(run("plan " + task + " --min-time --starts x"), "--starts");
  expect_bad_input(run("plan " + task + " --min-time --starts -2"), "--starts");
  expect_bad_input(run("plan " + task + " --min-time --starts 3 --seed x"), "--seed");
}

TEST_F(Cli, PlanWithSeveralStartsSaysWhichWon) {
  const fs::path plan = dir_ / "puma.plan.json";
  const Outcome r = run("plan " + example("puma560.yaml") + " --total-time 9.0971 --starts 3 --seed 2 -o " +
                        plan.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("multi-start: 3 starts (seed 2), "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" feasible, "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("best from start "), std::string::npos) << r.err;
  // Not a terminal: no progress bar.
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  const nlohmann::json json = nlohmann::json::parse(slurp(plan));
  EXPECT_NEAR(json.at("T").get<double>(), 9.0971, 1e-6);
  EXPECT_EQ(json.at("solver").at("method"), "slsqp");
  EXPECT_EQ(json.at("solver").at("status").get<std::string>().rfind("best of 3 starts, start ", 0), 0u)
      << json.at("solver").at("status");
  EXPECT_LE(json.at("metrics").at("JM").get<double>(), 173.5);

  const Outcome quiet = run("plan " + example("puma560.yaml") + " --total-time 9.0971 --starts 2 -q -o " +
                            plan.string());
  EXPECT_EQ(quiet.status, 0) << quiet.err;
  EXPECT_TRUE(quiet.err.empty()) << quiet.err;
}

TEST_F(Cli, PlanInfeasibleTaskExitsOneNamingJointAndQuantity) {
  const fs::path task = write("zero.yaml",
                              "units: deg\njoints: [a, b]\nlimits:\n  velocity: [10, 10]\n  acceleration: [10, 0]\n"
                              "  jerk: [10, 10]\nwaypoints:\n  - [0, 0]\n  - [10, 10]\n");
  const Outcome r = run("plan " + task.string() + " --min-time");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_NE(r.err.find("joint b acceleration"), std::string::npos) << r.err;
}

// Per-joint end conditions that do not fit the task: one line, exit 2, no plan written.
TEST_F(Cli, PlanRefusesPerJointEndConditionsThatDoNotFitTheTask) {
  const std::string head =
      "units: deg\njoints: [a, b, c]\nlimits:\n  velocity: [100, 80, 90]\n  acceleration: [60, 70, 80]\n"
      "  jerk: [60, 66, 85]\nwaypoints:\n  - [0, 0, 0]\n  - [10, 20, 30]\nboundary:\n";
  const struct {
    const char* name;
    const char* boundary;
    const char* mention;
  } cases[] = {
      {"short.yaml", "  start: {velocity: [1, 2]}\n",
       "short.yaml:11: boundary.start.velocity: expected 3 values (one per joint, or a single number), got 2"},
      {"nan.yaml", "  end: {acceleration: [0, .nan, 0]}\n", "nan.yaml:11: boundary.end.acceleration[1]: expected a finite number"},
      {"fast.yaml", "  start: {velocity: [10, 85, 0]}\n",
       "fast.yaml: boundary.start.velocity[1]: 85 is beyond joint b's velocity limit 80"},
  };
  for (const auto& c : cases) {
    const fs::path task = write(c.name, head + c.boundary);
    const fs::path plan = dir_ / "out.plan.json";
    expect_bad_input(run("plan " + task.string() + " --min-time -o " + plan.string()), c.mention);
    EXPECT_FALSE(fs::exists(plan)) << c.name;
  }
  // The same task with a moving start inside the limits plans.
  const fs::path task = write("moving.yaml", head + "  start: {velocity: [10, -20, 5], acceleration: [0, 5, -5]}\n");
  const Outcome r = run("plan " + task.string() + " --total-time 4 -o " + (dir_ / "moving.plan.json").string());
  EXPECT_EQ(r.status, 0) << r.err;
  const nlohmann::json json = nlohmann::json::parse(slurp(dir_ / "moving.plan.json"));
  EXPECT_EQ(json["boundary"]["start"]["velocity"], nlohmann::json::parse("[10, -20, 5]"));
}

TEST_F(Cli, CompareAndParetoBadInput) {
  expect_bad_input(run("compare " + example("puma560.yaml")), "--total-time");
  expect_bad_input(run("compare " + example("single_link.yaml") + " --total-time 9"), "limits");
  expect_bad_input(run("pareto " + example("puma560.yaml") + " --population 10"), "--population");
  expect_bad_input(run("pareto " + example("single_link.yaml")), "limits");
}

}  // namespace
