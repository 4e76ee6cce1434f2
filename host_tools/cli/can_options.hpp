#pragma once
// Flags shared by `mqrbf run` and `mqrbf drive-sim`: node lists (durations are in
// units.hpp). Each parser returns the value or the one-line message for report_error.

#include <cstdint>
#include <string>
#include <vector>

#include "mqrbf/hal/clock.hpp"
#include "mqrbf/planner/result.hpp"
#include "units.hpp"  // parse_duration, format_duration

namespace mqrbf::cli {

// "1-6", "3", "1,2,5" → node-ids 1…127, distinct, in the order given.
planner::Result<std::vector<std::uint8_t>> parse_nodes(const std::string& text, const std::string& flag);

}  // namespace mqrbf::cli
