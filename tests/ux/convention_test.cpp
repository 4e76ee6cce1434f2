// The one command-line convention (README, "Command-line conventions"; issue 13), run as
// a user runs the tool: durations and rates read the same way by every flag, a file of
// the wrong kind named for what it is, the output path checked before any work.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;
using mqrbf::testing::slurp;

class Convention : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("mqrbf_convention_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    ASSERT_EQ(run("plan " + link_task() + " --as-given -q -o " + plan()).status, 0);
    ASSERT_EQ(run("export " + plan() + " --scalar double -o " + blob()).status, 0);  // float misses 1e-3 deg here
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static Outcome run(const std::string& arguments) {
    return run_command(std::string(MQRBF_TOOL) + " " + arguments, dir_);
  }
  // The single link with limits: one joint, plans in milliseconds.
  static std::string link_task() { return std::string(MQRBF_SOURCE_DIR) + "/tests/target/single_link_limits.yaml"; }
  static std::string plan() { return (dir_ / "link.plan.json").string(); }
  static std::string blob() { return (dir_ / "link.mqt").string(); }

  // The bad-input contract: exit 2, one line on stderr saying `what`, nothing on stdout.
  static void expect_bad_input(const Outcome& r, const std::string& what) {
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  }

  static inline fs::path dir_;
};

// ------------------------------------------------------------------ durations

// The grid verify evaluates on, as its JSON report states it (seconds).
double verify_period(const Outcome& r) {
  EXPECT_EQ(r.status, 0) << r.err;
  return nlohmann::json::parse(r.out).at("numeric").at("period").get<double>();
}

TEST_F(Convention, EveryUnitOfADurationMeansTheSameGrid) {
  for (const char* period : {"2ms", "2000us", "0.002s", "2000000ns", "2 ms"}) {
    const Outcome r = run("verify " + blob() + " -q --json --period '" + period + "'");
    EXPECT_DOUBLE_EQ(verify_period(r), 0.002) << period;
  }
  EXPECT_DOUBLE_EQ(verify_period(run("verify " + blob() + " -q --json")), 0.001);  // the default, 1ms
}

TEST_F(Convention, APeriodOrTimeoutWithoutItsUnitIsRefusedNotGuessed) {
  // verify --period 0.1 was 0.1 ms, run --period 1 was refused: read as seconds, either
  // would be a grid or a controller a thousand times slower.
  expect_bad_input(run("verify " + blob() + " --period 0.1"),
                   "--period: '0.1' has no unit; write 0.1ms or 0.1s (a period or time-out carries its unit)");
  expect_bad_input(run("run " + blob() + " --iface none --period 1"), "--period: '1' has no unit");
  expect_bad_input(run("run " + blob() + " --iface none --startup-timeout 5"), "--startup-timeout: '5' has no unit");
  expect_bad_input(run("drive-sim --heartbeat 100 --iface none"), "--heartbeat: '100' has no unit");
  expect_bad_input(run("drive-sim --idle-timeout 20 --iface none"), "--idle-timeout: '20' has no unit");
}

TEST_F(Convention, RunAndVerifyReadPeriodsWithTheSameParser) {
  // run refuses a bad period before it opens the bus: the same words as verify's.
  const Outcome verify = run("verify " + blob() + " --period 1xs");
  const Outcome run_ = run("run " + blob() + " --iface none --period 1xs");
  expect_bad_input(verify, "--period: '1xs' is not a duration (e.g. 1ms, 250us, 0.001s)");
  expect_bad_input(run_, "--period: '1xs' is not a duration (e.g. 1ms, 250us, 0.001s)");
  EXPECT_EQ(verify.err, run_.err);
  expect_bad_input(run("run " + blob() + " --iface none --period 0.5ns"), "not a whole number of nanoseconds");
  expect_bad_input(run("verify " + blob() + " --period 1e19s"), "--period: '1e19s' is longer than 10^6 s");
  expect_bad_input(run("verify " + blob() + " --period -1ms"), "--period: '-1ms': must be a positive duration");
}

TEST_F(Convention, TotalTimeTakesADurationABareNumberBeingSeconds) {
  const Outcome bare = run("plan " + link_task() + " -q --starts 1 --total-time 7.5");
  const Outcome ms = run("plan " + link_task() + " -q --starts 1 --total-time 7500ms");
  ASSERT_EQ(bare.status, 0) << bare.err;
  ASSERT_EQ(ms.status, 0) << ms.err;
  nlohmann::json a = nlohmann::json::parse(bare.out);
  nlohmann::json b = nlohmann::json::parse(ms.out);
  a["solver"].erase("seconds");  // the one field that is a stopwatch
  b["solver"].erase("seconds");
  EXPECT_EQ(a, b);
  EXPECT_NEAR(nlohmann::json::parse(bare.out).at("T").get<double>(), 7.5, 1e-9);
  expect_bad_input(run("plan " + link_task() + " --total-time 7.5min"), "--total-time: '7.5min' is not a duration");
  expect_bad_input(run("compare " + link_task() + " --total-time 0"), "--total-time: '0': must be a positive duration");
  // --intervals: the same reading, per value.
  const Outcome seconds = run("analyze " + link_task() + " --json --intervals 2,2.5,2,2");
  ASSERT_EQ(seconds.status, 0) << seconds.err;
  EXPECT_EQ(run("analyze " + link_task() + " --json --intervals 2s,2500ms,2000000us,2").out, seconds.out);
  expect_bad_input(run("analyze " + link_task() + " --intervals 2,2,2x,2"), "--intervals: '2x' is not a duration");
}

// ------------------------------------------------------------------ rates

TEST_F(Convention, EveryUnitOfARateMeansTheSameSamples) {
  const Outcome hz = run("sample " + plan() + " --rate 250");
  ASSERT_EQ(hz.status, 0) << hz.err;
  for (const char* rate : {"250Hz", "0.25kHz", "250 Hz"})
    EXPECT_EQ(run("sample " + plan() + " --rate '" + rate + "'").out, hz.out) << rate;
  EXPECT_EQ(run("sample " + plan()).out, run("sample " + plan() + " --rate 1kHz").out);  // the default
  const Outcome ros = run("export " + plan() + " --format ros-yaml --rate 0.1kHz -o " + (dir_ / "a.yaml").string());
  ASSERT_EQ(run("export " + plan() + " --format ros-yaml --rate 100 -o " + (dir_ / "b.yaml").string()).status, 0);
  ASSERT_EQ(ros.status, 0) << ros.err;
  EXPECT_EQ(slurp(dir_ / "a.yaml"), slurp(dir_ / "b.yaml"));
  expect_bad_input(run("sample " + plan() + " --rate 1kHzz"),
                   "--rate: '1kHzz' is not a rate (e.g. 1kHz, 100Hz; a bare number is Hz)");
  expect_bad_input(run("export " + plan() + " --format ros-yaml --rate 1ms -o x.yaml"), "--rate: '1ms' is not a rate");
}

// ------------------------------------------------------------------ input kinds

TEST_F(Convention, AFileOfTheWrongKindIsNamedForWhatItIs) {
  expect_bad_input(run("plan " + plan()), ": this is a PLAN.json; `mqrbf plan` takes a task (YAML)");
  expect_bad_input(run("plan " + blob()), "link.mqt: this is a trajectory blob; `mqrbf plan` takes a task (YAML)");
  expect_bad_input(run("export " + link_task() + " -o x.mqt"),
                   "single_link_limits.yaml: this is a task (YAML); `mqrbf export` takes a PLAN.json");
  expect_bad_input(run("plot " + blob() + " -o x.png"), "this is a trajectory blob; `mqrbf plot` takes a PLAN.json");
  expect_bad_input(run("sample " + link_task()),
                   "this is a task (YAML); `mqrbf sample` takes a PLAN.json or a trajectory blob");
  expect_bad_input(run("verify " + link_task()), "`mqrbf verify` takes a PLAN.json or a trajectory blob");
  expect_bad_input(run("verify " + plan() + " --limits " + blob()),
                   "this is a trajectory blob; `mqrbf verify --limits` takes a task (YAML)");
  expect_bad_input(run("verify " + blob() + " --plan " + link_task()), "`mqrbf verify --plan` takes a PLAN.json");
  expect_bad_input(run("inspect " + plan()), "this is a PLAN.json; `mqrbf inspect` takes a trajectory blob");
  expect_bad_input(run("run " + plan() + " --iface none"), "`mqrbf run` takes a trajectory blob");
  expect_bad_input(run("analyze " + blob()), "`mqrbf analyze` takes a task (YAML)");
  expect_bad_input(run("plan " + link_task() + " --front " + plan() + " --front-time 8"),
                   "this is a PLAN.json; `mqrbf plan --front` takes a Pareto front (CSV)");
  const std::string bus = std::string(MQRBF_SOURCE_DIR) + "/examples/bus/puma560-fd.yaml";
  expect_bad_input(run("plan " + bus),
                   "puma560-fd.yaml: this is a bus configuration (YAML); `mqrbf plan` takes a task (YAML)");
  expect_bad_input(run("run " + blob() + " --iface none --bus " + plan()),
                   "this is a PLAN.json; `mqrbf run --bus` takes a bus configuration (YAML)");
  const fs::path front = dir_ / "front.csv";
  std::ofstream(front) << "T,JM,h_1\n1,2,3\n";
  expect_bad_input(run("export " + front.string() + " -o x.mqt"), "this is a Pareto front (CSV); `mqrbf export`");
}

TEST_F(Convention, AFileOfNoKnownKindGetsItsParsersWords) {
  const fs::path other = dir_ / "other.txt";
  std::ofstream(other) << "hello: world\n";
  expect_bad_input(run("export " + other.string() + " -o x.mqt"), "other.txt: invalid JSON");
}

// ------------------------------------------------------------------ output paths

TEST_F(Convention, AnUnwritableOutputIsRefusedBeforeAnyWork) {
  // Nothing but the one line: no solver summary, so nothing was optimised first.
  const Outcome r = run("plan " + link_task() + " --total-time 7.5 -o /nonexistent/dir/x.json");
  expect_bad_input(r, "/nonexistent/dir/x.json: cannot write file (No such file or directory)");
  const fs::path file = dir_ / "a-file";
  std::ofstream(file) << "x";
  expect_bad_input(run("sample " + plan() + " -o " + (file / "x.csv").string()), "cannot write file (Not a directory)");
  expect_bad_input(run("export " + plan() + " -o " + dir_.string()), "refusing to write over it");
  expect_bad_input(run("pareto " + link_task() + " -q -o /nonexistent/front.csv"),
                   "/nonexistent/front.csv: cannot write");
  expect_bad_input(run("pareto " + link_task() + " -q --plot /nonexistent/front.png"),
                   "/nonexistent/front.png: cannot write");
  expect_bad_input(run("plot " + plan() + " -o /nonexistent/x.svg"), "/nonexistent/x.svg: cannot write");
  EXPECT_EQ(run("sample " + plan() + " -o /dev/null").status, 0);  // a device is written directly
}

// ------------------------------------------------------------------ what was done

TEST_F(Convention, PlanFromAFrontSaysWhichPointItTook) {
  const fs::path front = dir_ / "link-front.csv";
  ASSERT_EQ(run("pareto " + link_task() + " -q --population 8 --generations 3 -o " + front.string()).status, 0);
  const Outcome r = run("plan " + link_task() + " --front " + front.string() + " --front-time 8s");
  ASSERT_EQ(r.status, 0) << r.err;
  // The point whose T is nearest 8 s, found here independently from the CSV.
  const std::vector<std::vector<std::string>> rows = mqrbf::testing::read_csv(slurp(front));
  std::size_t nearest = 1;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (std::abs(std::stod(rows[i][0]) - 8.0) < std::abs(std::stod(rows[nearest][0]) - 8.0)) nearest = i;
  }
  const std::string said =
      "mqrbf: --front: point " + std::to_string(nearest) + " of " + std::to_string(rows.size() - 1);
  EXPECT_EQ(r.err.rfind(said, 0), 0u) << r.err;
  EXPECT_NE(r.err.find("no optimisation"), std::string::npos) << r.err;
  const nlohmann::json plan = nlohmann::json::parse(r.out);
  EXPECT_NEAR(plan.at("T").get<double>(), std::stod(rows[nearest][0]), 1e-6);
  EXPECT_NEAR(plan.at("solver").at("objective").get<double>(), std::stod(rows[nearest][1]),
              1e-6 * std::stod(rows[nearest][1]));
}

TEST_F(Convention, PlanAsGivenSaysWhatItDid) {
  const Outcome r = run("plan " + link_task() + " --as-given");
  ASSERT_EQ(r.status, 0) << r.err;
  // The task's own intervals: 4 x 2 s (tests/target/single_link_limits.yaml).
  EXPECT_EQ(r.err.rfind("mqrbf: --as-given: the task's intervals and sigma, no optimisation; T = 8 s, JM = ", 0), 0u)
      << r.err;
  EXPECT_NE(r.err.find("mqrbf: binding limit: 'q' "), std::string::npos) << r.err;
  EXPECT_TRUE(run("plan " + link_task() + " --as-given -q").err.empty());
}

TEST_F(Convention, InfeasibleAtAFixedTimeSaysTheShortestFeasibleOne) {
  const Outcome r = run("plan " + link_task() + " --total-time 1 --starts 1");
  EXPECT_EQ(r.status, 1) << r.err;
  const std::string said = "the shortest T found within every limit is ";
  const std::size_t at = r.err.find(said);
  ASSERT_NE(at, std::string::npos) << r.err;
  // Independent truth: the minimum-time plan is that long and meets every limit.
  const double shortest = std::stod(r.err.substr(at + said.size()));
  const Outcome fastest = run("plan " + link_task() + " -q --starts 1 --min-time");
  ASSERT_EQ(fastest.status, 0) << fastest.err;
  EXPECT_NEAR(nlohmann::json::parse(fastest.out).at("T").get<double>(), shortest, 1e-5 * shortest);
  EXPECT_GT(shortest, 1.0);
}

TEST_F(Convention, ASeedThatWouldChangeNothingIsRefused) {
  for (const char* mode : {"--as-given", "--starts 1 --total-time 9"}) {
    expect_bad_input(run("plan " + link_task() + " --seed 3 " + mode), "--seed: draws the random starts");
  }
  const Outcome two = run("plan " + link_task() + " -q --starts 2 --seed 3 --total-time 9");
  EXPECT_EQ(two.status, 0) << two.err;
}

TEST_F(Convention, TheTopLevelHelpListsEveryExitStatus) {
  const Outcome r = run("--help");
  ASSERT_EQ(r.status, 0);
  for (const char* status : {"0 ok", "1 valid input but no acceptable result", "2 bad input", "3 stopped by a fault",
                             "4 the drives did not start"}) {
    EXPECT_NE(r.out.find(status), std::string::npos) << status;
  }
}

// ------------------------------------------------------------------ -o and --help

TEST_F(Convention, ExportAndPlotWithoutOutputWriteToStdout) {
  const fs::path file = dir_ / "o.mqt";
  ASSERT_EQ(run("export " + plan() + " --scalar double -o " + file.string()).status, 0);
  const Outcome piped = run("export " + plan() + " --scalar double");
  ASSERT_EQ(piped.status, 0) << piped.err;
  EXPECT_EQ(piped.out, slurp(file));  // the blob itself; what export says goes to stderr
  EXPECT_EQ(piped.err.rfind("wrote stdout (blob, ", 0), 0u) << piped.err;
  const Outcome png = run("plot " + plan());
  ASSERT_EQ(png.status, 0) << png.err;
  EXPECT_EQ(png.out.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const Outcome svg = run("plot " + plan() + " --format svg");
  ASSERT_EQ(svg.status, 0) << svg.err;
  EXPECT_NE(svg.out.find("<svg"), std::string::npos);
  EXPECT_NE(svg.out.find("</svg>"), std::string::npos);
  expect_bad_input(run("plot " + plan() + " --format svg -o x.png"), "--format: svg, but -o names a .png file");
}

TEST_F(Convention, BinaryOutputIsRefusedOnATerminal) {
  // `script` gives the command a terminal for stdout.
  for (const std::string& command : {"export " + plan() + " --scalar double", "plot " + plan()}) {
    const Outcome r = run_command("script -qec '" + std::string(MQRBF_TOOL) + " " + command + "' /dev/null", dir_);
    EXPECT_EQ(r.status, 2) << command << ": " << r.out;
    EXPECT_NE(r.out.find("is binary and stdout is a terminal"), std::string::npos) << r.out;
  }
}

TEST_F(Convention, EveryHelpShowsDefaultsOneWay) {
  const std::string commands[] = {"analyze", "plan",   "pareto", "compare", "export",   "inspect",
                                  "verify",  "sample", "plot",   "run",     "drive-sim"};
  for (const std::string& command : commands) {
    const Outcome r = run(command + " --help");
    ASSERT_EQ(r.status, 0) << command;
    for (const char* other_way : {"TEXT=", "FLOAT=", "INT=", "UINT=", "{false}", "(default 1", "(default 4"}) {
      EXPECT_EQ(r.out.find(other_way), std::string::npos) << command << " --help shows a default as " << other_way;
    }
  }
  const std::string plan_help = run("plan --help").out;
  EXPECT_NE(plan_help.find("best feasible end wins (default: 4)"), std::string::npos) << plan_help;
  EXPECT_NE(plan_help.find("SLSQP evaluation budget (default: "), std::string::npos) << plan_help;
  EXPECT_NE(run("run --help").out.find("(default: 1000)"), std::string::npos);
  EXPECT_NE(run("sample --help").out.find("(default: 1kHz)"), std::string::npos);
  // Durations and rates are named for what they take, not TEXT.
  EXPECT_NE(run("verify --help").out.find("--period DURATION"), std::string::npos);
  EXPECT_NE(run("run --help").out.find("--startup-timeout DURATION"), std::string::npos);
  EXPECT_NE(run("sample --help").out.find("--rate RATE"), std::string::npos);
}

}  // namespace
