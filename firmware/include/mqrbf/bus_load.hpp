#pragma once
// How much of the bus a configuration takes, with worst-case bit stuffing, and whether
// it fits a budget. Bandwidth is a hard limit here: six drives with two classic PDOs at
// 1 kHz do not fit a 1 Mbit/s bus at all, and a loop that would saturate its bus must
// be refused before it starts (docs/can-protocol.md, "Bus load").
//
// Frame lengths, in bits on the wire including the 3-bit intermission:
//   classic, 11-bit id, n data bytes: 47 + 8n unstuffed, 55 + 10n with worst-case
//     stuffing (can-utils' canframelen.h CFL_WORSTCASE; Linux's can_frame_bits()).
//   CAN FD, 11-bit id, n data bytes (n a valid FD length): the dynamically stuffed part
//     (22 + 8n header and data bits, worst case one stuff bit per 4 after the first),
//     the CRC field with its fixed stuff bits (28 bits up to 16 bytes, 33 above), and
//     12 bits of ACK, EOF and intermission (Linux's can_frame_bits(true, …)). With the
//     bit-rate switch, SOF…BRS (17 bits + 4 stuff bits), the CRC delimiter and the 12
//     trailing bits (34 in all) run at the nominal bit rate, the rest at the data rate.
// Integer arithmetic throughout (picoseconds and parts per million), so that the
// numbers the tests expect are exact.

#include <cstdint>

#include "mqrbf/drive_protocol.hpp"
#include "mqrbf/hal/clock.hpp"

namespace mqrbf::control {

constexpr std::uint32_t classic_frame_bits_unstuffed(std::uint32_t payload) { return 47 + 8 * payload; }
constexpr std::uint32_t classic_frame_bits(std::uint32_t payload) {
  const std::uint32_t stuffable = 35 + 8 * payload;  // SOF … CRC delimiter
  return stuffable + (stuffable - 1) / 4 + 12;
}

struct FdFrameBits {
  std::uint32_t nominal = 0;  // at the nominal (arbitration) bit rate
  std::uint32_t data = 0;     // at the data bit rate (0 without bit-rate switch)
  constexpr std::uint32_t total() const { return nominal + data; }
};
inline constexpr std::uint32_t kFdNominalPhaseBits = 34;
constexpr FdFrameBits fd_frame_bits(std::uint32_t payload, bool bit_rate_switch) {
  const std::uint32_t stuffable = 22 + 8 * payload;
  const std::uint32_t total = stuffable + (stuffable - 1) / 4 + (payload <= 16 ? 28 : 33) + 12;
  return bit_rate_switch ? FdFrameBits{kFdNominalPhaseBits, total - kFdNominalPhaseBits} : FdFrameBits{total, 0};
}

struct BusTiming {
  std::uint32_t nominal_bitrate = 1'000'000;  // bit/s, arbitration phase and classic frames
  std::uint32_t data_bitrate = 5'000'000;     // bit/s, data phase of FD frames with BRS
};

// Time on the wire of one frame, in picoseconds (exact for the usual bit rates).
std::uint64_t classic_frame_ps(std::uint32_t payload, const BusTiming& timing);
std::uint64_t fd_frame_ps(std::uint32_t payload, bool bit_rate_switch, const BusTiming& timing);

// Everything that is on the bus while the loop runs.
struct TrafficConfig {
  Profile profile = Profile::fd;
  std::uint8_t drives = 0;
  hal::Nanoseconds period = hal::kNanosecondsPerMillisecond;
  BusTiming timing{};
  std::uint8_t feedback_every = 1;  // TPDO1 after every N-th SYNC
  hal::Nanoseconds heartbeat_period = 50 * hal::kNanosecondsPerMillisecond;  // 0: no heartbeats
};

inline constexpr std::uint64_t kPartsPerMillion = 1'000'000;

struct BusLoad {
  std::uint64_t sync_ppm = 0;       // SYNC
  std::uint64_t setpoint_ppm = 0;   // RPDOs or FD setpoint frames
  std::uint64_t feedback_ppm = 0;   // the drives' TPDO1
  std::uint64_t heartbeat_ppm = 0;  // the drives' heartbeats
  std::uint64_t cycle_ps = 0;       // bus time per period of SYNC, setpoints and (averaged) TPDO1

  constexpr std::uint64_t controller_ppm() const { return sync_ppm + setpoint_ppm; }
  constexpr std::uint64_t drives_ppm() const { return feedback_ppm + heartbeat_ppm; }
  constexpr std::uint64_t total_ppm() const { return controller_ppm() + drives_ppm(); }
};

// Each share rounded up to the next part per million.
BusLoad bus_load(const TrafficConfig& config);

// What would fit when `config` does not, for the refusal message.
struct FitAdvice {
  hal::Nanoseconds min_period = 0;  // shortest period (whole µs) at which this profile fits; 0: none does
  std::uint64_t single_pdo_ppm = 0;  // cia402_ff only: the load with RPDO1 alone
  std::uint64_t fd_ppm = 0;          // classic profiles only: the load of the fd profile
};
FitAdvice advise_fit(const TrafficConfig& config, std::uint64_t budget_ppm);

}  // namespace mqrbf::control
