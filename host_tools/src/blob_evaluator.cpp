#include "mqrbf/planner/blob_evaluator.hpp"

#include "mqrbf/evaluator.hpp"
#include "mqrbf/planner/scalar_type.hpp"

namespace mqrbf::planner {

namespace {

template <typename Scalar>
class EvaluatorIn final : public BlobEvaluator {
 public:
  Status init(const BlobView& blob, std::int64_t period_ns) override { return evaluator_.init(blob, period_ns); }
  std::uint8_t joint_count() const override { return source_.joint_count(); }
  std::uint32_t last_tick() const override { return source_.last_tick(); }
  void sample(std::uint32_t tick, control::JointState* out) const override { source_.sample(tick, out); }
  void sample_at_ns(std::int64_t t_ns, control::JointState* out) const override {
    Setpoints<Scalar> s;
    evaluator_.sample_at_ns(t_ns, s);
    for (std::size_t i = 0; i < evaluator_.joint_count(); ++i) {
      out[i] = {to_double(s.q[i]), to_double(s.v[i]), to_double(s.a[i]), to_double(s.j[i])};
    }
  }
  bool limits(const BlobView& blob, control::JointLimits* out) const override {
    return control::blob_limits<Scalar>(blob, out);
  }

 private:
  Evaluator<Scalar> evaluator_;
  control::EvaluatorSource<Scalar> source_{evaluator_};
};

}  // namespace

std::unique_ptr<BlobEvaluator> make_blob_evaluator(ScalarChoice scalar) {
  if (!host_supports(scalar.format, scalar.fraction_bits)) return nullptr;
  return with_scalar_type(scalar, [](auto type) -> std::unique_ptr<BlobEvaluator> {
    return std::make_unique<EvaluatorIn<typename decltype(type)::type>>();
  });
}

}  // namespace mqrbf::planner
