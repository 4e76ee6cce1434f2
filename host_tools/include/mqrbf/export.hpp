#pragma once
// The export component (mqrbf::export, which links mqrbf::planner): a trajectory to a
// verified blob in memory, the C++ header form, and the verification with the
// firmware's own evaluator in the target's number format.
//
//   planner::Result<planner::VerifiedBlob> blob = planner::verified_blob(
//       plan->trajectory, planner::expectations_of(*task), {mqrbf::ScalarFormat::f32, 0});
//   if (blob && !blob->bytes.empty()) write(blob->bytes);

#include "mqrbf/planner.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/verified_blob.hpp"
