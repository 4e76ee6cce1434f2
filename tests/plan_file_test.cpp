// PLAN.json round trip, and a third party's reading of it: the contract says the
// position is Σ weight · φ^(order)(t − center); evaluate exactly that from the parsed JSON.
#include "mqrbf/planner/plan_file.hpp"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::build;
using mqrbf::testing::load_example;

Plan puma_plan(Form form) {
  Task task = load_example("puma560.yaml");
  task.interpolation.form = form;
  return make_plan(task, build(task));
}

TEST(PlanFile, RoundTripKeepsTheTrajectoryBitForBit) {
  for (Form form : {Form::hermite, Form::paper}) {
    const Plan plan = puma_plan(form);
    const Result<Plan> parsed = parse_plan(plan_to_json(plan), "puma.plan.json");
    ASSERT_TRUE(parsed.ok()) << parsed.error().message;
    ASSERT_EQ(parsed->trajectory.joint_count(), 6);
    EXPECT_EQ(parsed->trajectory.form, form);
    ASSERT_TRUE(parsed->limits.has_value());
    EXPECT_EQ(parsed->limits->jerk, plan.limits->jerk);
    for (double t : {0.0, 1.234, 4.5, 9.0971}) {
      for (int j = 0; j < 6; ++j) {
        for (int k = 0; k <= 3; ++k) {
          EXPECT_EQ(parsed->trajectory.derivative(j, k, t), plan.trajectory.derivative(j, k, t));
        }
      }
    }
    EXPECT_NEAR(parsed->metrics.jerk_index, plan.metrics.jerk_index, 1e-12);
  }
}

// A reader that knows only the documented formula and the MQ kernel.
TEST(PlanFile, ThirdPartyEvaluationFromTheDocumentedFormula) {
  const Plan plan = puma_plan(Form::hermite);
  const nlohmann::json json = nlohmann::json::parse(plan_to_json(plan));
  const auto mq_derivative = [](int order, double r, double sigma) {
    const double u = r * r + sigma * sigma;
    switch (order) {
      case 0: return std::sqrt(u);
      case 1: return r / std::sqrt(u);
      case 2: return sigma * sigma / std::pow(u, 1.5);
      case 3: return -3 * sigma * sigma * r / std::pow(u, 2.5);
    }
    return std::nan("");
  };
  const double t = 2.5;
  for (std::size_t j = 0; j < 6; ++j) {
    const auto& joint = json["joints"][j];
    double q = 0;
    for (const auto& term : joint["basis"]) {
      q += term["weight"].get<double>() *
           mq_derivative(term["order"].get<int>(), t - term["center"].get<double>(), joint["sigma"].get<double>());
    }
    EXPECT_NEAR(q, plan.trajectory.derivative(static_cast<int>(j), 0, t), 1e-9);
  }
  EXPECT_EQ(json["knots"].size(), 4u);
  EXPECT_NEAR(json["metrics"]["JM"].get<double>(), plan.metrics.jerk_index, 1e-12);
}

TEST(PlanFile, RejectsBadPlansNamingTheField) {
  const std::string good = plan_to_json(puma_plan(Form::hermite));
  const auto mutated = [&](const std::function<void(nlohmann::json&)>& change) {
    nlohmann::json json = nlohmann::json::parse(good);
    change(json);
    return parse_plan(json.dump(), "p.json");
  };
  const auto expect_error = [](const Result<Plan>& result, const std::string& mention) {
    ASSERT_FALSE(result.ok());
    EXPECT_EQ(result.error().message.rfind("p.json: ", 0), 0u) << result.error().message;
    EXPECT_NE(result.error().message.find(mention), std::string::npos) << result.error().message;
  };
  expect_error(parse_plan("{not json", "p.json"), "invalid JSON");
  expect_error(mutated([](auto& j) { j.erase("kernel"); }), "kernel: missing");
  expect_error(mutated([](auto& j) { j["kernel"] = "spline"; }), "kernel");
  expect_error(mutated([](auto& j) { j["units"] = "grad"; }), "units");
  expect_error(mutated([](auto& j) { j["knots"][2] = 1.0; }), "knots[2]");
  expect_error(mutated([](auto& j) { j["T"] = 3.0; }), "T");
  expect_error(mutated([](auto& j) { j["joints"][1]["sigma"] = -1.0; }), "joints[1].sigma");
  expect_error(mutated([](auto& j) { j["joints"][0]["basis"][5]["order"] = 4; }), "joints[0].basis[5].order");
  expect_error(mutated([](auto& j) { j["joints"][0]["basis"][1]["weight"] = "x"; }), "joints[0].basis[1].weight");
  expect_error(mutated([](auto& j) { j["limits"]["jerk"].erase(0); }), "limits.jerk");
  // Issue 12: the reader's hard limits, each named.
  expect_error(mutated([](auto& j) { j["joints"][0]["basis"][0]["weight"] = 1e101; }),
               "joints[0].basis[0].weight: 1e+101 is beyond 1e+100, the limit of a plan");
  expect_error(mutated([](auto& j) { j["joints"][0]["basis"][0]["center"] = 2e7; }), "beyond 1e+07");
  expect_error(mutated([](auto& j) { j["joints"][0]["sigma"] = 1e-7; }), "joints[0].sigma: must be at least 1e-06 s");
  expect_error(mutated([](auto& j) { j["joints"][1]["name"] = j["joints"][0]["name"]; }),
               "joints[1].name: duplicate joint name 'q1'");
  expect_error(parse_plan("{\"weight\": 1e999}", "p.json"), "invalid JSON");
  expect_error(parse_plan(std::string(40, '[') + std::string(40, ']'), "p.json"), "nested deeper than 32 levels");
}

// Per-joint end conditions are kept per joint (a JSON list); a single value for every
// joint is written as a number, as plans before per-joint ends were, and such a plan,
// with numbers, still reads.
TEST(PlanFile, EndConditionsPerJointRoundTripAndOldPlansStillRead) {
  Task task = load_example("puma560.yaml");
  task.boundary.start.velocity = std::vector<double>{20.0, -15.0, 10.0, 0.0, -25.0, 5.0};
  task.boundary.end.jerk.reset();
  const Plan plan = make_plan(task, build(task));
  const nlohmann::json json = nlohmann::json::parse(plan_to_json(plan));
  EXPECT_EQ(json["boundary"]["start"]["velocity"], nlohmann::json::parse("[20, -15, 10, 0, -25, 5]"));
  EXPECT_EQ(json["boundary"]["start"]["acceleration"], 0.0);
  EXPECT_TRUE(json["boundary"]["end"]["jerk"].is_null());
  const Result<Plan> parsed = parse_plan(json.dump(), "p.json");
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  ASSERT_TRUE(parsed->boundary && parsed->boundary->start.velocity);
  EXPECT_EQ(parsed->boundary->start.velocity->values(), (std::vector<double>{20.0, -15.0, 10.0, 0.0, -25.0, 5.0}));
  EXPECT_TRUE(parsed->boundary->start.acceleration->is_single());
  EXPECT_FALSE(parsed->boundary->end.jerk);

  nlohmann::json wrong = json;
  wrong["boundary"]["start"]["velocity"].erase(0);
  const Result<Plan> short_list = parse_plan(wrong.dump(), "p.json");
  ASSERT_FALSE(short_list.ok());
  EXPECT_NE(short_list.error().message.find("boundary.start.velocity: expected 6 values (one per joint), got 5"),
            std::string::npos)
      << short_list.error().message;
  wrong = json;
  wrong["boundary"]["end"]["velocity"] = "fast";
  const Result<Plan> text = parse_plan(wrong.dump(), "p.json");
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().message.find("boundary.end.velocity"), std::string::npos) << text.error().message;
}

TEST(PlanFile, NestingUpToTheLimitParses) {
  // 32 levels are read (and then refused for what they hold, not for their depth).
  const Result<Plan> deep = parse_plan("{\"name\": " + std::string(31, '[') + std::string(31, ']') + "}", "p.json");
  ASSERT_FALSE(deep.ok());
  EXPECT_EQ(deep.error().message.find("nested"), std::string::npos) << deep.error().message;
}

TEST(PlanFile, DuplicateKeysAreRefusedWhereTheyAre) {
  const std::string good = plan_to_json(puma_plan(Form::hermite));
  std::string twice = good;
  twice.insert(twice.rfind('}'), ", \"limits\": {}");
  const Result<Plan> root = parse_plan(twice, "p.json");
  ASSERT_FALSE(root.ok());
  EXPECT_EQ(root.error().message, "p.json: limits: duplicate key");
  std::string inner = good;
  inner.insert(inner.find("\"sigma\"", inner.find("\"joints\"")), "\"sigma\": 3, ");
  const Result<Plan> joint = parse_plan(inner, "p.json");
  ASSERT_FALSE(joint.ok());
  EXPECT_EQ(joint.error().message, "p.json: joints[0].sigma: duplicate key");
  // The same key in two objects is no duplicate.
  EXPECT_TRUE(parse_plan(good, "p.json").ok());
}

TEST(PlanFile, CountsBeyondTheLimitsAreRefusedBeforeTheListsAreRead) {
  nlohmann::json json = nlohmann::json::parse(plan_to_json(puma_plan(Form::hermite)));
  json["knots"] = nlohmann::json::array();
  for (std::size_t i = 0; i <= kMaxPlanKnots; ++i) json["knots"].push_back(static_cast<double>(i));
  const Result<Plan> plan = parse_plan(json.dump(), "p.json");
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().message, "p.json: knots: 257 knots; at most 256 are supported");
}

TEST(PlanFile, AMalformedSolverReportIsShownAsZeroNotConverted) {
  nlohmann::json json = nlohmann::json::parse(plan_to_json(puma_plan(Form::hermite)));
  json["solver"]["iterations"] = 1e300;
  json["solver"]["evaluations"] = -3;
  json["solver"]["seconds"] = "soon";
  const Result<Plan> plan = parse_plan(json.dump(), "p.json");
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_EQ(plan->solver.iterations, 0);
  EXPECT_EQ(plan->solver.evaluations, 0);
  EXPECT_EQ(plan->solver.seconds, 0.0);
}

}  // namespace
}  // namespace mqrbf::planner
