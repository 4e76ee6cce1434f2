#pragma once
// CanBus over a Linux SocketCAN raw socket (can0, vcan0, …).
//
// FD frames are enabled when the interface's MTU is CANFD_MTU (ip link set vcan0 mtu 72;
// a real FD controller after "ip link set can0 type can … fd on"). Error frames are
// subscribed and turned into bus state as they are read. The socket is non-blocking:
// a full transmit queue (EAGAIN when the socket's send buffer is used up, ENOBUFS when
// the interface's queue is) is waited out with the shared TxBackoff and reported, and
// receive() waits with ppoll, so no call blocks for longer than its caller allows.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "mqrbf/hal/can_bus.hpp"
#include "mqrbf/hal/can_frame.hpp"
#include "mqrbf/hal/clock.hpp"
#include "mqrbf/hal/status.hpp"
#include "mqrbf/hal/tx_backoff.hpp"

struct canfd_frame;  // <linux/can.h>, kept out of this header's users

namespace mqrbf::hal::linux_host {

struct SocketCanOptions {
  TxBackoff backoff{};
  int send_buffer_bytes = 0;     // SO_SNDBUF, 0 for the kernel's default
  int receive_buffer_bytes = 0;  // SO_RCVBUF, 0 for the kernel's default
  bool receive_own_frames = false;  // CAN_RAW_RECV_OWN_MSGS: see what this socket sent
};

class SocketCanBus final : public CanBus {
 public:
  struct OpenResult;

  // Opens a raw CAN socket bound to `interface`. Fails with a status and a message a
  // user can act on ("vcan7: no such network interface").
  static OpenResult open(std::string_view interface, const SocketCanOptions& options = {});

  SocketCanBus(SocketCanBus&& other) noexcept;
  SocketCanBus& operator=(SocketCanBus&& other) noexcept;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;
  ~SocketCanBus();

  Status send(const CanFrame& frame) override;
  Status receive(CanFrame& frame, Nanoseconds timeout) override;
  BusDiagnostics diagnostics() const override { return diagnostics_; }
  bool fd_enabled() const override { return fd_enabled_; }

  const std::string& interface_name() const { return interface_; }

 private:
  SocketCanBus(int fd, std::string interface, bool fd_enabled, const SocketCanOptions& options);

  // One write(2): ok, tx_queue_full (errno saved in last_tx_errno_) or another error.
  Status write_once(const canfd_frame& frame, std::size_t bytes);
  void wait_for_room(Nanoseconds delay) const;

  int fd_ = -1;
  std::string interface_;
  bool fd_enabled_ = false;
  SocketCanOptions options_{};
  BusDiagnostics diagnostics_{};
  std::uint32_t socket_drops_ = 0;  // last SO_RXQ_OVFL total seen
  int last_tx_errno_ = 0;
};

struct SocketCanBus::OpenResult {
  std::optional<SocketCanBus> bus;  // engaged when status is ok
  Status status = Status::ok;
  std::string message;  // empty when status is ok
};

}  // namespace mqrbf::hal::linux_host
