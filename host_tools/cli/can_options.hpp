#pragma once
// Flags shared by `mqrbf run` and `mqrbf drive-sim`: node lists, durations, the
// interface. Each parser returns the value or the one-line message for report_error.

#include <cstdint>
#include <string>
#include <vector>

#include "mqrbf/hal/clock.hpp"
#include "mqrbf/planner/result.hpp"

namespace mqrbf::cli {

// "1-6", "3", "1,2,5" → node-ids 1…127, distinct, in the order given.
planner::Result<std::vector<std::uint8_t>> parse_nodes(const std::string& text, const std::string& flag);

// "1ms", "500us", "2.5ms", "0.25s", "250000ns" → nanoseconds (> 0, whole nanoseconds).
planner::Result<hal::Nanoseconds> parse_duration(const std::string& text, const std::string& flag);

// "1.5 ms", "250 us", "12 ns": a duration for people.
std::string format_duration(hal::Nanoseconds ns);

}  // namespace mqrbf::cli
