#include "mqrbf/planner/sampling.hpp"

#include <charconv>
#include <cmath>
#include <memory>

#include "mqrbf/planner/blob_evaluator.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/scalar_type.hpp"

namespace mqrbf::planner {

namespace {

// An empty Samples with room for count samples of every joint.
Samples allocate(double rate, Units units, std::vector<std::string> joints, std::int64_t count) {
  Samples s;
  s.rate = rate;
  s.units = units;
  s.joints = std::move(joints);
  s.time.reserve(static_cast<std::size_t>(count));
  for (Eigen::MatrixXd& values : s.values) {
    values.resize(static_cast<Eigen::Index>(count), static_cast<Eigen::Index>(s.joints.size()));
  }
  return s;
}

std::string rate_text(double rate) { return shortest(rate) + " Hz"; }

constexpr const char* kPrimes[kSampledOrders] = {"", "'", "''", "'''"};

// A NaN or an infinity in a sample would reach a CSV, a figure or a controller as a
// setpoint: the evaluation fails at the first one instead.
Result<Samples> finite_only(Samples s) {
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(s.time.size()); ++i) {
    for (int order = 0; order < kSampledOrders; ++order) {
      for (Eigen::Index j = 0; j < s.values[order].cols(); ++j) {
        if (!std::isfinite(s.values[order](i, j))) {
          static constexpr const char* kNames[kSampledOrders] = {"position", "velocity", "acceleration", "jerk"};
          return Error{"the trajectory evaluates to a non-finite " + std::string(kNames[order]) + " of joint " +
                       escape::for_message(s.joints[static_cast<std::size_t>(j)]) + " at t = " +
                       shortest(s.time[static_cast<std::size_t>(i)]) + " s; it cannot be sampled"};
        }
      }
    }
  }
  return s;
}

}  // namespace

std::string shortest(double x) {
  char buffer[32];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, r.ptr);
}

std::string unit_of_order(Units units, int order) {
  static constexpr const char* kSuffix[kSampledOrders] = {"", "/s", "/s^2", "/s^3"};
  return std::string(to_string(units)) + kSuffix[order];
}

Result<std::int64_t> last_tick(double duration, double rate) {
  if (!std::isfinite(rate) || !(rate > 0.0)) {
    return Error{"--rate: must be a positive number of samples per second, got " + shortest(rate)};
  }
  const double estimate = std::floor(duration * rate);
  if (!(estimate < static_cast<double>(kMaxSamples))) {
    return Error{"--rate: " + rate_text(rate) + " over " + shortest(duration) + " s gives more than " +
                 std::to_string(kMaxSamples) + " samples"};
  }
  // duration · rate is rounded; settle the last tick on the exact test k / rate ≤ T.
  auto tick = static_cast<std::int64_t>(std::max(estimate, 0.0));
  while (tick > 0 && static_cast<double>(tick) / rate > duration) --tick;
  while (static_cast<double>(tick + 1) / rate <= duration) ++tick;
  return tick;
}

Result<Samples> sample(const Trajectory& trajectory, double rate) {
  const Result<std::int64_t> last = last_tick(trajectory.duration(), rate);
  if (!last) return last.error();
  std::vector<std::string> names;
  for (const JointTrajectory& joint : trajectory.joints) names.push_back(joint.name);
  // The motion ends at T: a sample there, off the grid when T is, shows where it ends.
  const double T = trajectory.duration();
  const bool end_on_grid = static_cast<double>(*last) / rate == T;
  const std::int64_t count = *last + 1 + (end_on_grid ? 0 : 1);
  Samples s = allocate(rate, trajectory.units, std::move(names), count);
  for (std::int64_t k = 0; k < count; ++k) {
    const double t = k <= *last ? static_cast<double>(k) / rate : T;
    s.time.push_back(t);
    const auto row = static_cast<Eigen::Index>(k);
    for (int j = 0; j < trajectory.joint_count(); ++j) {
      double out[kSampledOrders];
      trajectory.derivatives(j, t, 0, kSampledOrders, out);
      for (int order = 0; order < kSampledOrders; ++order) s.values[order](row, j) = out[order];
    }
  }
  return finite_only(std::move(s));
}

namespace {

// Every tick k · period_ns ≤ T of the blob, evaluated in its format exactly as the controller does.
Result<Samples> sample_in(BlobEvaluator& evaluator, const BlobView& blob, double rate, std::int64_t period_ns) {
  if (!evaluator.init(blob, period_ns).ok()) {
    return Error{"the blob cannot be evaluated (not a view parse_blob filled)"};
  }
  const auto duration_ns = static_cast<std::int64_t>(blob.duration_ns);
  const std::int64_t last = duration_ns / period_ns;
  // And at T, off the grid when T is: where the motion ends.
  const std::int64_t count = last + 1 + (last * period_ns == duration_ns ? 0 : 1);
  std::vector<std::string> names;
  for (int j = 0; j < blob.joint_count; ++j) names.push_back("q" + std::to_string(j + 1));
  Samples s = allocate(rate, blob.units == AngleUnits::deg ? Units::deg : Units::rad, std::move(names), count);
  control::JointState out[kMaxJoints];
  for (std::int64_t k = 0; k < count; ++k) {
    const std::int64_t ns = k <= last ? k * period_ns : duration_ns;
    s.time.push_back(k <= last ? static_cast<double>(k) / rate : static_cast<double>(duration_ns) * 1e-9);
    evaluator.sample_at_ns(ns, out);
    const auto row = static_cast<Eigen::Index>(k);
    for (std::size_t j = 0; j < blob.joint_count; ++j) {
      const auto col = static_cast<Eigen::Index>(j);
      s.values[kPosition](row, col) = out[j].q;
      s.values[kVelocity](row, col) = out[j].v;
      s.values[kAcceleration](row, col) = out[j].a;
      s.values[kJerk](row, col) = out[j].j;
    }
  }
  return finite_only(std::move(s));
}

}  // namespace

Result<Samples> sample(const BlobView& blob, double rate) {
  const double duration = static_cast<double>(blob.duration_ns) * 1e-9;
  if (const Result<std::int64_t> checked = last_tick(duration, rate); !checked) return checked.error();
  // The controller counts time in whole nanoseconds per tick: t = k · period_ns.
  const double period = 1e9 / rate;
  const auto period_ns = static_cast<std::int64_t>(std::llround(period));
  if (period_ns < 1 || static_cast<double>(period_ns) * rate != 1e9) {
    return Error{"--rate: " + rate_text(rate) + " is not a whole number of nanoseconds per tick (" + shortest(period) +
                 " ns); a blob is sampled as the controller runs it"};
  }
  const std::unique_ptr<BlobEvaluator> evaluator = make_blob_evaluator({blob.scalar, blob.fraction_bits});
  if (!evaluator) {
    // Only fixed point can be uncovered: parse_blob gives float formats no fraction bits.
    const int bits = blob.scalar == ScalarFormat::q64 ? 64 : 32;
    return Error{"scalar format " + fixed_point_name(bits, blob.fraction_bits) + ": the host samples " +
                 host_scalar_formats()};
  }
  return sample_in(*evaluator, blob, rate, period_ns);
}

std::string samples_to_csv(const Samples& samples) {
  std::string out = "t [s]";
  for (const std::string& joint : samples.joints) {
    for (int order = 0; order < kSampledOrders; ++order) {
      out += "," + escape::csv_field(joint + kPrimes[order] + " [" + unit_of_order(samples.units, order) + "]");
    }
  }
  out += "\n";
  const auto joints = static_cast<Eigen::Index>(samples.joints.size());
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(samples.time.size()); ++i) {
    out += shortest(samples.time[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = 0; j < joints; ++j) {
      for (const Eigen::MatrixXd& values : samples.values) {
        out += ',';
        out += shortest(values(i, j));
      }
    }
    out += '\n';
  }
  return out;
}

}  // namespace mqrbf::planner
