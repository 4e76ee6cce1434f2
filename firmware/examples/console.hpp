#pragma once
// Text output for the example: one line at a time, built in a fixed buffer and
// written with a single semihosting call. A few formatters of its own instead of
// printf, whose newlib implementation links malloc.

#include <cstddef>
#include <cstdint>

namespace mqrbf::example {

class Line {
 public:
  Line& text(const char* text);
  Line& integer(std::int64_t value);
  // value rounded to `decimals` fraction digits, "nan" / "inf" where it has none.
  Line& decimal(double value, int decimals);
  // Appends the newline and writes the line; the Line is empty afterwards.
  void write();

 private:
  void put(char c);

  // A full buffer truncates the line rather than overrunning it.
  static constexpr std::size_t kCapacity = 480;
  char buffer_[kCapacity + 2]{};
  std::size_t size_ = 0;
};

}  // namespace mqrbf::example
