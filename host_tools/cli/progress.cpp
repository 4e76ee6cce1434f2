#include "progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace mqrbf::cli {

Progress::Progress(std::string label, bool quiet)
    : label_(std::move(label)), enabled_(!quiet && ::isatty(STDERR_FILENO) == 1),
      started_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (drawn_) std::fputs("\n", stderr);
}

void Progress::update(int done, int total) {
  if (!enabled_ || total <= 0) return;
  const double fraction = static_cast<double>(done) / total;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  const double remaining = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %3d%%  %.1f s elapsed, ~%.1f s left ", label_.c_str(), bar.c_str(),
               static_cast<int>(fraction * 100.0), elapsed, remaining);
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace mqrbf::cli
