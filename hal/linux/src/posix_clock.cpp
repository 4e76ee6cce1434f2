#include "mqrbf/hal/linux/posix_clock.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>

namespace mqrbf::hal::linux_host {

Nanoseconds monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

Status PosixClock::sleep_until(Nanoseconds deadline) {
  const timespec target = to_timespec(deadline);
  for (;;) {
    const int error = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &target, nullptr);
    if (error == 0) {
      return Status::ok;
    }
    if (error != EINTR) {
      return Status::io_error;
    }
  }
}

RealtimeSetup request_realtime(const RealtimeRequest& request) {
  RealtimeSetup setup;
  if (request.fifo_scheduling) {
    sched_param param{};
    param.sched_priority = request.fifo_priority;
    // pthread_setschedparam returns the error instead of setting errno.
    setup.fifo_errno = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    setup.fifo_scheduling = setup.fifo_errno == 0;
  }
  if (request.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      // Believe the kernel's accounting, not the return value: AddressSanitizer, for
      // one, intercepts mlockall and returns 0 without locking anything.
      setup.memory_locked = locked_memory_kib() > 0;
    } else {
      setup.lock_errno = errno;
    }
  }
  return setup;
}

long locked_memory_kib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmLck:", 0) == 0) {
      return std::strtol(line.c_str() + 6, nullptr, 10);
    }
  }
  return -1;
}

std::string describe(const RealtimeSetup& setup, const RealtimeRequest& request) {
  std::string text;
  if (setup.fifo_scheduling) {
    text = "SCHED_FIFO priority " + std::to_string(request.fifo_priority);
  } else if (request.fifo_scheduling) {
    text = std::string("default scheduling (SCHED_FIFO refused: ") + std::strerror(setup.fifo_errno) + ")";
  } else {
    text = "default scheduling";
  }
  if (setup.memory_locked) {
    text += ", memory locked";
  } else if (request.lock_memory && setup.lock_errno != 0) {
    text += std::string(", memory not locked (mlockall refused: ") + std::strerror(setup.lock_errno) + ")";
  } else if (request.lock_memory) {
    text += ", memory not locked (mlockall had no effect)";
  } else {
    text += ", memory not locked";
  }
  return text;
}

}  // namespace mqrbf::hal::linux_host
