#include "console.hpp"

#include <cmath>

#include "semihosting.hpp"

namespace mqrbf::example {

void Line::put(char c) {
  if (size_ < kCapacity) {
    buffer_[size_++] = c;
  }
}

Line& Line::text(const char* text) {
  while (*text != '\0') {
    put(*text++);
  }
  return *this;
}

Line& Line::integer(std::int64_t value) {
  // The magnitude as unsigned, so that the most negative value prints too.
  std::uint64_t magnitude = value < 0 ? 0u - static_cast<std::uint64_t>(value) : static_cast<std::uint64_t>(value);
  char digits[20];
  int count = 0;
  do {
    digits[count++] = static_cast<char>('0' + magnitude % 10u);
    magnitude /= 10u;
  } while (magnitude != 0u);
  if (value < 0) {
    put('-');
  }
  while (count > 0) {
    put(digits[--count]);
  }
  return *this;
}

Line& Line::decimal(double value, int decimals) {
  if (std::isnan(value)) {
    return text("nan");
  }
  std::uint64_t scale = 1;
  for (int i = 0; i < decimals; ++i) {
    scale *= 10u;
  }
  const double scaled = std::fabs(value) * static_cast<double>(scale) + 0.5;
  if (!(scaled < 9.2e18)) {  // beyond int64: prints as overflow, never wraps
    return text(value < 0.0 ? "-inf" : "inf");
  }
  const auto units = static_cast<std::uint64_t>(scaled);
  if (value < 0.0 && units != 0u) {
    put('-');
  }
  integer(static_cast<std::int64_t>(units / scale));
  if (decimals > 0) {
    put('.');
    std::uint64_t fraction = units % scale;
    for (std::uint64_t digit = scale / 10u; digit != 0u; digit /= 10u) {
      put(static_cast<char>('0' + fraction / digit));
      fraction %= digit;
    }
  }
  return *this;
}

void Line::write() {
  buffer_[size_++] = '\n';
  buffer_[size_] = '\0';
  semihosting::write(buffer_);
  size_ = 0;
}

}  // namespace mqrbf::example
