#pragma once
// The PUMA 560 task of the paper, as the benchmarks load it.

#include <cstdlib>
#include <iostream>
#include <string>

#include "mqrbf/planner/task.hpp"

namespace mqrbf::bench {

inline planner::Task puma(planner::Form form) {
  planner::Result<planner::Task> task = planner::load_task(std::string(MQRBF_SOURCE_DIR) + "/examples/puma560.yaml");
  if (!task) {
    std::cerr << task.error().message << "\n";
    std::exit(2);
  }
  task->interpolation.form = form;
  return std::move(task).value();
}

}  // namespace mqrbf::bench
