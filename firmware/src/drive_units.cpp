#include "mqrbf/drive_units.hpp"

#include <cstdint>

namespace mqrbf::control {

bool to_counts(double value, double counts_per_unit, std::int32_t& counts) {
  const double scaled = value * counts_per_unit;
  // Written so that a NaN fails both comparisons and is refused.
  if (!(scaled > -2147483648.5 && scaled < 2147483647.5)) {
    return false;
  }
  const double rounded = scaled >= 0.0 ? scaled + 0.5 : scaled - 0.5;
  counts = static_cast<std::int32_t>(rounded);  // truncation toward zero of x ± ½: nearest
  return true;
}

bool to_drive_setpoint(const JointState& state, double counts_per_unit, DriveSetpoint& out) {
  DriveSetpoint setpoint;
  if (!to_counts(state.q, counts_per_unit, setpoint.position) || !to_counts(state.v, counts_per_unit, setpoint.velocity) ||
      !to_counts(state.a, counts_per_unit, setpoint.acceleration) || !to_counts(state.j, counts_per_unit, setpoint.jerk)) {
    return false;
  }
  out = setpoint;
  return true;
}

}  // namespace mqrbf::control
