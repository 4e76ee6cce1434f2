// libFuzzer target for the blob parser and the evaluator behind it. Built with clang
// (-fsanitize=fuzzer,address,undefined) and run for a bounded time by ctest
// (tests/fuzz/CMakeLists.txt). Any crash, sanitizer report or out-of-bounds read fails.
//
// The CRC would stop almost every mutation at the door, so the first input byte picks a
// mode: odd — the harness rewrites the CRC to match before parsing, so mutations reach
// the header, count and number checks and the evaluator; even — the bytes as they are.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "mqrbf/blob.hpp"
#include "mqrbf/crc32.hpp"
#include "mqrbf/evaluator.hpp"

namespace {

template <typename Scalar>
void evaluate(const mqrbf::BlobView& view) {
  mqrbf::Evaluator<Scalar> evaluator;
  if (!evaluator.init(view, 1'000'000).ok()) return;
  mqrbf::Setpoints<Scalar> out;
  // The start, the end, beyond it, and a few ticks in between.
  const auto end_tick = static_cast<std::uint32_t>(evaluator.duration_ns() / 1'000'000);
  for (std::uint32_t tick : {0u, 1u, end_tick / 3u, end_tick / 2u, end_tick, end_tick + 1u, 0xFFFFFFFFu}) {
    evaluator.sample(tick, out);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool fix_crc = (data[0] & 1u) != 0;
  // operator new storage: aligned as parse_blob requires; exactly the input's bytes, so
  // AddressSanitizer sees any read past the end.
  std::vector<std::byte> bytes(size - 1);
  if (size > 1) std::memcpy(bytes.data(), data + 1, size - 1);
  if (fix_crc && bytes.size() >= mqrbf::kBlobHeaderSize) {
    const std::uint64_t total = mqrbf::load_le(bytes.data() + mqrbf::blob_header::kTotalBytes, 4);
    if (total >= 4 && total <= bytes.size()) {
      const std::size_t at = static_cast<std::size_t>(total) - 4;
      const std::uint32_t crc = mqrbf::crc32(std::span<const std::byte>(bytes).first(at));
      for (std::size_t i = 0; i < 4; ++i) bytes[at + i] = static_cast<std::byte>((crc >> (8 * i)) & 0xFFu);
    }
  }
  mqrbf::BlobView view;
  if (!mqrbf::parse_blob(bytes, view).ok()) return 0;
  // A valid blob: every number format's evaluator that matches it must run cleanly.
  switch (view.scalar) {
    case mqrbf::ScalarFormat::f64: evaluate<double>(view); break;
    case mqrbf::ScalarFormat::f32: evaluate<float>(view); break;
    case mqrbf::ScalarFormat::q32:
      if (view.fraction_bits == 21) evaluate<mqrbf::Q32<21>>(view);
      if (view.fraction_bits == 15) evaluate<mqrbf::Q32<15>>(view);
      break;
    case mqrbf::ScalarFormat::q64:
      if (view.fraction_bits == 32) evaluate<mqrbf::Q64<32>>(view);
      break;
  }
  return 0;
}
