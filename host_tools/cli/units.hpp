#pragma once
// The one reading of times and rates on the command line, for every flag of every command
// (README, "Command-line conventions"):
//  - a duration is a number and a unit, ns, us (or µs), ms or s: 1ms, 250us, 0.001s;
//    a bare number is seconds, as --total-time has always been;
//  - a rate is a number and Hz or kHz: 100Hz, 1kHz; a bare number is Hz.
// Each parser returns the value or the one-line message naming the flag.

#include <string>

#include "mqrbf/hal/clock.hpp"
#include "mqrbf/planner/result.hpp"

namespace mqrbf::cli {

// What a number without a unit means. `legacy_milliseconds`: the flag used to read it as
// milliseconds (verify --period, drive-sim --heartbeat); it is refused with a hint rather
// than read as seconds, so an old script does not silently run a thousand times slower.
enum class BareNumber { seconds, legacy_milliseconds };

// Seconds, positive and finite (the times of a motion: --total-time 9.0971, 9097.1ms).
planner::Result<double> parse_seconds(const std::string& text, const std::string& flag,
                                      BareNumber bare = BareNumber::seconds);

// Whole nanoseconds, positive, at most 10^15 ns (periods and time-outs: 1ms, 250us).
planner::Result<hal::Nanoseconds> parse_duration(const std::string& text, const std::string& flag,
                                                 BareNumber bare = BareNumber::seconds);

// Hz, positive and finite: 1kHz, 100Hz, 500.
planner::Result<double> parse_rate(const std::string& text, const std::string& flag);

// "1.500 ms", "250.0 us", "12 ns": a duration for people.
std::string format_duration(hal::Nanoseconds ns);

}  // namespace mqrbf::cli
