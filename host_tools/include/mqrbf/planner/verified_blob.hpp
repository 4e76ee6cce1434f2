#pragma once
// From a trajectory to bytes a controller may run, and back: the chain `export`, `verify`
// and `run` share (library mqrbf::export).
//
//   Result<VerifiedBlob> blob = verified_blob(plan.trajectory, {plan.limits, plan.waypoints,
//                                             plan.boundary}, {ScalarFormat::f32, 0});
//   if (blob && blob->safety.safe()) flash(blob->bytes);

#include <cstddef>
#include <vector>

#include "mqrbf/blob.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::planner {

struct VerifiedBlob {
  std::vector<std::byte> bytes;  // the blob; empty unless numeric is within tolerance and safety.safe()
  VerifyReport numeric;          // the firmware's Evaluator in the format against the trajectory in double
  SafetyReport safety;           // the one verdict: exact peaks plus the format's error, waypoints, ends
};

// Encodes the trajectory in the format, parses the bytes back as the controller does,
// evaluates them on the grid of options.period_ns and gives check_safety's verdict with
// that numeric error. An Error when the format cannot hold the numbers (a result, not
// bad input: another format may); otherwise both reports, and the bytes only when the
// blob is within tolerance and safe to run.
Result<VerifiedBlob> verified_blob(const Trajectory& trajectory, const SafetyExpectations& expectations,
                                   ScalarChoice scalar, const VerifyOptions& options = {});

// The verdict on a blob by itself, as `mqrbf verify BLOB` gives it: the blob evaluated
// in its own format on the grid of options.period_ns (a NaN or infinity fails), its
// numbers decoded to double as the reference, and their exact peaks against the limits
// the blob carries. `run` asks it at its own period before the bus is opened.
Result<SafetyReport> certify_blob(const BlobView& blob, const VerifyOptions& options = {});

}  // namespace mqrbf::planner
