#pragma once
// Plans and blobs for the firmware tests: the shipped examples, planned as the tool plans
// them, exported as the tool exports them.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mqrbf/blob.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "test_support.hpp"

namespace mqrbf::testing {

inline planner::Plan example_plan(const std::string& name, planner::Form form) {
  planner::Task task = load_example(name);
  task.interpolation.form = form;
  return planner::make_plan(task, build(task));
}

inline planner::Plan puma_plan(planner::Form form = planner::Form::hermite) {
  return example_plan("puma560.yaml", form);
}

inline planner::BlobContents contents_of(const planner::Plan& plan, planner::ScalarChoice scalar) {
  planner::Result<planner::BlobContents> contents = planner::blob_contents(plan.trajectory, plan.limits, scalar);
  if (!contents) {
    ADD_FAILURE() << contents.error().message;
    return {};
  }
  return std::move(contents).value();
}

inline std::vector<std::byte> encode(const planner::BlobContents& contents) {
  planner::Result<std::vector<std::byte>> bytes = planner::encode_blob(contents);
  if (!bytes) {
    ADD_FAILURE() << bytes.error().message;
    return {};
  }
  return std::move(bytes).value();
}

inline std::vector<std::byte> blob_of(const planner::Plan& plan, planner::ScalarChoice scalar) {
  return encode(contents_of(plan, scalar));
}

inline BlobView parse_or_fail(const std::vector<std::byte>& bytes) {
  BlobView view;
  const Status status = parse_blob(bytes, view);
  EXPECT_TRUE(status.ok()) << status.str();
  return view;
}

inline constexpr planner::ScalarChoice kDouble{ScalarFormat::f64, 0};
inline constexpr planner::ScalarChoice kFloat{ScalarFormat::f32, 0};

}  // namespace mqrbf::testing
