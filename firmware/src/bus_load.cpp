#include "mqrbf/bus_load.hpp"

#include <cstdint>

#include "mqrbf/hal/can_frame.hpp"

namespace mqrbf::control {
namespace {

constexpr std::uint64_t kPicosecondsPerSecond = 1'000'000'000'000;
constexpr std::uint64_t kPicosecondsPerNanosecond = 1'000;

std::uint64_t bits_ps(std::uint64_t bits, std::uint32_t bitrate) {
  return (bits * kPicosecondsPerSecond + bitrate - 1) / bitrate;
}

// `count` frames of `frame_ps` each every `interval` ns, in parts per million, rounded up.
std::uint64_t share_ppm(std::uint64_t count, std::uint64_t frame_ps, hal::Nanoseconds interval) {
  if (interval <= 0 || count == 0) {
    return 0;
  }
  const std::uint64_t denominator = static_cast<std::uint64_t>(interval) * kPicosecondsPerNanosecond;
  return (count * frame_ps * kPartsPerMillion + denominator - 1) / denominator;
}

std::uint64_t setpoint_frame_ps(Profile profile, const BusTiming& timing) {
  return profile == Profile::fd ? fd_frame_ps(kFdSetpointSize, true, timing) : classic_frame_ps(8, timing);
}

}  // namespace

std::uint64_t classic_frame_ps(std::uint32_t payload, const BusTiming& timing) {
  return bits_ps(classic_frame_bits(payload), timing.nominal_bitrate);
}

std::uint64_t fd_frame_ps(std::uint32_t payload, bool bit_rate_switch, const BusTiming& timing) {
  const FdFrameBits bits = fd_frame_bits(static_cast<std::uint32_t>(hal::fd_padded_size(payload)), bit_rate_switch);
  return bits_ps(bits.nominal, timing.nominal_bitrate) + (bits.data == 0 ? 0 : bits_ps(bits.data, timing.data_bitrate));
}

BusLoad bus_load(const TrafficConfig& config) {
  BusLoad load;
  if (config.period <= 0 || config.timing.nominal_bitrate == 0 || config.timing.data_bitrate == 0) {
    return load;
  }
  const std::uint64_t drives = config.drives;
  const std::uint64_t every = config.feedback_every == 0 ? 1 : config.feedback_every;
  const std::uint64_t sync_ps = classic_frame_ps(1, config.timing);
  const std::uint64_t setpoints_ps = drives * frames_per_drive(config.profile) * setpoint_frame_ps(config.profile, config.timing);
  const std::uint64_t feedback_ps = drives * classic_frame_ps(kTpdo1Size, config.timing);
  load.sync_ppm = share_ppm(1, sync_ps, config.period);
  load.setpoint_ppm = share_ppm(1, setpoints_ps, config.period);
  load.feedback_ppm = share_ppm(1, feedback_ps, config.period * static_cast<hal::Nanoseconds>(every));
  load.heartbeat_ppm = share_ppm(drives, classic_frame_ps(1, config.timing), config.heartbeat_period);
  load.cycle_ps = sync_ps + setpoints_ps + (feedback_ps + every - 1) / every;
  return load;
}

FitAdvice advise_fit(const TrafficConfig& config, std::uint64_t budget_ppm) {
  FitAdvice advice;
  const BusLoad load = bus_load(config);
  // load(P) = cycle_ps / P + heartbeats: solve for the period that meets the budget.
  if (budget_ppm > load.heartbeat_ppm) {
    const std::uint64_t room = budget_ppm - load.heartbeat_ppm;
    const std::uint64_t min_ns = (load.cycle_ps * kPartsPerMillion / kPicosecondsPerNanosecond + room - 1) / room;
    const std::uint64_t us = (min_ns + 999) / 1000;
    advice.min_period = static_cast<hal::Nanoseconds>(us) * hal::kNanosecondsPerMicrosecond;
  }
  TrafficConfig other = config;
  if (config.profile == Profile::cia402_ff) {
    other.profile = Profile::cia402;
    advice.single_pdo_ppm = bus_load(other).total_ppm();
  }
  if (config.profile != Profile::fd) {
    other.profile = Profile::fd;
    advice.fd_ppm = bus_load(other).total_ppm();
  }
  return advice;
}

}  // namespace mqrbf::control
