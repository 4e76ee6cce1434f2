#include "report.hpp"

#include <cstdio>
#include <string>

#include "mqrbf/planner/sampling.hpp"

namespace mqrbf::cli {

using planner::JointMetrics;
using planner::Metrics;
using planner::Task;
using planner::Trajectory;
using planner::Units;

namespace {

std::string format(const char* pattern, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, pattern, value);
  return buffer;
}

// Peak as a share of its limit, marked where the limit is exceeded.
std::string utilisation(double peak, double limit) {
  const double percent = 100.0 * peak / limit;
  return format("%6.1f%%", percent) + (peak > limit ? " EXCEEDED" : "");
}

}  // namespace

void print_metrics_table(std::ostream& out, const Task& task, const Trajectory& trajectory, const Metrics& metrics) {
  const Units units = trajectory.units;
  out << task.name << "\n";
  out << "kernel " << planner::to_string(trajectory.kernel) << ", form " << planner::to_string(trajectory.form)
      << ", " << trajectory.joint_count() << " joints, " << trajectory.knots.size() << " knots, T = "
      << format("%.4f", metrics.duration) << " s, JM = " << format("%.2f", metrics.jerk_index) << " "
      << planner::unit_of_order(units, 3) << "\n\n";

  char line[256];
  std::snprintf(line, sizeof line, "%-10s %7s %9s %9s %9s %9s %9s %9s %9s %9s %9s\n", "joint", "sigma", "q_max",
                "v_max", "a_max", "j_max", "v_mean", "a_mean", "j_mean", "j_rms", "cond");
  out << line;
  for (const JointMetrics& m : metrics.joints) {
    std::snprintf(line, sizeof line, "%-10s %7.4f %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f %9.3g\n",
                  m.name.c_str(), m.sigma, m.position.value, m.velocity.value, m.acceleration.value, m.jerk.value,
                  m.velocity_mean, m.acceleration_mean, m.jerk_mean, m.jerk_rms, m.condition);
    out << line;
  }
  out << "units: " << planner::unit_of_order(units, 0) << ", " << planner::unit_of_order(units, 1) << ", "
      << planner::unit_of_order(units, 2) << ", " << planner::unit_of_order(units, 3) << "\n";

  if (!task.limits) {
    return;
  }
  out << "\npeak / limit\n";
  std::snprintf(line, sizeof line, "%-10s %-16s %-16s %-16s\n", "joint", "velocity", "acceleration", "jerk");
  out << line;
  const planner::Limits& limits = *task.limits;
  for (std::size_t j = 0; j < metrics.joints.size(); ++j) {
    const JointMetrics& m = metrics.joints[j];
    std::snprintf(line, sizeof line, "%-10s %-16s %-16s %-16s\n", m.name.c_str(),
                  utilisation(m.velocity.value, limits.velocity[j]).c_str(),
                  utilisation(m.acceleration.value, limits.acceleration[j]).c_str(),
                  utilisation(m.jerk.value, limits.jerk[j]).c_str());
    out << line;
  }
}

}  // namespace mqrbf::cli
