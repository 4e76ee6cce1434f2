#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "blob_report.hpp"
#include "commands.hpp"
#include "input_kind.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/optimize.hpp"
#include "mqrbf/planner/plan_file.hpp"
#include "mqrbf/planner/safety.hpp"
#include "mqrbf/planner/sampling.hpp"
#include "mqrbf/planner/text_format.hpp"
#include "progress.hpp"
#include "units.hpp"

namespace mqrbf::cli {
namespace {

using planner::printf_string;

struct VerifyCommandOptions {
  std::string input;       // PLAN.json or blob
  std::string task_path;   // --limits: what to check against instead of what the input carries
  std::string scalar;      // empty: a blob's own format; a plan is then checked in double only
  std::string plan_path;   // a blob's plan: the reference for its numeric error, and its waypoints
  std::string period = "1ms";
  double position_tolerance = 1e-3;
  double derivative_tolerance = 0.01;
  bool quiet = false;
  bool json = false;
};

// What is verified: the trajectory as the controller will run it, what it must do, and
// for the numeric check the blob in the target format with its double reference.
struct Subject {
  planner::Trajectory trajectory;
  planner::SafetyExpectations expectations;
  std::string expectations_source;  // where the limits came from, for the report
  std::string reference_name;       // the numeric check's reference
  std::optional<planner::Trajectory> reference;
  std::vector<std::byte> blob_bytes;            // the blob to evaluate as stored, or
  std::optional<planner::BlobContents> encode;  // the numbers to encode in the target format first
};

// "TASK.yaml: <field>: ..." when the task cannot be compared with the plan.
std::optional<std::string> mismatch(const planner::Task& task, const planner::Trajectory& trajectory,
                                    bool names_known) {
  const std::string& source = task.source;
  if (task.units != trajectory.units) {
    return source + ": units: the task is in " + std::string(to_string(task.units)) + ", the plan in " +
           std::string(to_string(trajectory.units)) + "; its limits would be compared in the wrong unit";
  }
  if (task.joint_count() != trajectory.joint_count()) {
    return source + ": joints: the task has " + std::to_string(task.joint_count()) + ", the plan " +
           std::to_string(trajectory.joint_count());
  }
  if (names_known) {
    for (int j = 0; j < task.joint_count(); ++j) {
      if (task.joints[static_cast<std::size_t>(j)] != trajectory.joint_name(j)) {
        return source + ": joints[" + std::to_string(j) + "]: the task names it '" +
               task.joints[static_cast<std::size_t>(j)] + "', the plan '" + std::string(trajectory.joint_name(j)) + "'";
      }
    }
  }
  if (!task.limits) return source + ": limits: missing; verify --limits needs a task with limits";
  if (task.knot_count() != static_cast<int>(trajectory.knots.size())) {
    return source + ": waypoints: the task has " + std::to_string(task.knot_count()) + ", the plan " +
           std::to_string(trajectory.knots.size()) + " knots";
  }
  return std::nullopt;
}

// Loads the input (and --plan) into a Subject, or returns the one-line error.
planner::Result<Subject> load_subject(const VerifyCommandOptions& options,
                                      const std::optional<planner::ScalarChoice>& scalar) {
  planner::Result<std::vector<std::byte>> bytes =
      read_input(options.input, {InputKind::plan, InputKind::blob}, "mqrbf verify");
  if (!bytes) return bytes.error();
  Subject subject;
  bool names_known = true;
  if (looks_like_blob(*bytes)) {
    BlobView stored;
    if (const Status status = parse_blob(*bytes, stored); !status.ok()) {
      return planner::Error{invalid_blob_message(options.input, status)};
    }
    planner::BlobContents contents = planner::decode_blob(stored);
    subject.trajectory = planner::trajectory_of(contents);
    subject.expectations.limits = contents.limits;
    subject.expectations_source = options.input;
    subject.reference_name = "its own numbers in double";
    names_known = false;
    if (!options.plan_path.empty()) {
      planner::Result<planner::Plan> plan = load_plan_for(options.plan_path, "mqrbf verify --plan");
      if (!plan) return plan.error();
      if (plan->trajectory.units != subject.trajectory.units) {
        return planner::Error{options.plan_path + ": units: the plan is in " +
                              std::string(to_string(plan->trajectory.units)) + ", the blob in " +
                              std::string(to_string(subject.trajectory.units))};
      }
      if (plan->trajectory.joint_count() != subject.trajectory.joint_count()) {
        return planner::Error{options.plan_path + ": joints: the plan has " +
                              std::to_string(plan->trajectory.joint_count()) + ", the blob " +
                              std::to_string(subject.trajectory.joint_count())};
      }
      if (plan->waypoints && plan->waypoints->rows() == static_cast<Eigen::Index>(subject.trajectory.knots.size())) {
        subject.expectations.waypoints = plan->waypoints;
      }
      subject.expectations.boundary = plan->boundary;
      if (!subject.expectations.limits) {
        subject.expectations.limits = plan->limits;
        subject.expectations_source = options.plan_path;
      }
      subject.reference_name = options.plan_path;
      subject.reference = std::move(plan->trajectory);
    } else {
      subject.reference = subject.trajectory;
    }
    if (scalar && !(*scalar == planner::ScalarChoice{stored.scalar, stored.fraction_bits})) {
      contents.scalar = *scalar;
      subject.encode = std::move(contents);
    } else {
      subject.blob_bytes = std::move(bytes).value();
    }
  } else {
    if (!options.plan_path.empty()) {
      return planner::Error{"--plan: only with a blob (" + options.input + " is a plan)"};
    }
    const std::string text(reinterpret_cast<const char*>(bytes->data()), bytes->size());
    planner::Result<planner::Plan> plan = planner::parse_plan(text, options.input);
    if (!plan) return plan.error();
    subject.expectations = {plan->limits, plan->waypoints, plan->boundary};
    subject.expectations_source = options.input;
    subject.reference_name = options.input;
    if (scalar) {
      // The plan as export would write it in that format.
      planner::Result<planner::BlobContents> contents =
          planner::blob_contents(plan->trajectory, plan->limits, *scalar);
      if (!contents) return planner::Error{options.input + ": " + contents.error().message};
      subject.encode = std::move(contents).value();
      subject.reference = plan->trajectory;
    }
    subject.trajectory = std::move(plan->trajectory);
  }
  if (!options.task_path.empty()) {
    planner::Result<planner::Task> task = load_task_for(options.task_path, "mqrbf verify --limits");
    if (!task) return task.error();
    if (std::optional<std::string> error = mismatch(*task, subject.trajectory, names_known)) {
      return planner::Error{*error};
    }
    subject.expectations = {task->limits, task->waypoints, task->boundary};
    subject.expectations_source = options.task_path;
  }
  return subject;
}

void print_limits(std::ostream& out, const planner::SafetyReport& report, const planner::Trajectory& trajectory,
                  const std::string& source) {
  if (!report.limits_checked()) {
    out << "limits: none (neither the input nor a task gives them; add --limits TASK.yaml)\n";
    return;
  }
  out << "limits from " << source << (report.numeric ? " (peak includes the numeric error below)" : "") << "\n";
  out << "  joint     quantity      unit         peak        limit   margin   at t [s]\n";
  for (const planner::LimitCheck& check : report.limits) {
    out << printf_string("  %-8s  %-12s  %-9s  %11.5g  %11.5g  %6.1f %%  %9.4f%s\n",
                         planner::escape::visible(trajectory.joint_name(check.joint)).c_str(),
                         std::string(planner::derivative_name(check.order)).c_str(),
                         planner::unit_of_order(trajectory.units, check.order).c_str(),
                         check.peak + check.numeric_error, check.limit, 100.0 * check.margin(), check.time,
                         check.holds() ? "" : "  EXCEEDED");
  }
  const planner::LimitCheck& tightest = *report.tightest_limit();
  out << "  tightest: " << planner::escape::visible(trajectory.joint_name(tightest.joint)) << " " << planner::derivative_name(tightest.order)
      << ", " << printf_string("%.1f", 100.0 * tightest.margin()) << " % of the limit left at t = "
      << printf_string("%.4f", tightest.time) << " s\n";
}

void print_ends(std::ostream& out, const planner::SafetyReport& report, const planner::Trajectory& trajectory,
                bool recorded) {
  if (!recorded) {
    out << "end conditions: not checked (the input does not record them; add --limits TASK.yaml)\n";
    return;
  }
  if (report.ends.empty()) {
    out << "end conditions: none prescribed\n";
    return;
  }
  int failed = 0;
  for (const planner::EndCheck& check : report.ends) failed += check.holds() ? 0 : 1;
  const planner::EndCheck& worst = *report.worst_end();
  out << "end conditions: " << report.ends.size() - static_cast<std::size_t>(failed) << " of " << report.ends.size()
      << " met; largest deviation " << printf_string("%.3g", worst.deviation()) << " "
      << planner::unit_of_order(trajectory.units, worst.order) << " (" << planner::escape::visible(trajectory.joint_name(worst.joint)) << " "
      << planner::derivative_name(worst.order) << " at the " << (worst.at_end ? "end" : "start") << ", tolerance "
      << printf_string("%.3g", worst.tolerance) << ")\n";
}

void print_waypoints(std::ostream& out, const planner::SafetyReport& report, const planner::Trajectory& trajectory) {
  const planner::WaypointCheck* worst = report.worst_waypoint();
  if (!worst) {
    out << "waypoints: not checked (the input does not record them; add --limits TASK.yaml)\n";
    return;
  }
  std::size_t met = 0;
  for (const planner::WaypointCheck& check : report.waypoints) met += check.residual <= report.position_tolerance;
  out << "waypoints: " << met << " of " << report.waypoints.size() << " met; largest residual "
      << printf_string("%.3g", worst->residual) << " " << to_string(trajectory.units) << " ("
      << planner::escape::visible(trajectory.joint_name(worst->joint)) << " at waypoint " << worst->knot + 1 << ", tolerance "
      << printf_string("%.3g", report.position_tolerance) << ")\n";
}

// The same report for scripts and CI gates: field names are a contract.
std::string report_json(const VerifyCommandOptions& options, const Subject& subject,
                        const planner::SafetyReport& report) {
  using json = nlohmann::ordered_json;
  const planner::Trajectory& t = subject.trajectory;
  const auto name = [&t](int joint) { return std::string(t.joint_name(joint)); };
  json limits = nullptr;
  if (report.limits_checked()) {
    limits = json::array();
    for (const planner::LimitCheck& c : report.limits) {
      limits.push_back({{"joint", name(c.joint)},
                        {"quantity", planner::derivative_name(c.order)},
                        {"unit", planner::unit_of_order(t.units, c.order)},
                        {"peak", c.peak + c.numeric_error},
                        {"limit", c.limit},
                        {"margin", c.margin()},
                        {"time", c.time},
                        {"holds", c.holds()}});
    }
  }
  json ends = nullptr;
  if (subject.expectations.boundary) {
    ends = json::array();
    for (const planner::EndCheck& c : report.ends) {
      ends.push_back({{"joint", name(c.joint)},
                      {"quantity", planner::derivative_name(c.order)},
                      {"at", c.at_end ? "end" : "start"},
                      {"required", c.required},
                      {"actual", c.actual},
                      {"tolerance", c.tolerance},
                      {"holds", c.holds()}});
    }
  }
  json waypoints = nullptr;
  if (!report.waypoints.empty()) {
    waypoints = json::array();
    for (const planner::WaypointCheck& c : report.waypoints) {
      waypoints.push_back({{"joint", name(c.joint)},
                           {"waypoint", c.knot + 1},
                           {"residual", c.residual},
                           {"holds", c.residual <= report.position_tolerance}});
    }
  }
  json numeric = nullptr;
  if (report.numeric) {
    const planner::VerifyReport& n = *report.numeric;
    numeric = {{"scalar", planner::to_string(n.scalar)},
               {"reference", subject.reference_name},
               {"samples", n.samples},
               {"period", n.period_s},
               {"max_error", {{"q", n.max_error[0]}, {"v", n.max_error[1]}, {"a", n.max_error[2]}, {"j", n.max_error[3]}}},
               {"within_tolerance", n.within_tolerance()}};
  }
  const std::string failure = report.first_failure();
  const json root = {{"input", options.input},
                     {"units", to_string(t.units)},
                     {"T", t.duration()},
                     {"safe", failure.empty()},
                     {"failure", failure.empty() ? json(nullptr) : json(failure)},
                     {"limits_from", report.limits_checked() ? json(subject.expectations_source) : json(nullptr)},
                     {"limits", std::move(limits)},
                     {"end_conditions", std::move(ends)},
                     {"waypoints", std::move(waypoints)},
                     {"position_tolerance", report.position_tolerance},
                     {"numeric", std::move(numeric)}};
  // The input is a file name: any bytes. JSON holds Unicode only (U+FFFD for the rest).
  return root.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

int run(const VerifyCommandOptions& options) {
  std::optional<planner::ScalarChoice> scalar;
  if (!options.scalar.empty()) {
    scalar = planner::parse_scalar(options.scalar);
    if (!scalar) {
      return report_error("--scalar: '" + options.scalar + "' is not a number format (double, float, q<I>.<F>)",
                          kExitBadInput);
    }
  }
  // parse_duration's 10^6 s cap: longer than any blob (kMaxBlobDurationNs), and its
  // nanoseconds cannot overflow.
  const planner::Result<hal::Nanoseconds> period = parse_duration(options.period, "--period");
  if (!period) return report_error(period.error().message, kExitBadInput);
  if (!(options.position_tolerance > 0.0) || !(options.derivative_tolerance > 0.0)) {
    return report_error("--position-tolerance, --derivative-tolerance: must be positive", kExitBadInput);
  }
  planner::Result<Subject> loaded = load_subject(options, scalar);
  if (!loaded) return report_error(loaded.error().message, kExitBadInput);
  Subject& subject = *loaded;

  if (subject.encode) {
    // A format that cannot hold the numbers fails the verification; the input was fine.
    planner::Result<std::vector<std::byte>> encoded = planner::encode_blob(*subject.encode);
    if (!encoded) {
      return report_error(options.input + ": in " + to_string(subject.encode->scalar) + ": " +
                              encoded.error().message,
                          kExitRejected);
    }
    subject.blob_bytes = std::move(encoded).value();
  }
  std::optional<planner::VerifyReport> numeric;
  if (!subject.blob_bytes.empty()) {
    BlobView view;
    if (const Status status = parse_blob(subject.blob_bytes, view); !status.ok()) {
      return report_error(invalid_blob_message(options.input, status), kExitBadInput);
    }
    planner::VerifyOptions verify_options;
    verify_options.period_ns = *period;
    verify_options.position_tolerance = options.position_tolerance;
    verify_options.derivative_tolerance = options.derivative_tolerance;
    Progress progress("verify", options.quiet);
    verify_options.progress = [&progress](std::size_t done, std::size_t total) {
      progress.update(static_cast<int>(done), static_cast<int>(total));
    };
    planner::Result<planner::VerifyReport> verified = planner::verify_blob(view, *subject.reference, verify_options);
    if (!verified) return report_error(options.input + ": " + verified.error().message, kExitBadInput);
    numeric = *verified;
  }

  const planner::SafetyTolerances tolerances{options.position_tolerance, options.derivative_tolerance};
  const planner::SafetyReport report =
      planner::check_safety(subject.trajectory, subject.expectations, tolerances, numeric);

  const std::string failure = report.first_failure();
  const int status = failure.empty() ? kExitOk : kExitRejected;
  if (options.json) {
    std::cout << report_json(options, subject, report);
    return status;
  }
  const planner::Trajectory& t = subject.trajectory;
  std::ostringstream out;
  out << options.input << ": " << t.joint_count() << " joints, " << t.knots.size() << " knots, T = "
      << printf_string("%.6g", t.duration()) << " s, " << to_string(t.units) << " (" << planner::to_string(t.form) << ", "
      << planner::to_string(t.kernel) << ")\n";
  print_limits(out, report, t, subject.expectations_source);
  print_ends(out, report, t, subject.expectations.boundary.has_value());
  print_waypoints(out, report, t);
  if (numeric) {
    out << "numeric error against " << subject.reference_name << ":\n";
    print_error_table(out, *numeric, t.units == planner::Units::deg ? AngleUnits::deg : AngleUnits::rad);
  } else {
    out << "numeric error: not checked (a plan is exact in double; add --scalar float|q<I>.<F> for the controller's "
           "format)\n";
  }
  out << (failure.empty() ? "verdict: safe to run\n" : "verdict: NOT SAFE TO RUN: " + failure + "\n");
  std::cout << out.str();
  return status;
}

}  // namespace

Runner add_verify_command(CLI::App& app) {
  auto options = std::make_shared<VerifyCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "verify", "Say whether a plan or blob is safe to run: every limit with its peak, margin and time of the peak; "
                "end conditions; waypoint residuals; the evaluator's error in the controller's number format");
  command->footer(
      "Examples:\n"
      "  mqrbf verify puma.plan.json --limits examples/puma560.yaml --scalar float\n"
      "  mqrbf verify puma.mqt --plan puma.plan.json\n"
      "Peaks are exact (roots of the next derivative), not sampled. With a target format the evaluator runs\n"
      "on the control grid (--period) and its largest error is added to every peak.\n"
      "Exit status 0 safe to run, 1 not safe (or nothing to check against), 2 bad input.");
  command->add_option("input", options->input, "PLAN.json or trajectory blob (.mqt)")->required();
  command->add_option("--limits", options->task_path,
                      "Task file whose limits, waypoints and end conditions to check against "
                      "(default: those the input carries)");
  command->add_option("--scalar", options->scalar,
                      "Number format to evaluate in (default: a blob's own; a plan: none, double only)");
  command->add_option("--plan", options->plan_path,
                      "With a blob: the plan it came from (reference for the numeric error, waypoints)");
  command->add_option("--period", options->period, "Control grid step, a duration (500us, 1ms)")
      ->type_name("DURATION")
      ->capture_default_str();
  command->add_option("--position-tolerance", options->position_tolerance,
                      "Waypoint residual and position error, in the plan's unit")
      ->capture_default_str();
  command->add_option("--derivative-tolerance", options->derivative_tolerance,
                      "End-condition deviation and derivative error, share of the limit")
      ->capture_default_str();
  command->add_flag("-q,--quiet", options->quiet, "No progress bar");
  command->add_flag("--json", options->json, "The report as JSON on stdout (the exit status is the same)");
  return [options] { return run(*options); };
}

}  // namespace mqrbf::cli
