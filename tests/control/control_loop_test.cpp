// The control loop against MemoryBus and ManualClock, with the simulated drives
// (DriveSim) on the other end: the whole protocol runs in memory, tick by tick, with
// no kernel support. The trajectory is analytic, so the setpoints the drives decode
// are checked against independent values, not against the loop's own arithmetic.

#include "mqrbf/control_loop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/blob_support.hpp"
#include "mqrbf/evaluator.hpp"
#include "mqrbf/hal/testing/manual_clock.hpp"
#include "mqrbf/hal/testing/memory_bus.hpp"
#include "mqrbf/sim/drive_sim.hpp"

namespace mqrbf::control {
namespace {

using hal::CanFrame;
using hal::Nanoseconds;
using hal::testing::ManualClock;
using hal::testing::MemoryBus;

constexpr Nanoseconds kMs = hal::kNanosecondsPerMillisecond;
constexpr double kCountsPerUnit = 1000.0;

// q_i(t) = h_i (1 − cos(πt/T)) / 2 on [0, T], then held: a smooth rest-to-rest move.
class CosineMove final : public SetpointSource {
 public:
  CosineMove(int joints, double duration, Nanoseconds period) : joints_(joints), duration_(duration), period_(period) {}
  std::uint8_t joint_count() const override { return static_cast<std::uint8_t>(joints_); }
  std::uint32_t last_tick() const override {
    return static_cast<std::uint32_t>(static_cast<Nanoseconds>(duration_ * 1e9) / period_);
  }
  void sample(std::uint32_t tick, JointState* out) const override {
    const double t = std::min(static_cast<double>(tick) * static_cast<double>(period_) * 1e-9, duration_);
    for (int i = 0; i < joints_; ++i) out[i] = at(i, t);
  }
  JointState at(int joint, double t) const {
    const double h = height(joint);
    const double w = std::numbers::pi / duration_;
    if (t >= duration_) return {h, 0, 0, 0};
    return {h * (1 - std::cos(w * t)) / 2, h * w * std::sin(w * t) / 2, h * w * w * std::cos(w * t) / 2,
            -h * w * w * w * std::sin(w * t) / 2};
  }
  static double height(int joint) { return 10.0 + 5.0 * joint; }
  JointLimits limits(int joint) const {
    const double h = height(joint);
    const double w = std::numbers::pi / duration_;
    return {h * w / 2 * 1.01, h * w * w / 2 * 1.01, h * w * w * w / 2 * 1.01};
  }

 private:
  int joints_;
  double duration_;
  Nanoseconds period_;
};

// The loop on a(), the drives on b(); the clock's sleep hook plays the drives.
struct Bench {
  explicit Bench(int joints = 6, Profile profile = Profile::fd, Nanoseconds period = kMs, double duration = 0.3,
                 sim::DriveSimConfig drives = {})
      : source(joints, duration, period),
        sim(bus.b(), drives.nodes.empty() ? sim_config(joints) : std::move(drives)),
        loop(bus.a(), clock, source) {
    config.profile = profile;
    config.period = period;
    config.drive_count = static_cast<std::uint8_t>(joints);
    config.feedback_every = 10;
    config.hold_ticks = 20;
    for (int i = 0; i < joints; ++i) {
      config.drives[static_cast<std::size_t>(i)] = {static_cast<std::uint8_t>(i + 1), kCountsPerUnit, source.limits(i)};
    }
    sim.set_log([this](const sim::DecodedSetpoint& d) { decoded.push_back(d); });
    clock.set_sleep_hook(&Bench::on_sleep, this);
    observer.on_tick = [](void* self, const TickRecord& r) {
      auto& bench = *static_cast<Bench*>(self);
      bench.ticks.push_back(r);
      bench.sent_states.emplace_back(r.joints, r.joints + r.joint_count);
    };
    observer.context = this;
    loop.set_observer(observer);
  }

  static sim::DriveSimConfig sim_config(int joints) {
    sim::DriveSimConfig c;
    for (int i = 1; i <= joints; ++i) c.nodes.push_back(static_cast<std::uint8_t>(i));
    return c;
  }

  static void on_sleep(void* self, Nanoseconds now) {
    auto& bench = *static_cast<Bench*>(self);
    if (!bench.started) {
      bench.sim.start(now);
      bench.started = true;
    }
    if (bench.before_drives) bench.before_drives(now);
    if (bench.drives_deaf) return;
    CanFrame frame;
    while (bench.bus.b().receive(frame, 0) == hal::Status::ok) {
      bench.frames.push_back(frame);
      bench.sim.handle(frame, now);
    }
    bench.sim.service(now);
  }

  RunSummary run() {
    EXPECT_EQ(loop.configure(config), ConfigStatus::ok);
    const RunSummary summary = loop.run();
    on_sleep(this, clock.now());  // the drives read what the loop sent last (NMT stop)
    return summary;
  }

  MemoryBus<128> bus;
  ManualClock clock{1'000 * kMs};
  CosineMove source;
  sim::DriveSim sim;
  ControlLoop loop;
  LoopConfig config;
  LoopObserver observer;
  bool started = false;
  bool drives_deaf = false;
  std::function<void(Nanoseconds)> before_drives;
  std::vector<sim::DecodedSetpoint> decoded;
  std::vector<TickRecord> ticks;
  std::vector<std::vector<JointState>> sent_states;
  std::vector<CanFrame> frames;  // everything the loop sent, in order
};

TEST(ControlLoop, StartsTheDrivesThenStreamsEveryTickToTheEnd) {
  Bench bench;
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.state, LoopState::finished) << to_string(summary.reason);
  EXPECT_EQ(summary.reason, StopReason::none);
  const std::uint32_t last = bench.source.last_tick();
  EXPECT_EQ(summary.ticks, last + 1 + bench.config.hold_ticks);
  EXPECT_EQ(summary.late_ticks, 0u);
  EXPECT_EQ(summary.sync_failures + summary.send_failures, 0u);

  // Start-up order: the SDO to every drive, NMT start to every drive, then SYNC 1.
  ASSERT_GE(bench.frames.size(), 13u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(bench.frames[static_cast<std::size_t>(i)].id, 0x601u + static_cast<unsigned>(i));
    EXPECT_EQ(bench.frames[static_cast<std::size_t>(6 + i)].id, 0x000u);
    EXPECT_EQ(bench.frames[static_cast<std::size_t>(6 + i)].data[1], i + 1);
  }
  EXPECT_EQ(bench.frames[12].id, 0x080u);
  EXPECT_EQ(bench.frames[12].data[0], 1);
  // The last frames: NMT stop to every drive.
  for (int i = 0; i < 6; ++i) {
    const CanFrame& f = bench.frames[bench.frames.size() - 6 + static_cast<std::size_t>(i)];
    EXPECT_EQ(f.id, 0x000u);
    EXPECT_EQ(f.data[0], 0x02);
  }
  EXPECT_TRUE(bench.sim.all_stopped());

  // States the ticks were sent in: running up to the last tick, then holding.
  for (const TickRecord& r : bench.ticks) {
    EXPECT_EQ(r.state, r.tick <= last ? LoopState::running : LoopState::holding) << r.tick;
  }

  // Every drive decoded every tick, and each one is the analytic value at that tick.
  ASSERT_EQ(bench.decoded.size(), 6u * summary.ticks);
  for (const sim::DecodedSetpoint& d : bench.decoded) {
    EXPECT_EQ(d.sync_counter, sync_counter_of_tick(d.sync));
    const double t = std::min(d.sync * 1e-3, 0.3);
    const JointState truth = bench.source.at(d.node - 1, t);
    ASSERT_NEAR(d.setpoint.position, truth.q * kCountsPerUnit, 0.5 + 1e-6) << "node " << int(d.node) << " tick " << d.sync;
    ASSERT_NEAR(d.setpoint.velocity, truth.v * kCountsPerUnit, 0.5 + 1e-6);
    ASSERT_NEAR(d.setpoint.acceleration, truth.a * kCountsPerUnit, 0.5 + 1e-6);
    ASSERT_NEAR(d.setpoint.jerk, truth.j * kCountsPerUnit, 0.5 + 1e-6);
  }
  for (const sim::NodeReport& node : bench.sim.report()) {
    EXPECT_EQ(node.sync_gaps, 0u);
    EXPECT_EQ(node.syncs, summary.ticks);
    EXPECT_EQ(node.transmission_type, 10);  // written by the SDO
    EXPECT_EQ(node.last_setpoint.position, std::lround(CosineMove::height(node.node - 1) * kCountsPerUnit));
  }
  // Tracking error: reported from TPDO1, non-zero while moving, settled at the end.
  for (std::size_t i = 0; i < 6; ++i) {
    const DriveSummary& drive = summary.drives[i];
    EXPECT_GT(drive.feedback_matched, summary.ticks / 10 - 2);
    EXPECT_GT(drive.max_tracking_error, 0.0);
    EXPECT_LT(drive.max_tracking_error, 1.0);
    EXPECT_NEAR(drive.final_tracking_error, 0.0, 1.0 / kCountsPerUnit);
    EXPECT_EQ(drive.nmt_state, NmtState::operational);
  }
}

TEST(ControlLoop, Cia402WithFeedForwardSendsTwoPdosAtAPeriodThatFits) {
  Bench bench(6, Profile::cia402_ff, 4 * kMs);
  const RunSummary summary = bench.run();
  ASSERT_EQ(summary.state, LoopState::finished);
  std::size_t rpdo2 = 0;
  for (const CanFrame& f : bench.frames) rpdo2 += (f.id >= 0x301 && f.id <= 0x306) ? 1 : 0;
  EXPECT_EQ(rpdo2, 6u * summary.ticks);
  for (const sim::DecodedSetpoint& d : bench.decoded) {
    EXPECT_EQ(d.frames, 2);
    const JointState truth = bench.source.at(d.node - 1, std::min(d.sync * 4e-3, 0.3));
    ASSERT_NEAR(d.setpoint.jerk, truth.j * kCountsPerUnit, 0.5 + 1e-6);
  }
}

TEST(ControlLoop, RefusesAConfigurationOverTheBusBudget) {
  Bench bench(6, Profile::cia402_ff, kMs);
  EXPECT_EQ(bench.loop.configure(bench.config), ConfigStatus::over_budget);
  EXPECT_GT(bench.loop.load().total_ppm(), 1'000'000u);
  bench.config.profile = Profile::cia402;
  EXPECT_EQ(bench.loop.configure(bench.config), ConfigStatus::over_budget);  // 95.8 %
  bench.config.load_budget_ppm = 960'000;
  EXPECT_EQ(bench.loop.configure(bench.config), ConfigStatus::ok);
  // Refused: run() does not touch the bus.
  Bench refused(6, Profile::cia402_ff, kMs);
  (void)refused.loop.configure(refused.config);
  EXPECT_EQ(refused.loop.run().state, LoopState::fault);
  EXPECT_EQ(refused.bus.b().pending(), 0u);
}

TEST(ControlLoop, FdProfileNeedsAnFdBus) {
  MemoryBus<16> classic_bus(false);
  ManualClock clock;
  CosineMove source(1, 0.1, kMs);
  ControlLoop loop(classic_bus.a(), clock, source);
  LoopConfig config;
  config.drive_count = 1;
  config.drives[0] = {1, 1000.0, source.limits(0)};
  EXPECT_EQ(loop.configure(config), ConfigStatus::fd_not_enabled);
  config.drives[0].node = 0;
  EXPECT_EQ(loop.configure(config), ConfigStatus::bad_node);
  config.drives[0].node = 1;
  config.drive_count = 2;
  EXPECT_EQ(loop.configure(config), ConfigStatus::joint_count_mismatch);
}

// Every state the loop sent during a stop, against each joint's limits.
void expect_controlled_stop(const Bench& bench, const RunSummary& summary) {
  ASSERT_GT(summary.stop_tick, 0u);
  ASSERT_LT(summary.stop_tick, bench.sent_states.size());
  for (std::size_t k = summary.stop_tick; k < bench.sent_states.size(); ++k) {
    const auto& now = bench.sent_states[k];
    const auto& before = bench.sent_states[k - 1];
    for (std::size_t i = 0; i < now.size(); ++i) {
      const JointLimits& limits = bench.config.drives[i].limits;
      ASSERT_LE(std::fabs(now[i].v), limits.velocity * (1 + 1e-9)) << "tick " << k << " joint " << i;
      ASSERT_LE(std::fabs(now[i].a), limits.acceleration * (1 + 1e-9)) << "tick " << k << " joint " << i;
      ASSERT_LE(std::fabs(now[i].j), limits.jerk * (1 + 1e-9)) << "tick " << k << " joint " << i;
      ASSERT_LE(std::fabs(now[i].a - before[i].a), limits.jerk * 1e-3 * (1 + 1e-6)) << "tick " << k;
      ASSERT_LE(std::fabs(now[i].v - before[i].v), limits.acceleration * 1e-3 * (1 + 1e-6)) << "tick " << k;
    }
  }
  for (const JointState& s : bench.sent_states.back()) {
    EXPECT_EQ(s.v, 0.0);
    EXPECT_EQ(s.a, 0.0);
  }
  EXPECT_EQ(bench.ticks[summary.stop_tick].state, LoopState::stopping);
}

TEST(ControlLoop, LostHeartbeatStopsEveryJointWithTheRamp) {
  sim::DriveSimConfig drives = Bench::sim_config(6);
  drives.faults.push_back({.node = 3, .kind = sim::FaultKind::heartbeat_stop, .after_syncs = 100});
  Bench bench(6, Profile::fd, kMs, 1.0, drives);
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.state, LoopState::fault);
  EXPECT_EQ(summary.reason, StopReason::heartbeat_lost);
  EXPECT_EQ(summary.node, 3);
  // The last heartbeat came before SYNC 100; the timeout is 250 ms.
  EXPECT_GT(summary.stop_tick, 100u + 250u - 50u);
  EXPECT_LT(summary.stop_tick, 100u + 250u + 2u);
  expect_controlled_stop(bench, summary);
  EXPECT_TRUE(bench.sim.all_stopped());  // NMT stop after the ramp
}

TEST(ControlLoop, DriveFaultStatusWordStopsTheLoop) {
  sim::DriveSimConfig drives = Bench::sim_config(6);
  drives.faults.push_back({.node = 5, .kind = sim::FaultKind::fault, .after_syncs = 120});
  Bench bench(6, Profile::fd, kMs, 0.3, drives);
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.reason, StopReason::drive_fault);
  EXPECT_EQ(summary.node, 5);
  // TPDO1 after every 10th SYNC: the fault is seen within 11 ticks.
  EXPECT_GE(summary.stop_tick, 120u);
  EXPECT_LE(summary.stop_tick, 132u);
  EXPECT_NE(summary.drives[4].statusword & statusword::kFault, 0);
  expect_controlled_stop(bench, summary);
}

TEST(ControlLoop, BusOffStopsAndTheRampResumesAfterTheRestart) {
  Bench bench;
  bench.before_drives = [&](Nanoseconds) {
    const std::size_t k = bench.ticks.size();
    if (k == 150) bench.bus.a().report_bus_state(hal::BusState::bus_off, 255, 0);
    if (k == 160) bench.bus.a().report_restart();
  };
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.reason, StopReason::bus_off);
  EXPECT_EQ(summary.state, LoopState::fault);
  EXPECT_GT(summary.sync_failures, 0u);   // reported, not silently dropped
  EXPECT_EQ(summary.bus.bus_off_count, 1u);
  expect_controlled_stop(bench, summary);
  // The drives saw the gap in the SYNC counter.
  std::uint32_t gaps = 0;
  for (const sim::NodeReport& node : bench.sim.report()) gaps += node.sync_gaps;
  EXPECT_EQ(gaps, 6u);
}

TEST(ControlLoop, RefusedSendsAreBackedOffAndNoSyncIsLost) {
  Bench bench;
  bench.before_drives = [&](Nanoseconds) {
    if (bench.ticks.size() % 7 == 3) bench.bus.a().refuse_sends(5);  // < 8 retries: every send gets through
  };
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.state, LoopState::finished);
  EXPECT_GT(summary.bus.tx_backoffs, 100u);
  EXPECT_EQ(summary.bus.tx_queue_full, 0u);
  for (const sim::NodeReport& node : bench.sim.report()) {
    EXPECT_EQ(node.sync_gaps, 0u);
    EXPECT_EQ(node.syncs, summary.ticks);
  }
}

TEST(ControlLoop, AFullQueueIsReportedAndStopsWithoutACrash) {
  Bench bench;
  bench.before_drives = [&](Nanoseconds) { bench.drives_deaf = bench.ticks.size() >= 200 && bench.ticks.size() < 260; };
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.reason, StopReason::send_failed);
  EXPECT_EQ(summary.send_status, hal::Status::tx_queue_full);
  EXPECT_GT(summary.bus.tx_queue_full, 0u);
  EXPECT_GT(summary.sync_failures, 0u);
  EXPECT_EQ(summary.state, LoopState::fault);
  // A tick whose SYNC did not go out sent no setpoints, and is counted; the drives see
  // the gap in the counter, never a setpoint attached to the wrong SYNC.
  std::uint32_t unsent = 0;
  for (const TickRecord& r : bench.ticks) unsent += r.sent ? 0 : 1;
  EXPECT_GE(unsent, summary.sync_failures);
  for (const sim::NodeReport& node : bench.sim.report()) {
    EXPECT_EQ(node.syncs, summary.ticks - summary.sync_failures);
    EXPECT_LE(node.setpoints, node.syncs);
    EXPECT_GT(node.sync_gaps, 0u);  // the lost SYNCs show in the counter
  }
}

TEST(ControlLoop, ATickThatReachedSomeDrivesOnlyStartsTheirRampsFromIt) {
  // Deaf drives from tick 200: the 128 frames of their queue take ticks 199-216 (7
  // frames each), then tick 217's SYNC and first setpoint, and refuse node 2 on: the
  // stop begins with node 1 a tick ahead of the others.
  Bench bench;
  bench.before_drives = [&](Nanoseconds) { bench.drives_deaf = bench.ticks.size() >= 200 && bench.ticks.size() < 260; };
  const RunSummary summary = bench.run();
  ASSERT_EQ(summary.reason, StopReason::send_failed);
  const std::uint32_t partial = 217;
  ASSERT_EQ(summary.stop_tick, partial);
  std::uint32_t ramp = 0;
  while (ramp < bench.ticks.size() && bench.ticks[ramp].state != LoopState::stopping) ++ramp;
  ASSERT_EQ(ramp, partial + 1);
  // What each drive was last sent before the ramp; no SYNC was lost before it, so a
  // drive's SYNC number is the loop's tick.
  std::array<std::uint32_t, 6> last{};
  for (const sim::DecodedSetpoint& d : bench.decoded) {
    if (d.sync < ramp) last[d.node - 1u] = std::max(last[d.node - 1u], d.sync);
  }
  EXPECT_EQ(last[0], partial);
  for (std::size_t i = 1; i < 6; ++i) EXPECT_EQ(last[i], partial - 1) << "node " << i + 1;
  // From there, for each drive, no change beyond the limits over the ticks in between.
  for (std::size_t i = 0; i < 6; ++i) {
    const JointLimits& limits = bench.config.drives[i].limits;
    const JointState& before = bench.sent_states[last[i]][i];
    const JointState& first = bench.sent_states[ramp][i];
    const double dt = 1e-3 * (ramp - last[i]);
    EXPECT_LE(std::fabs(first.a - before.a), limits.jerk * dt * (1 + 1e-6)) << "joint " << i;
    EXPECT_LE(std::fabs(first.v - before.v), limits.acceleration * dt * (1 + 1e-6)) << "joint " << i;
  }
  EXPECT_EQ(summary.state, LoopState::fault);
  for (const JointState& s : bench.sent_states.back()) {
    EXPECT_EQ(s.v, 0.0);
    EXPECT_EQ(s.a, 0.0);
  }
}

TEST(ControlLoop, LateTicksAreCountedAndStillCarryTheirOwnSetpoints) {
  Bench bench;
  bench.clock.set_oversleep(300 * hal::kNanosecondsPerMicrosecond);
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.state, LoopState::finished);
  EXPECT_EQ(summary.late_ticks, summary.ticks);  // threshold: period / 10
  EXPECT_EQ(summary.worst_lateness, 300 * hal::kNanosecondsPerMicrosecond);
  for (const sim::DecodedSetpoint& d : bench.decoded) {
    const JointState truth = bench.source.at(d.node - 1, std::min(d.sync * 1e-3, 0.3));
    ASSERT_NEAR(d.setpoint.position, truth.q * kCountsPerUnit, 0.5 + 1e-6) << "tick " << d.sync;
  }
}

TEST(ControlLoop, AMissingDriveMeansTheLoopNeverStarts) {
  Bench bench(6, Profile::fd, kMs, 0.3, Bench::sim_config(5));  // node 6 absent
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.state, LoopState::fault);
  EXPECT_EQ(summary.reason, StopReason::drive_not_heard);
  EXPECT_EQ(summary.node, 6);
  EXPECT_EQ(summary.ticks, 0u);
  for (const CanFrame& f : bench.frames) {
    EXPECT_NE(f.id, 0x080u);
    EXPECT_NE(f.id, 0x000u);  // no NMT start either
  }
}

TEST(ControlLoop, ASetpointBeyondTheDriveRangeIsNeverSent) {
  Bench bench;
  bench.config.drives[2].counts_per_unit = 1e8;  // 25 deg → 2.5·10⁹ counts
  const RunSummary summary = bench.run();
  EXPECT_EQ(summary.reason, StopReason::setpoint_out_of_range);
  for (const sim::DecodedSetpoint& d : bench.decoded) {
    if (d.node != 3) continue;
    EXPECT_LT(std::fabs(static_cast<double>(d.setpoint.position)), 2.2e9);
  }
}

// The PUMA blob in float and in fixed point (q10.21, q31.32): the loop is one
// instantiation for every format, only the evaluator behind EvaluatorSource differs.
template <typename Scalar>
class PumaBlob : public ::testing::Test {};
using BlobScalars = ::testing::Types<float, Fixed<std::int32_t, 21>, Fixed<std::int64_t, 32>>;
TYPED_TEST_SUITE(PumaBlob, BlobScalars);

TYPED_TEST(PumaBlob, RunsThroughTheEvaluatorToTheFinalWaypoint) {
  using Scalar = TypeParam;
  constexpr planner::ScalarChoice scalar{ScalarTraits<Scalar>::format, ScalarTraits<Scalar>::fraction_bits};
  const planner::Plan plan = testing::puma_plan();
  const std::vector<std::byte> bytes = testing::blob_of(plan, scalar);
  const BlobView view = testing::parse_or_fail(bytes);
  Evaluator<Scalar> evaluator;
  ASSERT_TRUE(evaluator.init(view, kMs).ok());
  const EvaluatorSource<Scalar> source(evaluator);
  std::array<JointLimits, kMaxJoints> limits{};
  ASSERT_TRUE(blob_limits<Scalar>(view, limits.data()));
  EXPECT_DOUBLE_EQ(limits[0].velocity, 100.0);  // examples/puma560.yaml
  EXPECT_DOUBLE_EQ(limits[5].jerk, 70.0);
  EXPECT_EQ(source.last_tick(), 9097u);

  MemoryBus<128> bus;
  ManualClock clock;
  sim::DriveSim drives(bus.b(), Bench::sim_config(6));
  std::vector<sim::DecodedSetpoint> decoded;
  drives.set_log([&](const sim::DecodedSetpoint& d) { decoded.push_back(d); });
  struct Hook { MemoryBus<128>* bus; sim::DriveSim* drives; bool started = false; } hook{&bus, &drives};
  clock.set_sleep_hook([](void* p, Nanoseconds now) {
    auto& h = *static_cast<Hook*>(p);
    if (!h.started) { h.drives->start(now); h.started = true; }
    CanFrame frame;
    while (h.bus->b().receive(frame, 0) == hal::Status::ok) h.drives->handle(frame, now);
    h.drives->service(now);
  }, &hook);
  ControlLoop loop(bus.a(), clock, source);
  LoopConfig config;
  config.drive_count = 6;
  config.feedback_every = 10;
  for (std::size_t i = 0; i < 6; ++i) config.drives[i] = {static_cast<std::uint8_t>(i + 1), kCountsPerUnit, limits[i]};
  ASSERT_EQ(loop.configure(config), ConfigStatus::ok);
  const RunSummary summary = loop.run();
  ASSERT_EQ(summary.state, LoopState::finished);
  // Against the planner's own double evaluation: within one count for float; for fixed
  // point half a count of rounding plus 4096 ulp of the format (mqrbf verify measures
  // about 1000 ulp of evaluation error for this plan).
  double tolerance = 1.0;
  if constexpr (is_fixed_point_v<Scalar>) tolerance = 0.5 + std::ldexp(4096.0, -scalar.fraction_bits) * kCountsPerUnit;
  ASSERT_FALSE(decoded.empty());
  for (std::size_t n = 0; n < decoded.size(); n += 37) {
    const sim::DecodedSetpoint& d = decoded[n];
    const double t = std::min(d.sync * 1e-3, plan.trajectory.knots.back());
    const planner::State state = plan.trajectory.at_time(t);
    const Eigen::Index joint = d.node - 1;
    ASSERT_NEAR(d.setpoint.position, state.q[joint] * kCountsPerUnit, tolerance) << "tick " << d.sync;
    if constexpr (is_fixed_point_v<Scalar>) {
      ASSERT_NEAR(d.setpoint.velocity, state.v[joint] * kCountsPerUnit, tolerance) << "tick " << d.sync;
      ASSERT_NEAR(d.setpoint.acceleration, state.a[joint] * kCountsPerUnit, tolerance) << "tick " << d.sync;
      ASSERT_NEAR(d.setpoint.jerk, state.j[joint] * kCountsPerUnit, tolerance) << "tick " << d.sync;
    }
  }
  // The end: the final waypoint of examples/puma560.yaml.
  const double final_waypoint[6] = {55, 35, 30, 10, 70, 25};
  for (const sim::NodeReport& node : drives.report()) {
    EXPECT_EQ(node.last_setpoint.position, std::lround(final_waypoint[node.node - 1] * kCountsPerUnit));
  }
}

TEST(DriveSimFaults, ParsesNodeKindAndSync) {
  const auto fault = sim::parse_fault("3:heartbeat-stop@2000", 1);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->node, 3);
  EXPECT_EQ(fault->kind, sim::FaultKind::heartbeat_stop);
  EXPECT_EQ(fault->after_syncs, 2000u);
  const auto first = sim::parse_fault("silent@5", 4);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->node, 4);
  EXPECT_FALSE(sim::parse_fault("explode@5", 1));
  EXPECT_FALSE(sim::parse_fault("fault@", 1));
  EXPECT_FALSE(sim::parse_fault("0:fault@1", 1));
}

}  // namespace
}  // namespace mqrbf::control
