// The NSGA-II front with the paper's settings (Fig. 4): its span, its monotonicity,
// the feasibility of every point, and the CSV it is exchanged in.
#include "mqrbf/planner/pareto.hpp"

#include <gtest/gtest.h>

#include "mqrbf/planner/analysis.hpp"
#include "test_support.hpp"

namespace mqrbf::planner {
namespace {

using mqrbf::testing::load_example;

TEST(Pareto, PaperSettingsSpanFigure4AndStayFeasible) {
  const Task task = load_example("puma560.yaml");
  const Result<std::vector<FrontPoint>> front = pareto_front(task);  // population 100, 80 generations
  ASSERT_TRUE(front.ok()) << front.error().message;
  ASSERT_GE(front->size(), 10u);
  EXPECT_LE(front->front().duration, 9.1);
  EXPECT_GE(front->back().duration, 14.8);
  for (std::size_t i = 1; i < front->size(); ++i) {
    EXPECT_GT((*front)[i].duration, (*front)[i - 1].duration);
    EXPECT_LT((*front)[i].jerk_index, (*front)[i - 1].jerk_index);
  }
  // Every point, rebuilt from its parameters, meets every limit and has the T and JM
  // the front claims.
  for (const FrontPoint& point : *front) {
    Task at = task;
    at.intervals = point.parameters.intervals;
    at.sigma = point.parameters.sigma;
    const Metrics metrics = analyze(*interpolate(at));
    EXPECT_NEAR(metrics.duration, point.duration, 1e-9);
    EXPECT_NEAR(metrics.jerk_index, point.jerk_index, 1e-9 * point.jerk_index);
    for (std::size_t j = 0; j < 6; ++j) {
      EXPECT_LE(metrics.joints[j].velocity.value, task.limits->velocity[j] * (1 + 1e-6));
      EXPECT_LE(metrics.joints[j].acceleration.value, task.limits->acceleration[j] * (1 + 1e-6));
      EXPECT_LE(metrics.joints[j].jerk.value, task.limits->jerk[j] * (1 + 1e-6));
    }
  }
  const Result<std::vector<FrontPoint>> parsed = parse_front_csv(front_to_csv(task, *front), "front.csv", task);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  ASSERT_EQ(parsed->size(), front->size());
  EXPECT_NEAR((*parsed)[3].parameters.sigma[5], (*front)[3].parameters.sigma[5], 1e-8);
}

TEST(Pareto, SameSeedSameFront) {
  const Task task = load_example("puma560.yaml");
  ParetoOptions small;
  small.population = 24;
  small.generations = 10;
  const auto a = pareto_front(task, small);
  const auto b = pareto_front(task, small);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(front_to_csv(task, *a), front_to_csv(task, *b));
}

TEST(Pareto, BadFrontCsvIsRejectedWithLineAndColumn) {
  const Task task = load_example("puma560.yaml");
  EXPECT_FALSE(parse_front_csv("", "f.csv", task).ok());
  EXPECT_NE(parse_front_csv("x,y\n", "f.csv", task).error().message.find("f.csv:1"), std::string::npos);
  const auto wrong = parse_front_csv("T,JM\n9,100,1,2\n", "f.csv", task);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("f.csv:2"), std::string::npos) << wrong.error().message;
  const auto nan = parse_front_csv("T,JM\n9,100,1,2,abc,1,1,1,1,1,1\n", "f.csv", task);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.error().message.find("column 5"), std::string::npos) << nan.error().message;
}

}  // namespace
}  // namespace mqrbf::planner
