#include "mqrbf/planner/pareto.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/utils/multi_objective.hpp>

#include "mqrbf/planner/analysis.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/text_format.hpp"

namespace mqrbf::planner {
namespace {

// What one genotype is worth once repaired: its feasible (T, JM), or nothing when the
// interpolation system cannot be solved there.
struct Repaired {
  Candidate parameters;
  double duration = 0.0;
  double jerk_index = 0.0;
};

Candidate split(const Task& task, const std::vector<double>& x) {
  const auto intervals = static_cast<std::ptrdiff_t>(task.knot_count() - 1);
  return Candidate{std::vector<double>(x.begin(), x.begin() + intervals), std::vector<double>(x.begin() + intervals, x.end())};
}

std::optional<Metrics> metrics_of(const Task& task, const Candidate& c, const AnalysisOptions& options) {
  const Result<Trajectory> trajectory = interpolate(interpolation_problem(task, c.intervals, c.sigma));
  if (!trajectory) return std::nullopt;
  return analyze(*trajectory, options);
}

std::optional<Repaired> repair(const Task& task, Candidate c, const AnalysisOptions& options) {
  const bool exact = task.stretches_exactly();
  for (int round = 0; round < 4; ++round) {
    const std::optional<Metrics> metrics = metrics_of(task, c, options);
    if (!metrics) return std::nullopt;
    const double needed = stretch_to_limits(task, *metrics);
    if (needed <= 1.0) return Repaired{c, metrics->duration, metrics->jerk_index};
    // A hair more than needed, so that rounding never leaves a peak just above.
    const double factor = needed * (1.0 + 1e-9);
    stretch(c, factor);
    if (exact) return Repaired{c, metrics->duration * factor, metrics->jerk_index / (factor * factor * factor)};
  }
  return std::nullopt;  // non-zero boundary values keep breaking the scaling
}

// pagmo's user-defined problem: two objectives, box bounds, no constraints (repaired).
class TimeJerkProblem {
 public:
  TimeJerkProblem() = default;
  TimeJerkProblem(const Task* task, std::vector<double> lower, std::vector<double> upper)
      : task_(task), lower_(std::move(lower)), upper_(std::move(upper)) {}

  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    const std::optional<Repaired> r = repair(*task_, split(*task_, x), kSearchAnalysis);
    if (!r) return {1e12, 1e12};  // unsolvable here: dominated by everything
    return {r->duration, r->jerk_index};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const { return {lower_, upper_}; }
  pagmo::vector_double::size_type get_nobj() const { return 2; }
  std::string get_name() const { return "mqrbf time-jerk"; }

 private:
  const Task* task_ = nullptr;
  std::vector<double> lower_;
  std::vector<double> upper_;
};

// The one verdict (safety.hpp): a front point is one `plan --front` may write.
bool certified(const Task& task, const Candidate& c) {
  const Result<Trajectory> trajectory = interpolate(interpolation_problem(task, c.intervals, c.sigma));
  return trajectory && certify(*trajectory, task).safe();
}

std::string format(double value) {
  return significant(value, 10);
}

}  // namespace

Result<std::vector<FrontPoint>> pareto_front(const Task& task, const ParetoOptions& options) {
  if (Result<bool> valid = validate(task); !valid) return valid.error();
  const Result<Candidate> start = feasible_start(task);
  if (!start) return start.error();
  if (options.population < 8 || options.population % 4 != 0) {
    return Error{"population must be a multiple of 4, at least 8 (NSGA-II's tournament pairs)"};
  }
  // Search from a third to three times the feasible start: the front's fast end is
  // near the start, its smooth end several times slower.
  std::vector<double> x0 = start->intervals;
  x0.insert(x0.end(), start->sigma.begin(), start->sigma.end());
  const std::size_t intervals = start->intervals.size();
  std::vector<double> lower(x0.size());
  std::vector<double> upper(x0.size());
  for (std::size_t p = 0; p < x0.size(); ++p) {
    const auto& range = p < intervals ? task.bounds.interval : task.bounds.sigma;
    lower[p] = std::max(range.first, x0[p] / 3.0);
    upper[p] = std::min(range.second, x0[p] * 3.0);
    if (!(lower[p] < upper[p])) return Error{"bounds: leave no room around the feasible start"};
  }

  const pagmo::problem problem{TimeJerkProblem{&task, lower, upper}};
  pagmo::population population{problem, static_cast<pagmo::population::size_type>(options.population), options.seed};
  const double mutation = options.mutation_probability.value_or(1.0 / static_cast<double>(x0.size()));
  pagmo::nsga2 algorithm(1u, options.crossover_probability, options.crossover_index, mutation, options.mutation_index,
                         options.seed);
  const int total = options.generations + (options.polish ? options.population : 0);
  for (int generation = 0; generation < options.generations; ++generation) {
    population = algorithm.evolve(population);
    if (options.progress) options.progress(generation + 1, total);
  }

  // Non-dominated filtering, then the repaired parameters re-verified at full resolution.
  const std::vector<pagmo::vector_double>& fitness = population.get_f();
  std::vector<FrontPoint> front;
  for (auto index : pagmo::non_dominated_front_2d(fitness)) {
    if (fitness[index][0] >= 1e12) continue;
    const std::optional<Repaired> r = repair(task, split(task, population.get_x()[index]), AnalysisOptions{});
    if (r && certified(task, r->parameters)) front.push_back({r->duration, r->jerk_index, r->parameters});
  }
  if (options.polish) {
    int done = options.generations;
    for (FrontPoint& point : front) {
      OptimizeOptions polish;
      polish.start = point.parameters;
      const Result<Optimized> polished =
          optimize(task, Objective::fixed_time(point.duration), polish);
      if (polished) {
        const Metrics metrics = analyze(polished->trajectory);
        if (metrics.jerk_index < point.jerk_index) point = {metrics.duration, metrics.jerk_index, polished->parameters};
      }
      if (options.progress) options.progress(++done, total);
    }
  }
  std::sort(front.begin(), front.end(), [](const FrontPoint& a, const FrontPoint& b) { return a.duration < b.duration; });
  // Repair and polish can make a point dominated after all; keep the front monotone.
  std::vector<FrontPoint> monotone;
  for (const FrontPoint& point : front) {
    if (monotone.empty() || point.jerk_index < monotone.back().jerk_index) monotone.push_back(point);
  }
  if (monotone.empty()) return Error{"NSGA-II found no feasible point"};
  return monotone;
}

const FrontPoint& nearest_on_front(const std::vector<FrontPoint>& front, double total_time) {
  return *std::min_element(front.begin(), front.end(), [&](const FrontPoint& a, const FrontPoint& b) {
    return std::abs(a.duration - total_time) < std::abs(b.duration - total_time);
  });
}

std::string front_to_csv(const Task& task, const std::vector<FrontPoint>& front) {
  std::ostringstream out;
  out << "T,JM";
  for (int i = 1; i < task.knot_count(); ++i) out << ",h_" << i;
  for (const std::string& joint : task.joints) out << "," << escape::csv_field("sigma_" + joint);
  out << "\n";
  for (const FrontPoint& point : front) {
    out << format(point.duration) << "," << format(point.jerk_index);
    for (double h : point.parameters.intervals) out << "," << format(h);
    for (double s : point.parameters.sigma) out << "," << format(s);
    out << "\n";
  }
  return out.str();
}

Result<std::vector<FrontPoint>> parse_front_csv(std::string_view text, std::string_view source, const Task& task) {
  const std::string name(source);
  const std::size_t columns = 2 + static_cast<std::size_t>(task.knot_count() - 1 + task.joint_count());
  std::vector<FrontPoint> front;
  if (text.rfind("T,JM", 0) != 0) return Error{name + ":1: expected the header row T,JM,…"};
  // The header's joint names are CSV fields (escape::csv_field): a quoted one may hold a
  // line break, so the header ends at the first one outside quotes.
  std::size_t header_end = 0;
  int line_number = 1;
  for (bool quoted = false; header_end < text.size() && (quoted || text[header_end] != '\n'); ++header_end) {
    if (text[header_end] == '"') quoted = !quoted;
    if (text[header_end] == '\n') ++line_number;
  }
  std::istringstream in{std::string(text.substr(std::min(header_end + 1, text.size())))};
  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    std::vector<double> values;
    std::size_t begin = 0;
    while (begin <= line.size()) {
      const std::size_t end = std::min(line.find(',', begin), line.size());
      double value = 0.0;
      const auto [stop, error] = std::from_chars(line.data() + begin, line.data() + end, value);
      if (error != std::errc() || stop != line.data() + end || !std::isfinite(value) || !(value > 0.0)) {
        return Error{name + ":" + std::to_string(line_number) + ": column " + std::to_string(values.size() + 1) +
                     ": expected a positive number"};
      }
      values.push_back(value);
      begin = end + 1;
    }
    if (values.size() != columns) {
      return Error{name + ":" + std::to_string(line_number) + ": expected " + std::to_string(columns) +
                   " columns for this task, got " + std::to_string(values.size())};
    }
    FrontPoint point;
    point.duration = values[0];
    point.jerk_index = values[1];
    point.parameters = split(task, std::vector<double>(values.begin() + 2, values.end()));
    front.push_back(std::move(point));
  }
  if (front.empty()) return Error{name + ": no front points"};
  return front;
}

}  // namespace mqrbf::planner
