#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "blob_report.hpp"
#include "commands.hpp"
#include "mqrbf/planner/export.hpp"
#include "mqrbf/planner/task.hpp"

namespace mqrbf::cli {
namespace {

const char* form_name(BasisForm form) { return form == BasisForm::paper ? "paper" : "hermite"; }

int run(const std::string& path) {
  const planner::Result<std::vector<std::byte>> bytes = planner::read_binary_file(path);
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
  char line[256];
  std::snprintf(line, sizeof line, "%s: valid trajectory blob, format version %u, %zu bytes, CRC-32 0x%08x\n",
                path.c_str(), unsigned{kBlobVersion}, view.size, view.crc);
  out << line;
  out << "  scalar " << planner::to_string({view.scalar, view.fraction_bits}) << ", kernel "
      << planner::to_string(view.kernel) << ", form " << form_name(view.form) << ", units " << unit << "\n";
  std::snprintf(line, sizeof line, "  %u joints (lane stride %u), %u knots, %u basis terms per joint, T = %.9g s\n",
                unsigned{view.joint_count}, unsigned{view.lane_stride}, unsigned{view.knot_count},
                unsigned{view.row_count}, static_cast<double>(view.duration_ns) * 1e-9);
  out << line;
  out << "  knots:";
  for (double x : c.knots) {
    std::snprintf(line, sizeof line, " %.9g", x);
    out << line;
  }
  out << "\n  joint  sigma        v_max        a_max        j_max\n";
  for (std::size_t j = 0; j < c.joint_count(); ++j) {
    if (c.limits) {
      std::snprintf(line, sizeof line, "  %-5zu  %-11.6g  %-11.6g  %-11.6g  %-11.6g\n", j + 1, c.sigma[j],
                    c.limits->velocity[j], c.limits->acceleration[j], c.limits->jerk[j]);
    } else {
      std::snprintf(line, sizeof line, "  %-5zu  %-11.6g  (no limits)\n", j + 1, c.sigma[j]);
    }
    out << line;
  }
  out << "  terms (order, then centre:weight per joint):\n";
  for (std::size_t r = 0; r < c.orders.size(); ++r) {
    std::snprintf(line, sizeof line, "  %2zu  order %u ", r, unsigned{c.orders[r]});
    out << line;
    for (std::size_t j = 0; j < c.joint_count(); ++j) {
      std::snprintf(line, sizeof line, " %.6g:%.6g", c.centers[r][j], c.weights[r][j]);
      out << line;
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
