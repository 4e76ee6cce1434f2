#pragma once
// ARM semihosting: the debugger (or qemu -semihosting) services a `bkpt 0xab` trap.
// Just the three calls the example needs, made directly, because newlib's stdio
// would pull malloc into an image that must not contain it.

#include <cstdint>

namespace mqrbf::example::semihosting {

// Writes a NUL-terminated string to the host's console.
void write(const char* text);

// Ends the program; qemu exits with `status` (SYS_EXIT_EXTENDED, semihosting v2).
[[noreturn]] void exit(int status);

}  // namespace mqrbf::example::semihosting
