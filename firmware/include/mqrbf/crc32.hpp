#pragma once
// CRC-32 as in IEEE 802.3, zlib and PNG: reflected polynomial 0xEDB88320, initial value
// and final XOR 0xFFFFFFFF; crc32("123456789") = 0xCBF43926. Table-driven, the table
// (1 KiB) computed at compile time and placed in read-only memory.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace mqrbf {

namespace crc32_detail {

constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) {
      c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    }
    table[i] = c;
  }
  return table;
}

inline constexpr std::array<std::uint32_t, 256> kTable = make_table();

}  // namespace crc32_detail

// Continues a CRC: crc32_update(crc32_update(0, a), b) == crc32(a ++ b).
constexpr std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::byte> bytes) {
  std::uint32_t c = ~crc;
  for (const std::byte b : bytes) {
    c = crc32_detail::kTable[(c ^ static_cast<std::uint32_t>(b)) & 0xFFu] ^ (c >> 8);
  }
  return ~c;
}

constexpr std::uint32_t crc32(std::span<const std::byte> bytes) { return crc32_update(0, bytes); }

}  // namespace mqrbf
