#include "semihosting.hpp"

namespace mqrbf::example::semihosting {
namespace {

enum class Operation : std::uint32_t {
  write0 = 0x04,
  exit_extended = 0x20,
};

// Reason codes of SYS_EXIT: a normal application exit carries the status.
constexpr std::uint32_t kApplicationExit = 0x20026;

std::uint32_t call(Operation operation, const void* argument) {
  std::uint32_t result = 0;
  // r0 = operation, r1 = argument, result in r0 (the semihosting calling convention).
  asm volatile(
      "mov r0, %1\n"
      "mov r1, %2\n"
      "bkpt 0xab\n"
      "mov %0, r0\n"
      : "=r"(result)
      : "r"(static_cast<std::uint32_t>(operation)), "r"(argument)
      : "r0", "r1", "memory");
  return result;
}

}  // namespace

void write(const char* text) { call(Operation::write0, text); }

void exit(int status) {
  const std::uint32_t block[2] = {kApplicationExit, static_cast<std::uint32_t>(status)};
  call(Operation::exit_extended, block);
  for (;;) {
    // A debugger that ignores the call leaves the core parked here.
  }
}

}  // namespace mqrbf::example::semihosting
