#pragma once
// The ARMv7-M SysTick timer as a free-running 24-bit down-counter on the processor
// clock. On silicon it counts cycles; in qemu with -icount shift=0 the virtual clock
// advances 1 ns per instruction and SysTick ticks at the board's 25 MHz, so it counts
// instructions / 40 — the example calibrates that against a loop of known length
// rather than trusting the constant. qemu has no DWT cycle counter (CYCCNT reads 0).

#include <cstdint>

namespace mqrbf::example {

class SysTick {
 public:
  static constexpr std::uint32_t kMask = 0x00FFFFFFu;

  // Reload at the maximum, processor clock, no interrupt, enabled.
  static void start() {
    registers().reload = kMask;
    registers().current = 0;  // any write clears it
    registers().control = kClockSourceProcessor | kEnable;
  }
  static std::uint32_t now() { return registers().current; }
  // Ticks from `earlier` to `later` (it counts down); correct across one wrap.
  static std::uint32_t elapsed(std::uint32_t earlier, std::uint32_t later) { return (earlier - later) & kMask; }

 private:
  struct Registers {
    std::uint32_t control;
    std::uint32_t reload;
    std::uint32_t current;
    std::uint32_t calibration;
  };
  static constexpr std::uint32_t kAddress = 0xE000E010u;
  static constexpr std::uint32_t kEnable = 1u << 0;
  static constexpr std::uint32_t kClockSourceProcessor = 1u << 2;

  static volatile Registers& registers() { return *reinterpret_cast<volatile Registers*>(kAddress); }
};

}  // namespace mqrbf::example
