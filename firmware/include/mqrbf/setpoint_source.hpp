#pragma once
// Where the control loop's setpoints come from: tick k → q, q', q'', q''' of every joint
// at t = k · period. The loop is not a template over the evaluator's number format; it
// asks this interface, and EvaluatorSource<Scalar> answers from a parsed blob with the
// firmware's Evaluator, the same code the host verified the blob with.

#include <cstdint>
#include <cstring>

#include "mqrbf/blob.hpp"
#include "mqrbf/drive_units.hpp"
#include "mqrbf/evaluator.hpp"
#include "mqrbf/stop_ramp.hpp"

namespace mqrbf::control {

class SetpointSource {
 public:
  virtual std::uint8_t joint_count() const = 0;
  // The last tick whose time lies within the trajectory (k · period ≤ T). Later ticks
  // hold the end state.
  virtual std::uint32_t last_tick() const = 0;
  // Writes joint_count() states.
  virtual void sample(std::uint32_t tick, JointState* out) const = 0;

 protected:
  ~SetpointSource() = default;  // not virtual: no heap, nothing deletes through this
};

template <typename Scalar>
class EvaluatorSource final : public SetpointSource {
 public:
  // `evaluator` must be initialised (ready()) and outlive this.
  explicit EvaluatorSource(const Evaluator<Scalar>& evaluator) : evaluator_(evaluator) {}

  std::uint8_t joint_count() const override { return static_cast<std::uint8_t>(evaluator_.joint_count()); }

  std::uint32_t last_tick() const override {
    return static_cast<std::uint32_t>(evaluator_.duration_ns() / evaluator_.period_ns());
  }

  void sample(std::uint32_t tick, JointState* out) const override {
    Setpoints<Scalar> s;
    evaluator_.sample(tick, s);
    for (std::size_t i = 0; i < evaluator_.joint_count(); ++i) {
      out[i] = {to_double(s.q[i]), to_double(s.v[i]), to_double(s.a[i]), to_double(s.j[i])};
    }
  }

 private:
  const Evaluator<Scalar>& evaluator_;
};

// The velocity, acceleration and jerk limits a blob carries, per joint, for the stop
// ramp; false when it carries none (or its numbers are not Scalar's).
template <typename Scalar>
bool blob_limits(const BlobView& blob, JointLimits* out) {
  if (!blob.has_limits || blob.scalar != ScalarTraits<Scalar>::format ||
      blob.fraction_bits != ScalarTraits<Scalar>::fraction_bits || scalar_size(blob.scalar) != sizeof(Scalar)) {
    return false;
  }
  const auto read = [&](int kind, std::size_t joint) {
    Scalar value{};
    std::memcpy(&value, blob.limit_bytes(kind, joint), sizeof value);
    return to_double(value);
  };
  for (std::size_t joint = 0; joint < blob.joint_count; ++joint) {
    out[joint] = {read(0, joint), read(1, joint), read(2, joint)};
  }
  return true;
}

}  // namespace mqrbf::control
