// SocketCanBus against the kernel's real SocketCAN on vcan0 (label vcan: run through
// scripts/run-in-vcan-vm.sh, which provides vcan0 with the CAN FD MTU). Where a test
// needs an independent view of the bus it uses can-utils or a raw socket of its own,
// never the code under test.

#include "mqrbf/hal/linux/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace mqrbf::hal::linux_host {
namespace {

constexpr const char* kInterface = "vcan0";
constexpr Nanoseconds kSecond = kNanosecondsPerSecond;

Nanoseconds read_monotonic() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * kNanosecondsPerSecond + ts.tv_nsec;
}

SocketCanBus open_or_fail(const char* interface = kInterface, const SocketCanOptions& options = {}) {
  SocketCanBus::OpenResult result = SocketCanBus::open(interface, options);
  if (!result.bus) {
    ADD_FAILURE() << "cannot open " << interface << ": " << result.message;
    std::abort();  // every test here needs the bus; nothing sensible follows
  }
  return std::move(*result.bus);
}

CanFrame fd_frame(std::uint32_t id, std::uint8_t size, bool brs, std::uint8_t seed) {
  CanFrame frame{.id = id, .size = size, .format = FrameFormat::fd, .bit_rate_switch = brs};
  for (std::uint8_t i = 0; i < size; ++i) {
    frame.data[i] = static_cast<std::uint8_t>(seed + 7 * i);
  }
  return frame;
}

TEST(SocketCanVcan, Vcan0CarriesFdFrames) {
  SocketCanBus bus = open_or_fail();
  EXPECT_TRUE(bus.fd_enabled()) << "vcan0 should have MTU 72";
  EXPECT_EQ(bus.interface_name(), "vcan0");
  EXPECT_EQ(bus.diagnostics().state, BusState::error_active);
}

TEST(SocketCanVcan, ClassicAndFdFramesMakeTheRoundTrip) {
  SocketCanBus sender = open_or_fail();
  SocketCanBus receiver = open_or_fail();
  const CanFrame frames[] = {
      CanFrame{.id = 0x080, .size = 1, .data = {17}},
      CanFrame{.id = 0x201, .size = 8, .data = {1, 2, 3, 4, 0xFD, 0xFE, 0xFF, 0}},
      CanFrame{.id = 0x1ABC'DEF0, .size = 5, .data = {9, 8, 7, 6, 5}, .extended_id = true},
      CanFrame{.id = 0x701, .remote_request = true},
      fd_frame(0x281, 64, true, 3),
      fd_frame(0x282, 12, false, 100),
      fd_frame(0x283, 4, true, 50),  // FD even though it would fit a classic frame
  };
  for (const CanFrame& frame : frames) {
    ASSERT_EQ(sender.send(frame), Status::ok) << "id " << frame.id;
  }
  for (const CanFrame& frame : frames) {
    CanFrame received;
    ASSERT_EQ(receiver.receive(received, kSecond), Status::ok) << "waiting for id " << frame.id;
    EXPECT_EQ(received, frame) << "id " << frame.id;
  }
  CanFrame extra;
  EXPECT_EQ(sender.receive(extra, 0), Status::timeout) << "own frames are not received by default";
  EXPECT_EQ(sender.diagnostics().tx_frames, std::size(frames));
  EXPECT_EQ(receiver.diagnostics().rx_frames, std::size(frames));
}

TEST(SocketCanVcan, ReceiveOwnFramesWhenAsked) {
  SocketCanBus bus = open_or_fail(kInterface, SocketCanOptions{.receive_own_frames = true});
  const CanFrame frame{.id = 0x123, .size = 2, .data = {0xAB, 0xCD}};
  ASSERT_EQ(bus.send(frame), Status::ok);
  CanFrame received;
  ASSERT_EQ(bus.receive(received, kSecond), Status::ok);
  EXPECT_EQ(received, frame);
}

TEST(SocketCanVcan, ReceiveHonoursItsTimeout) {
  SocketCanBus bus = open_or_fail();
  CanFrame frame;
  const Nanoseconds timeout = 200 * kNanosecondsPerMillisecond;
  const Nanoseconds start = read_monotonic();
  EXPECT_EQ(bus.receive(frame, timeout), Status::timeout);
  const Nanoseconds waited = read_monotonic() - start;
  EXPECT_GE(waited, timeout);
  EXPECT_LT(waited, timeout + kSecond) << "emulation is slow, but not that slow";

  const Nanoseconds poll_start = read_monotonic();
  EXPECT_EQ(bus.receive(frame, 0), Status::timeout);
  EXPECT_LT(read_monotonic() - poll_start, 100 * kNanosecondsPerMillisecond);
}

TEST(SocketCanVcan, ANonexistentInterfaceIsAClearError) {
  const SocketCanBus::OpenResult missing = SocketCanBus::open("vcan7");
  EXPECT_FALSE(missing.bus);
  EXPECT_EQ(missing.status, Status::no_such_interface);
  EXPECT_EQ(missing.message, "vcan7: no such network interface");

  const SocketCanBus::OpenResult loopback = SocketCanBus::open("lo");
  EXPECT_FALSE(loopback.bus);
  EXPECT_EQ(loopback.status, Status::not_a_can_interface);
  EXPECT_EQ(loopback.message, "lo: not a CAN interface");

  const SocketCanBus::OpenResult too_long = SocketCanBus::open("a-name-longer-than-ifnamsiz");
  EXPECT_EQ(too_long.status, Status::no_such_interface);
  EXPECT_EQ(SocketCanBus::open("").status, Status::no_such_interface);
}

// Runs a shell command in the guest (ip, tc), failing the test if it fails.
void shell(const std::string& command) {
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
}

TEST(SocketCanVcan, AClassicOnlyInterfaceRefusesFdFrames) {
  shell("ip link add dev vcanc type vcan && ip link set vcanc mtu 16 && ip link set vcanc up");
  {
    SocketCanBus bus = open_or_fail("vcanc");
    EXPECT_FALSE(bus.fd_enabled());
    EXPECT_EQ(bus.send(fd_frame(0x281, 12, false, 0)), Status::fd_not_enabled);
    EXPECT_EQ(bus.send(CanFrame{.id = 0x201, .size = 8}), Status::ok);
  }
  shell("ip link del dev vcanc");
}

// Error frames are what a real controller's driver sends up; vcan has no controller, so
// a raw socket of the test's own writes them, and SocketCAN delivers them to sockets
// that subscribed with CAN_RAW_ERR_FILTER, as it would a driver's.
void inject_error_frame(std::uint32_t classes, std::uint8_t controller, std::uint8_t tec, std::uint8_t rec) {
  const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(if_nametoindex(kInterface));
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0) << std::strerror(errno);
  can_frame frame{};
  frame.can_id = CAN_ERR_FLAG | classes;
  frame.len = 8;
  frame.data[1] = controller;
  frame.data[6] = tec;
  frame.data[7] = rec;
  ASSERT_EQ(write(fd, &frame, sizeof frame), static_cast<ssize_t>(sizeof frame)) << std::strerror(errno);
  close(fd);
}

TEST(SocketCanVcan, ErrorFramesBecomeBusState) {
  SocketCanBus bus = open_or_fail();
  CanFrame frame;
  inject_error_frame(0x004 | 0x200, 0x20, 140, 12);  // CAN_ERR_CRTL | CAN_ERR_CNT, TX passive
  EXPECT_EQ(bus.receive(frame, 300 * kNanosecondsPerMillisecond), Status::timeout)
      << "an error frame is not a data frame";
  BusDiagnostics d = bus.diagnostics();
  EXPECT_EQ(d.state, BusState::error_passive);
  EXPECT_EQ(d.tx_error_counter, 140);
  EXPECT_EQ(d.rx_error_counter, 12);

  inject_error_frame(0x040, 0, 0, 0);  // CAN_ERR_BUSOFF
  bus.receive(frame, 300 * kNanosecondsPerMillisecond);
  d = bus.diagnostics();
  EXPECT_EQ(d.state, BusState::bus_off);
  EXPECT_EQ(d.bus_off_count, 1u);

  inject_error_frame(0x100, 0, 0, 0);  // CAN_ERR_RESTARTED
  bus.receive(frame, 300 * kNanosecondsPerMillisecond);
  d = bus.diagnostics();
  EXPECT_EQ(d.state, BusState::error_active);
  EXPECT_EQ(d.restart_count, 1u);
  EXPECT_EQ(d.error_frames, 3u);
  EXPECT_EQ(d.rx_frames, 0u);
}

// candump, started as a child process with its stdout on a pipe.
class Candump {
 public:
  Candump() {
    int fds[2];
    if (pipe(fds) != 0) {
      return;
    }
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], STDOUT_FILENO);
      close(fds[0]);
      close(fds[1]);
      execlp("candump", "candump", "-L", kInterface, static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
  }
  Candump(const Candump&) = delete;
  Candump& operator=(const Candump&) = delete;
  ~Candump() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) {
      close(out_);
    }
  }

  bool started() const { return pid_ > 0 && out_ >= 0; }

  // The next complete line, or nothing within `timeout`.
  std::optional<std::string> line(Nanoseconds timeout) {
    const Nanoseconds deadline = read_monotonic() + timeout;
    for (;;) {
      const std::size_t end = buffer_.find('\n');
      if (end != std::string::npos) {
        std::string text = buffer_.substr(0, end);
        buffer_.erase(0, end + 1);
        return text;
      }
      const Nanoseconds remaining = deadline - read_monotonic();
      pollfd entry{out_, POLLIN, 0};
      if (remaining <= 0 || poll(&entry, 1, static_cast<int>(remaining / kNanosecondsPerMillisecond) + 1) <= 0) {
        return std::nullopt;
      }
      char chunk[512];
      const ssize_t n = read(out_, chunk, sizeof chunk);
      if (n <= 0) {
        return std::nullopt;
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  std::string buffer_;
};

// A candump -L line, decoded here by the format can-utils documents (lib.h):
// "(sec.usec) iface ID#DATA" classic, "ID##<flags nibble>DATA" FD, "ID#R" remote;
// a 3-digit ID is standard, an 8-digit one extended; DATA two hex digits a byte.
struct DumpedFrame {
  std::string interface;
  std::uint32_t id = 0;
  bool extended = false;
  bool fd = false;
  unsigned fd_flags = 0;
  bool remote = false;
  std::vector<std::uint8_t> data;
};

std::optional<DumpedFrame> parse_candump(const std::string& line) {
  std::istringstream fields(line);
  std::string stamp, frame_text;
  DumpedFrame dumped;
  if (!(fields >> stamp >> dumped.interface >> frame_text) || stamp.front() != '(') {
    return std::nullopt;
  }
  const std::size_t hash = frame_text.find('#');
  if (hash != 3 && hash != 8) {
    return std::nullopt;
  }
  dumped.extended = hash == 8;
  dumped.id = static_cast<std::uint32_t>(std::stoul(frame_text.substr(0, hash), nullptr, 16));
  std::string rest = frame_text.substr(hash + 1);
  if (!rest.empty() && rest[0] == '#') {
    dumped.fd = true;
    dumped.fd_flags = static_cast<unsigned>(std::stoul(rest.substr(1, 1), nullptr, 16));
    rest = rest.substr(2);
  } else if (!rest.empty() && rest[0] == 'R') {
    dumped.remote = true;
    return dumped;
  }
  if (rest.size() % 2 != 0) {
    return std::nullopt;
  }
  for (std::size_t i = 0; i < rest.size(); i += 2) {
    dumped.data.push_back(static_cast<std::uint8_t>(std::stoul(rest.substr(i, 2), nullptr, 16)));
  }
  return dumped;
}

TEST(SocketCanVcan, CandumpSeesExactlyTheFramesSent) {
  Candump dump;
  ASSERT_TRUE(dump.started());
  SocketCanBus bus = open_or_fail();

  // candump is listening once it shows one of these; until then, keep knocking.
  constexpr std::uint32_t kProbeId = 0x7F0;
  constexpr std::uint32_t kEndId = 0x7F1;
  bool listening = false;
  for (int attempt = 0; attempt < 100 && !listening; ++attempt) {
    ASSERT_EQ(bus.send(CanFrame{.id = kProbeId}), Status::ok);
    while (const std::optional<std::string> text = dump.line(100 * kNanosecondsPerMillisecond)) {
      const std::optional<DumpedFrame> dumped = parse_candump(*text);
      listening = listening || (dumped && dumped->id == kProbeId);
    }
  }
  ASSERT_TRUE(listening) << "candump never showed a frame";

  const CanFrame frames[] = {
      CanFrame{.id = 0x080, .size = 1, .data = {0x2A}},
      CanFrame{.id = 0x203, .size = 8, .data = {0x10, 0x32, 0x54, 0x76, 0x98, 0xBA, 0xDC, 0xFE}},
      CanFrame{.id = 0x0ABC'1234, .size = 3, .data = {1, 2, 3}, .extended_id = true},
      fd_frame(0x283, 64, true, 11),
      fd_frame(0x284, 20, false, 200),
  };
  for (const CanFrame& frame : frames) {
    ASSERT_EQ(bus.send(frame), Status::ok);
  }
  ASSERT_EQ(bus.send(CanFrame{.id = kEndId}), Status::ok);

  std::vector<DumpedFrame> seen;
  for (;;) {
    const std::optional<std::string> text = dump.line(5 * kSecond);
    ASSERT_TRUE(text) << "candump stopped before the end marker";
    const std::optional<DumpedFrame> dumped = parse_candump(*text);
    ASSERT_TRUE(dumped) << "unreadable candump line: " << *text;
    if (dumped->id == kEndId) {
      break;
    }
    if (dumped->id != kProbeId) {
      seen.push_back(*dumped);
    }
  }

  ASSERT_EQ(seen.size(), std::size(frames));
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const CanFrame& sent = frames[i];
    const DumpedFrame& dumped = seen[i];
    SCOPED_TRACE("frame " + std::to_string(i));
    EXPECT_EQ(dumped.interface, "vcan0");
    EXPECT_EQ(dumped.id, sent.id);
    EXPECT_EQ(dumped.extended, sent.extended_id);
    EXPECT_EQ(dumped.fd, sent.format == FrameFormat::fd);
    EXPECT_EQ(dumped.fd_flags & 0x1u, sent.bit_rate_switch ? 1u : 0u) << "BRS";
    EXPECT_EQ(dumped.data, std::vector<std::uint8_t>(sent.data.begin(), sent.data.begin() + sent.size));
  }
}

std::uint32_t sequence_of(const CanFrame& frame) {
  return static_cast<std::uint32_t>(frame.data[0]) | static_cast<std::uint32_t>(frame.data[1]) << 8 |
         static_cast<std::uint32_t>(frame.data[2]) << 16 | static_cast<std::uint32_t>(frame.data[3]) << 24;
}

CanFrame sequenced(std::uint32_t id, std::uint32_t sequence) {
  return CanFrame{.id = id,
                  .size = 4,
                  .data = {static_cast<std::uint8_t>(sequence), static_cast<std::uint8_t>(sequence >> 8),
                           static_cast<std::uint8_t>(sequence >> 16), static_cast<std::uint8_t>(sequence >> 24)}};
}

// What one burst of sequenced frames did, from both ends.
struct Burst {
  std::vector<std::uint32_t> accepted;  // sequence numbers send() took
  std::uint32_t refused = 0;            // sends that returned tx_queue_full
  std::vector<std::uint32_t> received;
  BusDiagnostics tx;
  BusDiagnostics rx;
};

// Sends `count` sequenced frames as fast as send() returns, while a second bus drains
// them; then an end marker. Any failure other than tx_queue_full fails the test.
Burst run_burst(const char* interface, const SocketCanOptions& sender_options, std::uint32_t count) {
  constexpr std::uint32_t kDataId = 0x211;
  constexpr std::uint32_t kEndId = 0x212;
  Burst burst;
  SocketCanBus receiver = open_or_fail(interface, SocketCanOptions{.receive_buffer_bytes = 1 << 20});
  std::thread drain([&] {
    CanFrame frame;
    while (receiver.receive(frame, 10 * kSecond) == Status::ok && frame.id != kEndId) {
      burst.received.push_back(sequence_of(frame));
    }
  });
  SocketCanBus sender = open_or_fail(interface, sender_options);
  for (std::uint32_t sequence = 0; sequence < count; ++sequence) {
    const Status status = sender.send(sequenced(kDataId, sequence));
    if (status == Status::ok) {
      burst.accepted.push_back(sequence);
    } else {
      EXPECT_EQ(status, Status::tx_queue_full) << "the only acceptable failure";
      ++burst.refused;
    }
  }
  Status end = Status::tx_queue_full;
  for (int attempt = 0; attempt < 1000 && end == Status::tx_queue_full; ++attempt) {
    end = sender.send(CanFrame{.id = kEndId});
  }
  EXPECT_EQ(end, Status::ok);
  drain.join();
  burst.tx = sender.diagnostics();
  burst.rx = receiver.diagnostics();
  std::printf("%s: burst of %u: %zu accepted, %u refused, %u back-offs; %zu received, %u receive overflows\n",
              interface, count, burst.accepted.size(), burst.refused, burst.tx.tx_backoffs, burst.received.size(),
              burst.rx.rx_overflows);
  return burst;
}

// Nothing is lost silently: every accepted frame arrived or the receiver was told it was
// lost, what arrived came in order and was accepted, every refusal was counted.
void expect_nothing_lost_silently(const Burst& burst) {
  EXPECT_EQ(burst.tx.tx_queue_full, burst.refused);
  EXPECT_EQ(burst.tx.tx_frames, burst.accepted.size() + 1);  // + the end marker
  EXPECT_EQ(burst.received.size() + burst.rx.rx_overflows, burst.accepted.size());
  std::size_t next = 0;
  for (const std::uint32_t sequence : burst.received) {
    while (next < burst.accepted.size() && burst.accepted[next] != sequence) {
      ++next;
    }
    ASSERT_LT(next, burst.accepted.size()) << "received " << sequence << " out of order, twice, or never accepted";
    ++next;
  }
}

// vcan hands every frame on at once, so it never pushes back. A token-bucket qdisc on
// a vcan of the test's own makes it drain at 1 Mbit/s, like a real bus, and hold frames
// meanwhile: they count against the sender's SO_SNDBUF (EAGAIN when it is used up) and
// against the qdisc's limit (ENOBUFS when that is). The qdisc's own drop counter is the
// independent witness of the ENOBUFS refusals.
class ShapedVcan {
 public:
  static constexpr const char* kName = "vcanbp";
  ShapedVcan() {
    shell(std::string("ip link add dev ") + kName + " type vcan && ip link set " + kName + " up && " +
          "tc qdisc add dev " + kName + " root tbf rate 1mbit burst 256 limit 1024");
  }
  ShapedVcan(const ShapedVcan&) = delete;
  ShapedVcan& operator=(const ShapedVcan&) = delete;
  ~ShapedVcan() { std::system((std::string("ip link del dev ") + kName).c_str()); }

  // "dropped N" from tc -s qdisc show.
  static long qdisc_drops() {
    FILE* tc = popen((std::string("tc -s qdisc show dev ") + kName).c_str(), "r");
    if (tc == nullptr) {
      return -1;
    }
    char text[4096] = {};
    fread(text, 1, sizeof text - 1, tc);  // zero-filled beyond what was read
    pclose(tc);
    const char* dropped = std::strstr(text, "dropped ");
    return dropped != nullptr ? std::strtol(dropped + 8, nullptr, 10) : -1;
  }
};

TEST(SocketCanVcan, AFullSendBufferIsBackedOffAndCounted) {
  ShapedVcan shaped;
  // SO_SNDBUF 1: the kernel's minimum, a handful of frames in flight.
  const Burst burst = run_burst(ShapedVcan::kName, SocketCanOptions{.send_buffer_bytes = 1}, 2000);
  EXPECT_GT(burst.tx.tx_backoffs, 0u) << "the burst did not provoke back-pressure: the test proves nothing";
  EXPECT_EQ(ShapedVcan::qdisc_drops(), 0) << "the send buffer, not the qdisc, should have pushed back";
  expect_nothing_lost_silently(burst);
}

TEST(SocketCanVcan, AFullInterfaceQueueIsBackedOffAndCounted) {
  ShapedVcan shaped;
  // The default send buffer holds more frames than the qdisc's limit of 1024 bytes.
  const Burst burst = run_burst(ShapedVcan::kName, SocketCanOptions{}, 2000);
  const long drops = ShapedVcan::qdisc_drops();
  EXPECT_GT(drops, 0) << "the qdisc never refused a frame: ENOBUFS was not provoked";
  // Each refusal by the qdisc is one ENOBUFS, answered by one back-off or, at the end of
  // the back-off, by reporting the frame refused.
  EXPECT_EQ(drops, static_cast<long>(burst.tx.tx_backoffs + burst.tx.tx_queue_full));
  expect_nothing_lost_silently(burst);
}

TEST(SocketCanVcan, FramesTheReceiverCouldNotKeepAreReportedAsOverflows) {
  SocketCanBus receiver = open_or_fail(kInterface, SocketCanOptions{.receive_buffer_bytes = 1});
  SocketCanBus sender = open_or_fail();
  constexpr std::uint32_t kCount = 500;
  for (std::uint32_t sequence = 0; sequence < kCount; ++sequence) {
    ASSERT_EQ(sender.send(sequenced(0x213, sequence)), Status::ok);
  }
  std::uint32_t received = 0;
  CanFrame frame;
  while (receiver.receive(frame, 200 * kNanosecondsPerMillisecond) == Status::ok) {
    ++received;
  }
  // The kernel stamps each queued frame with the drop count so far, so drops after the
  // last queued frame come to light with the next one.
  ASSERT_EQ(sender.send(CanFrame{.id = 0x214}), Status::ok);
  ASSERT_EQ(receiver.receive(frame, kSecond), Status::ok);
  EXPECT_EQ(frame.id, 0x214u);
  const BusDiagnostics d = receiver.diagnostics();
  EXPECT_GT(d.rx_overflows, 0u) << "a minimal receive buffer should have overflowed";
  EXPECT_EQ(received + d.rx_overflows, kCount);
  EXPECT_EQ(d.rx_frames, received + 1);
}

}  // namespace
}  // namespace mqrbf::hal::linux_host
