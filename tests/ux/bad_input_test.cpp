// Bad input never crashes, hangs or passes as safe (issue 12): each class of failure
// found by mutating inputs, special files and output paths has a case here, run as a
// user runs the tool. The contract checked: exit 2 (bad input) or 1 (not safe), one
// line on stderr naming the file, nothing on stdout, the -o file untouched, no
// temporary file left.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "tool_suite.hpp"
#include "mqrbf/blob.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/files.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/task.hpp"

namespace {

namespace fs = std::filesystem;

using mqrbf::testing::Outcome;
using mqrbf::testing::run_command;
using mqrbf::testing::slurp;

class BadInput : public mqrbf::testing::ToolSuite<BadInput> {
 public:
  static constexpr const char* kName = "bad_input";

 protected:
  // Whatever a test did, the tool left no temporary file in the directory it wrote to.
  void TearDown() override {
    for (const fs::directory_entry& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      EXPECT_FALSE(name.starts_with(".") || name.find(".tmp") != std::string::npos) << "left behind: " << name;
    }
  }

  // The bad-input contract: this exit status, one line on stderr that names the file
  // and says `what`, nothing on stdout.
  static void expect_refused(const Outcome& r, int status, const std::string& file, const std::string& what) {
    EXPECT_EQ(r.status, status) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  }
};

std::string task_text(const std::string& limits_velocity, const std::string& joints = "[a]") {
  return "units: deg\njoints: " + joints + "\nlimits: {velocity: [" + limits_velocity +
         "], acceleration: [100], jerk: [100]}\nwaypoints: [[0], [10], [5]]\n";
}

// ------------------------------------------------------------------ output paths

TEST_F(BadInput, OutputThroughASymlinkWritesItsTargetAndKeepsTheLink) {
  const fs::path target = write("target.json", "old");
  fs::create_symlink("target.json", dir_ / "link.json");
  const Outcome r = run("plan " + example("single_link.yaml") + " --as-given -q -o link.json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.json"));
  EXPECT_NE(slurp(target).find("\"knots\""), std::string::npos);
}

TEST_F(BadInput, OutputThroughADanglingSymlinkCreatesItsTarget) {
  fs::create_directories(dir_ / "sub");
  fs::create_symlink("sub/new.json", dir_ / "link.json");
  const Outcome r = run("plan " + example("single_link.yaml") + " --as-given -q -o link.json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.json"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "sub/new.json"));
  for (const fs::directory_entry& entry : fs::directory_iterator(dir_ / "sub")) {
    EXPECT_EQ(entry.path().filename(), "new.json");
  }
}

TEST_F(BadInput, OutputToADirectoryIsRefusedAndLeavesItAsItWas) {
  fs::create_directories(dir_ / "out");
  const Outcome r = run("plan " + example("single_link.yaml") + " --as-given -q -o out");
  expect_refused(r, 2, "out", "is a directory");
  EXPECT_TRUE(fs::is_empty(dir_ / "out"));
}

TEST_F(BadInput, OutputToACharacterDeviceIsWrittenDirectlyAndTheDeviceStays) {
  const Outcome r = run("plan " + example("single_link.yaml") + " --as-given -q -o /dev/null");
  ASSERT_EQ(r.status, 0) << r.err;
  struct stat info {};
  ASSERT_EQ(::stat("/dev/null", &info), 0);
  EXPECT_TRUE(S_ISCHR(info.st_mode));
  const Outcome out = run("plan " + example("single_link.yaml") + " --as-given -q -o /dev/stdout");
  ASSERT_EQ(out.status, 0) << out.err;
  EXPECT_NE(out.out.find("\"knots\""), std::string::npos);
}

TEST_F(BadInput, OutputToAFifoIsWrittenDirectly) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const Outcome r = run_command("cd " + dir_.string() + " && { cat pipe > from-pipe & " + MQRBF_TOOL + " plan " +
                                    example("single_link.yaml") + " --as-given -q -o pipe; wait; }",
                                dir_);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(dir_ / "from-pipe").find("\"knots\""), std::string::npos);
  fs::remove(fifo);
}

TEST_F(BadInput, OutputReplacingAFileKeepsItsPermissions) {
  const fs::path target = write("plan.json", "old");
  fs::permissions(target, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  const Outcome r = run("plan " + example("single_link.yaml") + " --as-given -q -o plan.json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(fs::status(target).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
}

TEST_F(BadInput, OutputInAMissingDirectoryFailsAndCreatesNothing) {
  const Outcome r = run("plan " + example("single_link.yaml") + " --as-given -q -o no/such/plan.json");
  expect_refused(r, 2, "no/such/plan.json", "cannot write file");
  EXPECT_FALSE(fs::exists(dir_ / "no"));
}

TEST_F(BadInput, BadInputLeavesTheOutputFileUntouched) {
  const fs::path output = write("plan.json", "keep me");
  const auto before = fs::last_write_time(output);
  const fs::path task = write("bad.yaml", task_text("\"12\""));
  expect_refused(run("plan bad.yaml --as-given -q -o plan.json"), 2, "bad.yaml", "limits.velocity[0]");
  EXPECT_EQ(slurp(output), "keep me");
  EXPECT_EQ(fs::last_write_time(output), before);
}

// ------------------------------------------------------------------ input files

TEST_F(BadInput, ADirectoryAsInputIsNamedAsOne) {
  fs::create_directories(dir_ / "adir");
  expect_refused(run("inspect adir"), 2, "adir", "is a directory");
  expect_refused(run("verify adir"), 2, "adir", "is a directory");
  expect_refused(run("analyze adir"), 2, "adir", "is a directory");
}

TEST_F(BadInput, ProcSelfMemIsAReadErrorNotACrash) {
  expect_refused(run("inspect /proc/self/mem"), 2, "/proc/self/mem", "cannot read file");
  expect_refused(run("verify /proc/self/mem"), 2, "/proc/self/mem", "cannot read file");
}

TEST_F(BadInput, AnEndlessInputStopsAtTheSizeLimit) {
  expect_refused(run("analyze /dev/zero"), 2, "/dev/zero", "larger than 1 MiB");
  expect_refused(run("verify /dev/zero"), 2, "/dev/zero", "larger than 1 MiB");
}

TEST_F(BadInput, AnInputFromAPipeIsRead) {
  const Outcome r = run_command("cd " + dir_.string() + " && " + MQRBF_TOOL + " analyze /dev/stdin < " +
                                    example("single_link.yaml"),
                                dir_);
  EXPECT_EQ(r.status, 0) << r.err;
}

// ------------------------------------------------------------------ task files

TEST_F(BadInput, AQuotedNumberIsNotANumber) {
  write("quoted.yaml", task_text("\"12\""));
  expect_refused(run("analyze quoted.yaml"), 2, "quoted.yaml:3", "limits.velocity[0]: expected a number, got '12'");
  write("single.yaml", task_text("'100'"));
  expect_refused(run("analyze single.yaml"), 2, "single.yaml:3", "expected a number");
}

TEST_F(BadInput, DuplicateJointNamesAreRefused) {
  write("dup.yaml", "units: deg\njoints: [a, a]\nwaypoints: [[0, 0], [1, 1]]\n");
  expect_refused(run("analyze dup.yaml"), 2, "dup.yaml", "duplicate joint name 'a'");
}

TEST_F(BadInput, ANewlineInAJointNameStaysOnTheErrorLine) {
  write("nl.yaml", "units: deg\njoints: [\"a\\nb\", \"a\\nb\"]\nwaypoints: [[0, 0], [1, 1]]\n");
  expect_refused(run("analyze nl.yaml"), 2, "nl.yaml", "duplicate joint name 'a\\nb'");
}

TEST_F(BadInput, TooManyWaypointsAreRefusedNamingTheLimit) {
  std::string text = "units: deg\njoints: [a]\nwaypoints:\n";
  for (int i = 0; i < 50'000; ++i) text += "  - [1]\n";
  write("long.yaml", text);
  expect_refused(run("analyze long.yaml"), 2, "long.yaml", "50000 waypoints; at most 256");
}

TEST_F(BadInput, TooManyJointsAreRefusedNamingTheLimit) {
  std::string joints = "[j0";
  for (int i = 1; i < 1000; ++i) joints += ", j" + std::to_string(i);
  write("wide.yaml", "units: deg\njoints: " + joints + "]\nwaypoints: [[0], [1]]\n");
  expect_refused(run("analyze wide.yaml"), 2, "wide.yaml", "1000 joints; at most 64");
}

TEST_F(BadInput, DeeplyNestedYamlIsAnErrorNotAStackOverflow) {
  write("deep.yaml", std::string(100'000, '['));
  expect_refused(run("analyze deep.yaml"), 2, "deep.yaml", "invalid YAML");
}

// ------------------------------------------------------------------ PLAN.json

TEST_F(BadInput, AWeightOrSigmaThatOverflowsADoubleIsRefused) {
  std::string text = slurp(plan());
  const std::size_t at = text.find("\"weight\": ");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::strlen("\"weight\": "), "\"weight\": 1e999, \"w\": ");
  write("inf.json", text);
  expect_refused(run("verify inf.json"), 2, "inf.json", "invalid JSON");
  std::string sigma = slurp(plan());
  sigma.replace(sigma.find("\"sigma\": "), std::strlen("\"sigma\": "), "\"sigma\": 1e999, \"s\": ");
  write("sigma.json", sigma);
  expect_refused(run("export sigma.json -o out.mqt"), 2, "sigma.json", "invalid JSON");
  EXPECT_FALSE(fs::exists(dir_ / "out.mqt"));
}

TEST_F(BadInput, AHugeButFiniteWeightIsRefusedNamingTheLimit) {
  edited_plan("big.json", [](nlohmann::ordered_json& json) { json["joints"][0]["basis"][0]["weight"] = 1e300; });
  expect_refused(run("verify big.json"), 2, "big.json", "joints[0].basis[0].weight: 1e+300 is beyond 1e+100");
}

TEST_F(BadInput, DeeplyNestedJsonIsAnErrorNotAStackOverflow) {
  write("deep.json", std::string(100'000, '[') + std::string(100'000, ']'));
  expect_refused(run("verify deep.json"), 2, "deep.json", "nested deeper than 32 levels");
  write("deep-object.json", "{\"name\": " + std::string(50'000, '[') + std::string(50'000, ']') + "}");
  expect_refused(run("export deep-object.json -o out.mqt"), 2, "deep-object.json", "name[0][0]");
}

TEST_F(BadInput, DuplicateKeysInAPlanAreRefused) {
  std::string text = slurp(plan());
  // A second "limits" that would say "safe" where the first would not.
  const std::size_t end = text.rfind('}');
  text.insert(end, ", \"limits\": {\"velocity\": [1e9, 1e9, 1e9, 1e9, 1e9, 1e9], \"acceleration\": [1e9, 1e9, 1e9, "
                   "1e9, 1e9, 1e9], \"jerk\": [1e9, 1e9, 1e9, 1e9, 1e9, 1e9]}");
  write("twice.json", text);
  expect_refused(run("verify twice.json"), 2, "twice.json", "limits: duplicate key");
  edited_plan("joint-key.json", [](nlohmann::ordered_json&) {});
  std::string inner = slurp(dir_ / "joint-key.json");
  inner.replace(inner.find("\"sigma\": "), std::strlen("\"sigma\": "), "\"sigma\": 2, \"sigma\": ");
  write("joint-key.json", inner);
  expect_refused(run("verify joint-key.json"), 2, "joint-key.json", "joints[0].sigma: duplicate key");
}

TEST_F(BadInput, DuplicateJointNamesInAPlanAreRefused) {
  edited_plan("dup.json", [](nlohmann::ordered_json& json) { json["joints"][1]["name"] = json["joints"][0]["name"]; });
  expect_refused(run("verify dup.json"), 2, "dup.json", "joints[1].name: duplicate joint name");
}

TEST_F(BadInput, APlanOfFiftyThousandKnotsIsRefusedBeforeItIsRead) {
  std::string knots = "[0";
  for (int i = 1; i <= 50'000; ++i) knots += "," + std::to_string(i);
  write("knots.json", "{\"form\":\"hermite\",\"kernel\":\"mq\",\"units\":\"deg\",\"T\":50000,\"knots\":" + knots +
                          "],\"joints\":[{\"name\":\"a\",\"sigma\":1,\"basis\":[{\"center\":0,\"order\":0,\"weight\":1}]}]}");
  expect_refused(run("verify knots.json"), 2, "knots.json", "50001 knots; at most 256");
}

TEST_F(BadInput, APlanWhoseBasisMissesItsOwnWaypointsIsNotSafe) {
  // A centre moved: the trajectory no longer passes through the waypoints it records.
  // Checked against the task too (--limits), the plan's own record is part of the check.
  edited_plan("moved.json", [](nlohmann::ordered_json& json) {
    nlohmann::ordered_json& term = json["joints"][0]["basis"][1];
    term["center"] = term["center"].get<double>() + 0.5;
  });
  for (const std::string& extra : {std::string(), " --limits " + example("puma560.yaml")}) {
    const Outcome r = run("verify moved.json -q" + extra);
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("waypoints: 20 of 24 met"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("NOT SAFE TO RUN"), std::string::npos) << r.out;
  }
}

// ------------------------------------------------------------------ blobs

// A two-knot, one-joint blob; the test changes what it needs and encodes (CRC valid).
mqrbf::planner::BlobContents small_blob(mqrbf::planner::ScalarChoice scalar) {
  mqrbf::planner::BlobContents c;
  c.scalar = scalar;
  c.sigma = {1.0};
  c.knots = {0.0, 1.0};
  c.duration_ns = 1'000'000'000;
  c.orders = {0, 0};
  c.centers = {{0.0}, {1.0}};
  c.weights = {{1.0}, {-1.0}};
  return c;
}

mqrbf::StatusCode parse_code(const std::vector<std::byte>& bytes) {
  mqrbf::BlobView view;
  return mqrbf::parse_blob(bytes, view).code();
}

TEST(BlobRange, NumbersBeyondTheEvaluatorsRangeAreRefused) {
  using mqrbf::StatusCode;
  const mqrbf::planner::ScalarChoice f32{mqrbf::ScalarFormat::f32, 0};
  const mqrbf::planner::ScalarChoice f64{mqrbf::ScalarFormat::f64, 0};
  ASSERT_EQ(parse_code(*encode_blob(small_blob(f32))), StatusCode::ok);
  // Issue 12's float blob: σ = 3e38 is finite, σ² is not.
  auto c = small_blob(f32);
  c.sigma = {3e38};
  EXPECT_EQ(parse_code(*encode_blob(c)), StatusCode::out_of_range);
  c.sigma = {1e-7};  // below 2^-20 s
  EXPECT_EQ(parse_code(*encode_blob(c)), StatusCode::out_of_range);
  // ∞ − ∞ in double: two finite weights whose terms overflow.
  c = small_blob(f64);
  c.weights = {{1e308}, {-1e308}};
  EXPECT_EQ(parse_code(*encode_blob(c)), StatusCode::out_of_range);
  c = small_blob(f64);
  c.centers = {{0.0}, {1e300}};
  EXPECT_EQ(parse_code(*encode_blob(c)), StatusCode::out_of_range);
  c = small_blob(f64);
  c.limits = mqrbf::planner::Limits{{1e30}, {1.0}, {1.0}};
  EXPECT_EQ(parse_code(*encode_blob(c)), StatusCode::out_of_range);
  // Just inside: 2^24 s centres, 2^-20 s σ, 2^63 weights.
  c = small_blob(f64);
  c.centers = {{0.0}, {std::ldexp(1.0, 24) * 0.999}};
  c.sigma = {std::ldexp(1.0, -20)};
  c.weights = {{std::ldexp(1.0, 63)}, {1.0}};
  EXPECT_EQ(parse_code(*encode_blob(c)), StatusCode::ok);
  // Fixed point: a q31.32 σ of 2^-24 is below the bound, as in float.
  c = small_blob({mqrbf::ScalarFormat::q64, 32});
  c.sigma = {std::ldexp(1.0, -24)};
  EXPECT_EQ(parse_code(*encode_blob(c)), StatusCode::out_of_range);
}

TEST(BlobRange, ADurationBeyondTheLimitIsRefused) {
  auto c = small_blob({mqrbf::ScalarFormat::f64, 0});
  c.knots = {0.0, 2e6};
  c.centers = {{0.0}, {2e6}};
  c.duration_ns = 2'000'000'000'000'000;
  EXPECT_EQ(parse_code(*encode_blob(c)), mqrbf::StatusCode::out_of_range);
  c.knots = {0.0, 1e6};
  c.centers = {{0.0}, {1e6}};
  c.duration_ns = mqrbf::kMaxBlobDurationNs;
  EXPECT_EQ(parse_code(*encode_blob(c)), mqrbf::StatusCode::ok);
}

TEST_F(BadInput, BlobsBeyondTheRangeAreRefusedNamingIt) {
  auto c = small_blob({mqrbf::ScalarFormat::f32, 0});
  c.sigma = {3e38};
  write_bytes("sigma.mqt", *encode_blob(c));
  for (const std::string command : {"verify", "inspect", "sample"}) {
    expect_refused(run(command + " sigma.mqt"), 2, "sigma.mqt", "out_of_range");
  }
  expect_refused(run("verify sigma.mqt"), 2, "sigma.mqt", "sigma >= 2^-20 s");
}

TEST_F(BadInput, AGridTooLongToVerifyIsRefusedNotRunForHours) {
  auto c = small_blob({mqrbf::ScalarFormat::f64, 0});
  c.knots = {0.0, 1e6};
  c.centers = {{0.0}, {1e6}};
  c.duration_ns = mqrbf::kMaxBlobDurationNs;
  write_bytes("long.mqt", *encode_blob(c));
  expect_refused(run("verify long.mqt -q"), 2, "long.mqt", "at most 2097152 are verified");
  expect_refused(run("verify " + plan().string() + " --period 1e19s"), 2, "--period", "is longer than 10^6 s");
}

TEST_F(BadInput, AnEvaluationThatIsNotFiniteOnTheGridIsNotSafe) {
  // Within every range, yet the float evaluator overflows: a Gaussian of σ = 2^-20 s
  // has a sixth derivative of 15·σ^-6 = 2^124 at its centre, times a weight of 2^62.
  auto c = small_blob({mqrbf::ScalarFormat::f32, 0});
  c.kernel = mqrbf::KernelType::gaussian;
  c.sigma = {std::ldexp(1.0, -20)};
  c.orders = {3, 0};
  c.weights = {{std::ldexp(1.0, 62)}, {0.0}};
  c.limits = mqrbf::planner::Limits{{1e18}, {1e18}, {1e18}};
  write_bytes("nan.mqt", *encode_blob(c));
  const Outcome r = run("verify nan.mqt -q");
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("is not finite at t = 0 s"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("safe to run\n"), std::string::npos) << r.out;
  // Nothing that evaluates it passes a NaN on: not as CSV, not as a setpoint. The run
  // is refused before the bus is opened (there is no CAN here: the refusal comes first).
  expect_refused(run("sample nan.mqt"), 2, "nan.mqt", "evaluates to a non-finite velocity of joint 'q1' at t = 0 s");
  expect_refused(run("run nan.mqt --nodes 1"), 1, "nan.mqt", "is not finite at t = 0 s");
}

TEST_F(BadInput, ABlobBeyondItsOwnLimitsIsNotRun) {
  // The two-knot blob's velocity peaks far above 10⁻³ deg/s: verify says so, and run
  // gives the same verdict at its own period instead of streaming the setpoints.
  auto c = small_blob({mqrbf::ScalarFormat::f64, 0});
  c.limits = mqrbf::planner::Limits{{1e-3}, {1e3}, {1e3}};
  write_bytes("fast.mqt", *encode_blob(c));
  const Outcome verified = run("verify fast.mqt -q");
  EXPECT_EQ(verified.status, 1) << verified.out << verified.err;
  EXPECT_NE(verified.out.find("NOT SAFE TO RUN: joint 'q1' velocity peak"), std::string::npos) << verified.out;
  expect_refused(run("run fast.mqt --nodes 1 --period 2ms"), 1, "fast.mqt",
                 "not safe to run at this period: joint 'q1' velocity peak");
  c.limits = mqrbf::planner::Limits{{1e3}, {1e3}, {1e3}};
  write_bytes("slow.mqt", *encode_blob(c));
  // Within its limits, the same blob gets past the check to the bus, which is not here.
  const Outcome slow = run("run slow.mqt --nodes 1 --iface mqrbf-none0");
  EXPECT_NE(slow.err.find("--iface"), std::string::npos) << slow.err;
}

TEST(SafetyReport, ANonFiniteEvaluationIsTheFirstFailure) {
  mqrbf::planner::SafetyReport report;
  report.limits.push_back({.joint = 0, .order = 1, .peak = 1.0, .time = 0.0, .limit = 2.0});
  mqrbf::planner::VerifyReport numeric;
  numeric.non_finite_at = 0.25;
  EXPECT_FALSE(numeric.within_tolerance());
  report.numeric = numeric;
  EXPECT_NE(report.first_failure().find("not finite at t = 0.25 s"), std::string::npos) << report.first_failure();
}

}  // namespace
