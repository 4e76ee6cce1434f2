#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "blob_report.hpp"
#include "commands.hpp"
#include "input_kind.hpp"
#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/task.hpp"
#include "mqrbf/planner/text_format.hpp"

namespace mqrbf::cli {
namespace {

using planner::printf_string;

const char* form_name(BasisForm form) { return form == BasisForm::paper ? "paper" : "hermite"; }

int run(const std::string& path) {
  const planner::Result<std::vector<std::byte>> bytes = read_input(path, {InputKind::blob}, "mqrbf inspect");
  if (!bytes) {
    return report_error(bytes.error().message, kExitBadInput);
  }
  BlobView view;
  if (const Status status = parse_blob(*bytes, view); !status.ok()) {
    return report_error(invalid_blob_message(path, status), kExitBadInput);
  }
  const planner::BlobContents c = planner::decode_blob(view);
  const char* unit = view.units == AngleUnits::deg ? "deg" : "rad";
  std::ostringstream out;
  out << printf_string("%s: valid trajectory blob, format version %u, %zu bytes, CRC-32 0x%08x\n",
                       planner::escape::visible(path).c_str(), unsigned{kBlobVersion}, view.size, view.crc);
  out << "  scalar " << planner::to_string({view.scalar, view.fraction_bits}) << ", kernel "
      << planner::to_string(view.kernel) << ", form " << form_name(view.form) << ", units " << unit << "\n";
  out << printf_string("  %u joints (lane stride %u), %u knots, %u basis terms per joint, T = %.9g s\n",
                       unsigned{view.joint_count}, unsigned{view.lane_stride}, unsigned{view.knot_count},
                       unsigned{view.row_count}, static_cast<double>(view.duration_ns) * 1e-9);
  out << "  knots:";
  for (double x : c.knots) out << printf_string(" %.9g", x);
  out << "\n  joint  sigma        v_max        a_max        j_max\n";
  for (std::size_t j = 0; j < c.joint_count(); ++j) {
    if (c.limits) {
      out << printf_string("  %-5zu  %-11.6g  %-11.6g  %-11.6g  %-11.6g\n", j + 1, c.sigma[j], c.limits->velocity[j],
                           c.limits->acceleration[j], c.limits->jerk[j]);
    } else {
      out << printf_string("  %-5zu  %-11.6g  (no limits)\n", j + 1, c.sigma[j]);
    }
  }
  out << "  terms (order, then centre:weight per joint):\n";
  for (std::size_t r = 0; r < c.orders.size(); ++r) {
    out << printf_string("  %2zu  order %u ", r, unsigned{c.orders[r]});
    for (std::size_t j = 0; j < c.joint_count(); ++j) {
      out << printf_string(" %.6g:%.6g", c.centers[r][j], c.weights[r][j]);
    }
    out << "\n";
  }
  std::cout << out.str();
  return kExitOk;
}

}  // namespace

Runner add_inspect_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* command = app.add_subcommand("inspect", "Print what a trajectory blob holds and whether it is valid");
  command->footer("Example:\n  mqrbf inspect puma.mqt\nExits 2 with the parser's error on an invalid blob.");
  command->add_option("blob", *path, "Trajectory blob (.mqt)")->required();
  return [path] { return run(*path); };
}

}  // namespace mqrbf::cli
