#pragma once
// The firmware's Evaluator for a blob in whatever number format it holds, behind one
// interface. Every fixed-point format is another instantiation of the evaluator, several
// seconds of compile time each; they are made once, in blob_evaluator.cpp, so that
// `sample` and `run` (and the control loop, a control::SetpointSource user) compile none.
//
//   std::unique_ptr<BlobEvaluator> e = make_blob_evaluator({view.scalar, view.fraction_bits});
//   if (e && e->init(view, 1'000'000).ok()) e->sample(tick, states);

#include <cstdint>
#include <memory>

#include "mqrbf/blob.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/setpoint_source.hpp"
#include "mqrbf/status.hpp"

namespace mqrbf::planner {

class BlobEvaluator : public control::SetpointSource {
 public:
  virtual ~BlobEvaluator() = default;
  // Evaluator::init: the blob must be parse_blob's view in this evaluator's format and
  // outlive this.
  virtual Status init(const BlobView& blob, std::int64_t period_ns) = 0;
  // Evaluator::sample_at_ns, converted to double exactly as EvaluatorSource does.
  virtual void sample_at_ns(std::int64_t t_ns, control::JointState* out) const = 0;
  // control::blob_limits in this evaluator's format.
  virtual bool limits(const BlobView& blob, control::JointLimits* out) const = 0;
};

// nullptr for a format outside host_supports (scalar_type.hpp).
std::unique_ptr<BlobEvaluator> make_blob_evaluator(ScalarChoice scalar);

}  // namespace mqrbf::planner
