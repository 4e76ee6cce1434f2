#include "mqrbf/planner/comparison.hpp"

#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/splines.hpp"

namespace mqrbf::planner {

std::vector<ComparisonRow> compare_methods(const Task& task, double total_time) {
  const Objective objective{Objective::Mode::total_time, 0.0, 1.0, total_time};
  std::vector<ComparisonRow> rows;
  for (Form form : {Form::hermite, Form::paper}) {
    Task variant = task;
    variant.interpolation.form = form;
    ComparisonRow row{"MQ-RBF " + std::string(to_string(form)), std::nullopt, {}, {}};
    const Result<Optimized> result = optimize(variant, objective);
    if (result) {
      row.metrics = analyze(result->trajectory);
      row.report = result->report;
    } else {
      row.error = result.error().message;
    }
    rows.push_back(std::move(row));
  }
  for (SplineKind kind : {SplineKind::quintic, SplineKind::cubic}) {
    ComparisonRow row{std::string(to_string(kind)), std::nullopt, {}, {}};
    const IntervalBuilder build = [&](const std::vector<double>& intervals) -> Result<std::unique_ptr<Profiles>> {
      Result<SplineTrajectory> spline = interpolate_spline(kind, task, intervals);
      if (!spline) return spline.error();
      return std::unique_ptr<Profiles>(std::make_unique<SplineTrajectory>(std::move(spline).value()));
    };
    const Result<OptimizedIntervals> result = optimize_intervals(task, objective, build);
    if (result) {
      row.metrics = analyze(*result->trajectory);
      row.report = result->report;
    } else {
      row.error = result.error().message;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

JointAverages average_over_joints(const Metrics& metrics) {
  JointAverages a;
  if (metrics.joints.empty()) return a;
  for (const JointMetrics& m : metrics.joints) {
    a.velocity_max += m.velocity.value;
    a.acceleration_max += m.acceleration.value;
    a.jerk_max += m.jerk.value;
    a.velocity_mean += m.velocity_mean;
    a.acceleration_mean += m.acceleration_mean;
    a.jerk_mean += m.jerk_mean;
  }
  const double n = static_cast<double>(metrics.joints.size());
  for (double* v : {&a.velocity_max, &a.acceleration_max, &a.jerk_max, &a.velocity_mean, &a.acceleration_mean,
                    &a.jerk_mean}) {
    *v /= n;
  }
  return a;
}

}  // namespace mqrbf::planner
