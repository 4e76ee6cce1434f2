#include "mqrbf/hal/linux/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include "mqrbf/hal/linux/posix_clock.hpp"
#include "mqrbf/hal/linux/socketcan_frames.hpp"

namespace mqrbf::hal::linux_host {
namespace {

// CAN_RAW_ERR_FILTER mask: every class of error report.
constexpr can_err_mask_t kAllErrors = CAN_ERR_MASK;

bool is_queue_full(int error) { return error == EAGAIN || error == EWOULDBLOCK || error == ENOBUFS; }

Status status_from_errno(int error) {
  switch (error) {
    case EAFNOSUPPORT:
    case EPROTONOSUPPORT: return Status::no_kernel_support;
    case ENODEV:
    case ENXIO: return Status::no_such_interface;
    case EACCES:
    case EPERM: return Status::permission_denied;
    case ENETDOWN: return Status::link_down;
    default: return is_queue_full(error) ? Status::tx_queue_full : Status::io_error;
  }
}

SocketCanBus::OpenResult failure(Status status, std::string_view interface, const std::string& what) {
  return {std::nullopt, status, std::string(interface) + ": " + what};
}

SocketCanBus::OpenResult failure_from_errno(std::string_view interface, const char* call, int error) {
  return failure(status_from_errno(error), interface, std::string(call) + ": " + std::strerror(error));
}

template <typename T>
bool set_option(int fd, int level, int name, const T& value) {
  return setsockopt(fd, level, name, &value, sizeof value) == 0;
}

// Waits with ppoll for `events` or until `timeout` passes; true when they are there.
bool wait_for(int fd, short events, Nanoseconds timeout) {
  pollfd entry{fd, events, 0};
  const timespec limit = to_timespec(timeout > 0 ? timeout : 0);
  return ppoll(&entry, 1, &limit, nullptr) > 0;
}

// Closes the descriptor unless released: open() has several ways to fail after socket().
class FdGuard {
 public:
  explicit FdGuard(int fd) : fd_(fd) {}
  FdGuard(const FdGuard&) = delete;
  FdGuard& operator=(const FdGuard&) = delete;
  ~FdGuard() {
    if (fd_ >= 0) {
      close(fd_);
    }
  }
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

}  // namespace

SocketCanBus::OpenResult SocketCanBus::open(std::string_view interface, const SocketCanOptions& options) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    return failure(Status::no_such_interface, interface, "not a valid interface name");
  }
  FdGuard fd(socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
  if (fd.get() < 0) {
    const int error = errno;
    if (status_from_errno(error) == Status::no_kernel_support) {
      return failure(Status::no_kernel_support, interface,
                     std::string("this kernel has no SocketCAN (socket(PF_CAN): ") + std::strerror(error) +
                         "); run the CAN tests through scripts/run-in-vcan-vm.sh");
    }
    return failure_from_errno(interface, "socket(PF_CAN)", error);
  }

  ifreq request{};
  interface.copy(request.ifr_name, interface.size());
  if (ioctl(fd.get(), SIOCGIFINDEX, &request) < 0) {
    const int error = errno;
    if (error == ENODEV) {
      return failure(Status::no_such_interface, interface, "no such network interface");
    }
    return failure_from_errno(interface, "SIOCGIFINDEX", error);
  }
  const int index = request.ifr_ifindex;

  // bind() refuses a non-CAN device with the same ENODEV as a missing one; asking for
  // the hardware type first lets the message say which it is.
  if (ioctl(fd.get(), SIOCGIFHWADDR, &request) < 0) {
    return failure_from_errno(interface, "SIOCGIFHWADDR", errno);
  }
  if (request.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return failure(Status::not_a_can_interface, interface, "not a CAN interface");
  }
  if (ioctl(fd.get(), SIOCGIFMTU, &request) < 0) {
    return failure_from_errno(interface, "SIOCGIFMTU", errno);
  }
  const bool fd_capable = request.ifr_mtu == static_cast<int>(CANFD_MTU);

  const int on = 1;
  if (fd_capable && !set_option(fd.get(), SOL_CAN_RAW, CAN_RAW_FD_FRAMES, on)) {
    return failure_from_errno(interface, "CAN_RAW_FD_FRAMES", errno);
  }
  if (!set_option(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, kAllErrors)) {
    return failure_from_errno(interface, "CAN_RAW_ERR_FILTER", errno);
  }
  if (options.receive_own_frames && !set_option(fd.get(), SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, on)) {
    return failure_from_errno(interface, "CAN_RAW_RECV_OWN_MSGS", errno);
  }
  // The kernel counts frames it dropped for a full receive buffer and hands the count
  // over with every frame read, so losses on our side are reported, not silent.
  if (!set_option(fd.get(), SOL_SOCKET, SO_RXQ_OVFL, on)) {
    return failure_from_errno(interface, "SO_RXQ_OVFL", errno);
  }
  if (options.send_buffer_bytes > 0 && !set_option(fd.get(), SOL_SOCKET, SO_SNDBUF, options.send_buffer_bytes)) {
    return failure_from_errno(interface, "SO_SNDBUF", errno);
  }
  if (options.receive_buffer_bytes > 0 &&
      !set_option(fd.get(), SOL_SOCKET, SO_RCVBUF, options.receive_buffer_bytes)) {
    return failure_from_errno(interface, "SO_RCVBUF", errno);
  }

  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = index;
  if (bind(fd.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) < 0) {
    return failure_from_errno(interface, "bind", errno);
  }
  return {SocketCanBus(fd.release(), std::string(interface), fd_capable, options), Status::ok, {}};
}

SocketCanBus::SocketCanBus(int fd, std::string interface, bool fd_enabled, const SocketCanOptions& options)
    : fd_(fd), interface_(std::move(interface)), fd_enabled_(fd_enabled), options_(options) {}

SocketCanBus::SocketCanBus(SocketCanBus&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      interface_(std::move(other.interface_)),
      fd_enabled_(other.fd_enabled_),
      options_(other.options_),
      diagnostics_(other.diagnostics_),
      socket_drops_(other.socket_drops_),
      last_tx_errno_(other.last_tx_errno_) {}

SocketCanBus& SocketCanBus::operator=(SocketCanBus&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) {
      close(fd_);
    }
    fd_ = std::exchange(other.fd_, -1);
    interface_ = std::move(other.interface_);
    fd_enabled_ = other.fd_enabled_;
    options_ = other.options_;
    diagnostics_ = other.diagnostics_;
    socket_drops_ = other.socket_drops_;
    last_tx_errno_ = other.last_tx_errno_;
  }
  return *this;
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) {
    close(fd_);
  }
}

Status SocketCanBus::send(const CanFrame& frame) {
  if (!is_valid(frame)) {
    return Status::invalid_frame;
  }
  if (frame.format == FrameFormat::fd && !fd_enabled_) {
    return Status::fd_not_enabled;
  }
  canfd_frame raw{};
  const std::size_t bytes = to_socketcan(frame, raw);
  const Status status = send_with_backoff(
      options_.backoff, diagnostics_, [&] { return write_once(raw, bytes); },
      [&](Nanoseconds delay) { wait_for_room(delay); });
  // A bus-off controller stops its queue; the caller should hear the cause, not the symptom.
  if (status != Status::ok && diagnostics_.state == BusState::bus_off) {
    return Status::bus_off;
  }
  return status;
}

Status SocketCanBus::write_once(const canfd_frame& frame, std::size_t bytes) {
  for (;;) {
    const ssize_t written = write(fd_, &frame, bytes);
    if (written == static_cast<ssize_t>(bytes)) {
      return Status::ok;
    }
    if (written >= 0) {
      return Status::io_error;  // a raw CAN socket writes whole frames or nothing
    }
    last_tx_errno_ = errno;
    if (last_tx_errno_ != EINTR) {
      return status_from_errno(last_tx_errno_);
    }
  }
}

void SocketCanBus::wait_for_room(Nanoseconds delay) const {
  // EAGAIN: the socket's send buffer is full, and poll wakes us as soon as the kernel
  // frees a frame. ENOBUFS: the interface queue is full, which poll cannot see, so the
  // only thing to do is to wait.
  if (last_tx_errno_ == ENOBUFS) {
    const timespec pause = to_timespec(delay);
    nanosleep(&pause, nullptr);
  } else {
    wait_for(fd_, POLLOUT, delay);
  }
}

Status SocketCanBus::receive(CanFrame& frame, Nanoseconds timeout) {
  const Nanoseconds deadline = monotonic_now() + timeout;
  for (;;) {
    canfd_frame raw{};
    iovec buffer{&raw, sizeof raw};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message{};
    message.msg_iov = &buffer;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;

    const ssize_t bytes = recvmsg(fd_, &message, 0);
    if (bytes < 0) {
      const int error = errno;
      if (error == EINTR) {
        continue;
      }
      if (error != EAGAIN && error != EWOULDBLOCK) {
        return status_from_errno(error);
      }
      const Nanoseconds remaining = deadline - monotonic_now();
      if (remaining <= 0 || !wait_for(fd_, POLLIN, remaining)) {
        return Status::timeout;
      }
      continue;
    }

    for (cmsghdr* item = CMSG_FIRSTHDR(&message); item != nullptr; item = CMSG_NXTHDR(&message, item)) {
      if (item->cmsg_level == SOL_SOCKET && item->cmsg_type == SO_RXQ_OVFL) {
        // The kernel's running total for this socket; unsigned subtraction survives its wrap.
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(item), sizeof dropped);
        diagnostics_.rx_overflows += dropped - socket_drops_;
        socket_drops_ = dropped;
      }
    }
    if (is_error_frame(raw)) {
      apply_error_frame(raw, diagnostics_);
      continue;
    }
    if (!from_socketcan(raw, static_cast<std::size_t>(bytes), frame)) {
      return Status::io_error;
    }
    ++diagnostics_.rx_frames;
    return Status::ok;
  }
}

}  // namespace mqrbf::hal::linux_host
