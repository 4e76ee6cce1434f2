// Uses the firmware component alone: the blob parser rejects bytes that are not a blob,
// and the CiA 402 decoder reads a statusword (0x0627: operation enabled by the
// standard's mask 0x006F = 0x0027).
#include <cstddef>
#include <cstdio>

#include <mqrbf/firmware.hpp>  // the umbrella: must need nothing but the compiler

int main() {
  alignas(8) const std::byte not_a_blob[64] = {};
  mqrbf::BlobView view;
  std::printf("blob check: %s\n", mqrbf::to_string(mqrbf::parse_blob(not_a_blob, view).code()));
  std::printf("statusword 0x0627: %s\n",
              mqrbf::canopen::cia402::to_string(mqrbf::canopen::cia402::decode_power_state(0x0627)));
  return 0;
}
