#pragma once
// A trajectory on a uniform time grid, as a controller running at a fixed rate sees it.
// Sample k is at t_k = k / rate, an integer tick divided by the rate (never a running
// sum of periods, so no rounding accumulates), for every k with t_k ≤ T; the last
// sample is always at t = T, where the motion ends (off the grid when T is).
//
//   Result<Samples> s = sample(plan.trajectory, 1000.0);   // 1 kHz
//   s->values[kVelocity](i, j)                             // q_j'(t_i)
//   std::string csv = samples_to_csv(*s);

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mqrbf/blob.hpp"
#include "mqrbf/planner/result.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/trajectory.hpp"

namespace mqrbf::planner {

// Derivative orders held by Samples::values.
enum SampledOrder : int { kPosition = 0, kVelocity = 1, kAcceleration = 2, kJerk = 3 };
inline constexpr int kSampledOrders = 4;

struct Samples {
  double rate = 0.0;  // Hz
  Units units = Units::deg;
  std::vector<std::string> joints;
  std::vector<double> time;                // t_i = i / rate, and T last
  Eigen::MatrixXd values[kSampledOrders];  // values[k](i, j) = q_j^(k)(t_i)

  int count() const { return static_cast<int>(time.size()); }
};

// Refuses rates that would produce more than this many samples.
inline constexpr std::int64_t kMaxSamples = 10'000'000;

// The largest tick k with k / rate ≤ duration (exactly, in double), or an Error naming
// --rate when the rate is not a positive finite number or gives too many samples.
Result<std::int64_t> last_tick(double duration, double rate);

// The trajectory's own evaluation (Trajectory::derivative) at every tick. Both overloads
// fail at the first sample that is NaN or infinite, naming the joint, order and time.
Result<Samples> sample(const Trajectory& trajectory, double rate);

// A parsed blob evaluated by the firmware's Evaluator in the blob's own number format
// (double, float or fixed point), as the controller would at that rate: the period
// 10⁹ / rate must be a whole number of nanoseconds. Joints are named q1 … qn (a blob
// carries no names). A fixed-point format outside host_supports (scalar_type.hpp) is
// an Error naming it and the formats the host covers.
Result<Samples> sample(const BlobView& blob, double rate);

// Header "t [s],q1 [deg],q1' [deg/s],q1'' [deg/s^2],q1''' [deg/s^3],q2 [deg],…", then one
// row per sample; numbers in the shortest form that reads back to the same double.
std::string samples_to_csv(const Samples& samples);

// Unit names per derivative order: "deg", "deg/s", "deg/s^2", "deg/s^3".
std::string unit_of_order(Units units, int order);

// The shortest decimal text that reads back as x (std::to_chars).
std::string shortest(double x);

}  // namespace mqrbf::planner
