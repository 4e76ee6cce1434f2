#pragma once
// Shared by the test suites: the shipped examples, loaded the way the tool loads them.

#include <string>

#include <gtest/gtest.h>

#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::testing {

inline std::string example_path(const std::string& name) {
  return std::string(MQRBF_SOURCE_DIR) + "/examples/" + name;
}

inline planner::Task load_example(const std::string& name) {
  planner::Result<planner::Task> task = planner::load_task(example_path(name));
  if (!task) {
    ADD_FAILURE() << task.error().message;
    return {};
  }
  return std::move(task).value();
}

inline planner::Trajectory build(const planner::Task& task) {
  planner::Result<planner::Trajectory> trajectory = planner::interpolate(task);
  if (!trajectory) {
    ADD_FAILURE() << trajectory.error().message;
    return {};
  }
  return std::move(trajectory).value();
}

}  // namespace mqrbf::testing
