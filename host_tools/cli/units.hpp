#pragma once
// The one reading of times and rates on the command line, for every flag of every command
// (README, "Command-line conventions"):
//  - a duration is a number and a unit, ns, us (or µs), ms or s: 1ms, 250us, 0.001s.
//    A time of the motion (--total-time, --front-time, --intervals) may be a bare
//    number: seconds, as in the task file. A period or time-out (run, drive-sim,
//    verify --period) must carry its unit, as in the bus file: a bare number there was
//    milliseconds (verify --period 0.1) or refused (run --period), and read as seconds it
//    would run a controller a thousand times slower, so it is refused, never guessed;
//  - a rate is a number and Hz or kHz: 100Hz, 1kHz; a bare number is Hz.
// Each parser returns the value or the one-line message naming the flag.

#include <string>

#include "mqrbf/hal/clock.hpp"
#include "mqrbf/planner/result.hpp"

namespace mqrbf::cli {

// What a number without a unit means: seconds, or nothing (refused with the hint).
enum class BareNumber { seconds, refused };

// Seconds, positive and finite (the times of a motion: --total-time 9.0971, 9097.1ms).
planner::Result<double> parse_seconds(const std::string& text, const std::string& flag,
                                      BareNumber bare = BareNumber::seconds);

// Whole nanoseconds, positive, at most 10^15 ns (periods and time-outs: 1ms, 250us).
planner::Result<hal::Nanoseconds> parse_duration(const std::string& text, const std::string& flag,
                                                 BareNumber bare = BareNumber::refused);

// Hz, positive and finite: 1kHz, 100Hz, 500.
planner::Result<double> parse_rate(const std::string& text, const std::string& flag);

// "1.500 ms", "250.0 us", "12 ns": a duration for people.
std::string format_duration(hal::Nanoseconds ns);

}  // namespace mqrbf::cli
