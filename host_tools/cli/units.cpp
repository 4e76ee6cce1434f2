#include "units.hpp"

#include <charconv>
#include <cmath>
#include <span>
#include <string_view>

#include "mqrbf/planner/escape.hpp"
#include "mqrbf/planner/text_format.hpp"

namespace mqrbf::cli {
namespace {

struct Unit {
  std::string_view suffix;
  double scale;
};

// "1.5" → 1.5; the whole text must be the number (no sign games: "+1" and " 1" are refused).
bool parse_number(std::string_view text, double& value) {
  if (text.empty() || text.front() == '+') return false;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc{} && ptr == text.data() + text.size();
}

// Splits "250us" into 250 and the unit's scale; a bare number has scale `bare`.
bool parse_quantity(std::string_view text, std::span<const Unit> units, double bare, double& value, bool& had_unit) {
  for (const Unit& unit : units) {
    if (text.size() > unit.suffix.size() && text.ends_with(unit.suffix)) {
      std::string_view number = text.substr(0, text.size() - unit.suffix.size());
      if (number.ends_with(' ')) number.remove_suffix(1);  // "1 ms", as people write it
      if (!parse_number(number, value)) return false;
      value *= unit.scale;
      had_unit = true;
      return true;
    }
  }
  had_unit = false;
  if (!parse_number(text, value)) return false;
  value *= bare;
  return true;
}

// Longest suffixes first: "ms" and "us" end in "s".
constexpr Unit kTimeUnits[] = {{"ns", 1e-9}, {"us", 1e-6}, {"\xC2\xB5s", 1e-6}, {"ms", 1e-3}, {"s", 1.0}};
constexpr Unit kRateUnits[] = {{"kHz", 1e3}, {"Hz", 1.0}};

std::string quoted(const std::string& text) { return planner::escape::for_message(text); }

}  // namespace

planner::Result<double> parse_seconds(const std::string& text, const std::string& flag, BareNumber bare) {
  double seconds = 0.0;
  bool had_unit = false;
  if (!parse_quantity(text, kTimeUnits, 1.0, seconds, had_unit)) {
    return planner::Error{flag + ": " + quoted(text) + " is not a duration (e.g. 1ms, 250us, 0.001s" +
                          (bare == BareNumber::seconds ? "; a bare number is seconds)" : ")")};
  }
  if (!had_unit && bare == BareNumber::refused) {
    return planner::Error{flag + ": " + quoted(text) + " has no unit; write " + text + "ms or " + text +
                          "s (a period or time-out carries its unit)"};
  }
  if (!(seconds > 0.0) || !std::isfinite(seconds)) {
    return planner::Error{flag + ": " + quoted(text) + ": must be a positive duration"};
  }
  return seconds;
}

planner::Result<hal::Nanoseconds> parse_duration(const std::string& text, const std::string& flag, BareNumber bare) {
  const planner::Result<double> seconds = parse_seconds(text, flag, bare);
  if (!seconds) return seconds.error();
  const double ns = *seconds * 1e9;
  if (ns > 1e15) return planner::Error{flag + ": " + quoted(text) + " is longer than 10^6 s"};
  if (ns < 0.5 || std::fabs(ns - std::round(ns)) > 1e-6 * ns) {
    return planner::Error{flag + ": " + quoted(text) + " is not a whole number of nanoseconds"};
  }
  return static_cast<hal::Nanoseconds>(std::llround(ns));
}

planner::Result<double> parse_rate(const std::string& text, const std::string& flag) {
  double hz = 0.0;
  bool had_unit = false;
  if (!parse_quantity(text, kRateUnits, 1.0, hz, had_unit)) {
    return planner::Error{flag + ": " + quoted(text) + " is not a rate (e.g. 1kHz, 100Hz; a bare number is Hz)"};
  }
  if (!(hz > 0.0) || !std::isfinite(hz))
    return planner::Error{flag + ": " + quoted(text) + ": must be a positive rate"};
  return hz;
}

std::string format_duration(hal::Nanoseconds ns) {
  if (ns >= hal::kNanosecondsPerMillisecond) {
    return planner::printf_string("%.3f ms", static_cast<double>(ns) / 1e6);
  }
  if (ns >= hal::kNanosecondsPerMicrosecond) {
    return planner::printf_string("%.1f us", static_cast<double>(ns) / 1e3);
  }
  return planner::printf_string("%lld ns", static_cast<long long>(ns));
}

}  // namespace mqrbf::cli
