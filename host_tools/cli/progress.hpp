#pragma once
// A progress bar with a time estimate on stderr, drawn only when stderr is a terminal
// (and not with --quiet), so that logs and pipes stay clean.

#include <chrono>
#include <string>

namespace mqrbf::cli {

class Progress {
 public:
  Progress(std::string label, bool quiet);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(int done, int total);

 private:
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace mqrbf::cli
