// Fault injection (scenario [[fault]], sim_host/fault_injector.hpp): the loss models against
// their analytic figures, windows and node sets, the bus-side faults (silent, babble, bus
// errors with ISO 11898-1 error counters, bus-off), crash and sensor faults in the
// simulation, validation errors, determinism and the metrics.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

#include "scenario_text.hpp"
#include "sim_host/can_bus.hpp"
#include "sim_host/fault_injector.hpp"
#include "sim_host/run.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim {
namespace {

using test::doc;
using test::expect_error;
using test::parse;

using hal::sim::SimCanPort;

constexpr std::uint64_t kTick = 20'000'000;  // 20 ms
constexpr std::uint64_t kSecond = 1'000'000'000;

// Lines 1-6: a small swarm; fault entries follow from line 7.
std::string with_faults(const std::string& faults, int agents = 3) {
  return "[scenario]\nname = \"t\"\n[swarm]\nagents = " + std::to_string(agents) +
         "\n[mission]\nroute = [[100, 0]]\n" + faults;
}

Fault loss_fault(double loss, std::vector<std::uint32_t> nodes = {1}) {
  Fault f;
  f.kind = FaultKind::FrameLoss;
  f.model = LossModel::Random;
  f.loss = loss;
  f.nodes = std::move(nodes);
  return f;
}

Fault burst_fault(double p, double r, double h_bad, double h_good) {
  Fault f;
  f.kind = FaultKind::FrameLoss;
  f.model = LossModel::Burst;
  f.p_enter_burst = p;
  f.p_leave_burst = r;
  f.loss_in_burst = h_bad;
  f.loss_outside = h_good;
  f.nodes = {1};
  return f;
}

can::Frame frame(std::uint32_t id) {
  can::Frame f;
  f.id = id;
  f.extended = true;
  f.dlc = 8;
  return f;
}

// --- the loss models -----------------------------------------------------------------------------

// N ports on a bus whose frames the faults act on; the test sends and transfers tick by tick.
template <std::size_t N>
struct FaultyBus {
  FaultyBus(std::vector<Fault> faults, std::uint64_t seed) : inj(std::move(faults), seed, N) {
    bus.set_faults(&inj);
    for (std::size_t i = 0; i < N; ++i) ports[i] = &p[i];
  }
  FaultInjector inj;
  CanBus bus{CanBusConfig{}};
  SimCanPort p[N];
  SimCanPort* ports[N];
  std::vector<DeliveredFrame> delivered;
};

TEST(FrameLoss, RandomRateMatchesTheProbability) {
  for (const double p : {0.05, 0.2, 0.5}) {
    FaultInjector inj({loss_fault(p)}, 7, 1);
    const int n = 200000;
    int lost = 0;
    for (int k = 0; k < n; ++k)
      lost += inj.lost(0, 1, static_cast<std::uint64_t>(k) * 1000) ? 1 : 0;
    const double sigma = std::sqrt(p * (1 - p) / n);
    EXPECT_NEAR(static_cast<double>(lost) / n, p, 5 * sigma) << p;
    EXPECT_EQ(inj.counts(0, 0).offered, static_cast<std::uint64_t>(n));
    EXPECT_EQ(inj.counts(0, 0).lost, static_cast<std::uint64_t>(lost));
  }
}

// Gilbert-Elliott with loss 1 in the bad state and 0 in the good: runs of lost frames are the
// bad state's sojourns. Analytic (computed here, independently of mean_loss()):
// pi_B = p / (p + r); mean run length 1 / r; P(lost | previous lost) = 1 - r;
// P(lost | previous received) = p.
TEST(FrameLoss, BurstStatisticsMatchTheGilbertElliottChain) {
  const double p = 0.02, r = 0.1;
  FaultInjector inj({burst_fault(p, r, 1.0, 0.0)}, 11, 1);
  const int n = 1000000;
  int lost = 0, runs = 0, after_lost = 0, lost_after_lost = 0, after_ok = 0, lost_after_ok = 0;
  bool prev = false;
  for (int k = 0; k < n; ++k) {
    const bool l = inj.lost(0, 1, static_cast<std::uint64_t>(k));
    lost += l ? 1 : 0;
    if (l && !prev) ++runs;
    if (k > 0) {
      if (prev) {
        ++after_lost;
        lost_after_lost += l ? 1 : 0;
      } else {
        ++after_ok;
        lost_after_ok += l ? 1 : 0;
      }
    }
    prev = l;
  }
  const double pi_b = p / (p + r);
  EXPECT_NEAR(static_cast<double>(lost) / n, pi_b, 0.01);
  EXPECT_NEAR(static_cast<double>(lost) / runs, 1.0 / r, 0.3);
  EXPECT_NEAR(static_cast<double>(lost_after_lost) / after_lost, 1.0 - r, 0.005);
  EXPECT_NEAR(static_cast<double>(lost_after_ok) / after_ok, p, 0.002);
  EXPECT_EQ(inj.counts(0, 0).bursts, static_cast<std::uint64_t>(runs));
  EXPECT_NEAR(mean_loss(inj.faults()[0]), pi_b, 1e-12);
  EXPECT_NEAR(mean_burst_frames(inj.faults()[0]), 1.0 / r, 1e-12);
}

TEST(FrameLoss, BurstWithPartialLossInBothStates) {
  const double p = 0.05, r = 0.2, hb = 0.6, hg = 0.02;
  FaultInjector inj({burst_fault(p, r, hb, hg)}, 3, 1);
  const int n = 1000000;
  int lost = 0;
  for (int k = 0; k < n; ++k) lost += inj.lost(0, 1, static_cast<std::uint64_t>(k)) ? 1 : 0;
  const double pi_b = p / (p + r);
  const double expected = (1 - pi_b) * hg + pi_b * hb;
  EXPECT_NEAR(static_cast<double>(lost) / n, expected, 0.005);
  EXPECT_NEAR(mean_loss(inj.faults()[0]), expected, 1e-12);
}

TEST(FrameLoss, OnlyInsideTheWindowAndOnlyTheNamedReceivers) {
  Fault f = loss_fault(1.0, {2, 3});
  f.from_s = 1.0;
  f.until_s = 2.0;
  FaultInjector inj({f}, 1, 4);
  for (std::size_t r = 0; r < 4; ++r) {
    EXPECT_FALSE(inj.lost(r, 3, kSecond - 1)) << r;
    EXPECT_EQ(inj.lost(r, 3, kSecond), r == 1 || r == 2) << r;
    EXPECT_EQ(inj.lost(r, 3, 2 * kSecond - 1), r == 1 || r == 2) << r;
    EXPECT_FALSE(inj.lost(r, 3, 2 * kSecond)) << r;
  }
  EXPECT_EQ(inj.counts(0, 1).offered, 2u);
  EXPECT_EQ(inj.counts(0, 0).offered, 0u);
}

// senders = [2]: a receiver deaf to agent 2 alone. Frames of the other senders are not drawn
// for (the fault's stream counts only the frames it may lose) and always arrive.
TEST(FrameLoss, OnlyTheNamedSenders) {
  Fault f = loss_fault(1.0, {1, 3});
  f.senders = {2};
  FaultInjector inj({f}, 1, 4);
  for (std::size_t r = 0; r < 4; ++r) {
    for (std::size_t sender = 0; sender < 4; ++sender) {
      if (sender == r) continue;
      EXPECT_EQ(inj.lost(r, sender, kSecond), (r == 0 || r == 2) && sender == 1)
          << r << " from " << sender;
    }
  }
  EXPECT_EQ(inj.counts(0, 0).offered, 1u);
  EXPECT_EQ(inj.counts(0, 2).offered, 1u);
  EXPECT_EQ(inj.counts(0, 1).offered, 0u);
  EXPECT_FALSE(f.loses_from(0));
  EXPECT_TRUE(f.loses_from(1));
  Fault every = loss_fault(1.0, {1});
  EXPECT_TRUE(every.loses_from(0) && every.loses_from(63));
}

// Through the bus: a frame every tick from node 1; node 2 loses all of them in [1 s, 2 s),
// node 3 none; frames.log (the delivered list) still has every frame: it was on the wire.
TEST(FrameLoss, TheBusDeliversToTheOthersAndLogsTheFrame) {
  Fault f = loss_fault(1.0, {2});
  f.from_s = 1.0;
  f.until_s = 2.0;
  FaultyBus<3> fixture({f}, 1);
  auto& [inj, bus, p, ports, delivered] = fixture;
  can::WireFrame got;
  int rx2 = 0, rx3 = 0;
  for (std::uint64_t k = 0; k < 150; ++k) {
    p[0].send(frame(0x100));
    bus.transfer(ports, k * kTick, (k + 1) * kTick, delivered);
    while (p[1].receive(got)) ++rx2;
    while (p[2].receive(got)) ++rx3;
  }
  EXPECT_EQ(delivered.size(), 150u);
  EXPECT_EQ(rx3, 150);
  EXPECT_EQ(rx2, 100);  // ticks 50..99 lost
  EXPECT_EQ(bus.stats().fault_lost, 50u);
}

// --- transmitter silent, bus-off
// ---------------------------------------------------------------------

TEST(TxSilent, FramesWaitInTheQueueAndGoWhenItIsBack) {
  Fault f;
  f.kind = FaultKind::TxSilent;
  f.nodes = {1};
  f.from_s = 0.0;
  f.until_s = 0.1;  // 5 ticks
  FaultyBus<2> fixture({f}, 1);
  auto& [inj, bus, p, ports, delivered] = fixture;
  for (std::uint64_t k = 0; k < 5; ++k) {
    p[0].send(frame(0x200 + static_cast<std::uint32_t>(k)));
    p[1].send(frame(0x300));
    bus.transfer(ports, k * kTick, (k + 1) * kTick, delivered);
  }
  for (const DeliveredFrame& d : delivered) EXPECT_EQ(d.sender, 1u);
  EXPECT_EQ(delivered.size(), 5u);
  EXPECT_EQ(p[0].tx_depth(), 5u);
  EXPECT_EQ(p[1].rx_depth(), 0u);
  EXPECT_EQ(p[0].rx_depth(), 5u);  // a silent transmitter still receives
  delivered.clear();
  bus.transfer(ports, 5 * kTick, 6 * kTick, delivered);
  EXPECT_EQ(delivered.size(), 5u);
  EXPECT_EQ(p[0].tx_depth(), 0u);
}

TEST(BusOff, AForcedNodeNeitherSendsNorReceives) {
  Fault f;
  f.kind = FaultKind::BusOff;
  f.nodes = {2};
  f.from_s = 0.0;
  f.until_s = 0.04;  // 2 ticks
  FaultyBus<2> fixture({f}, 1);
  auto& [inj, bus, p, ports, delivered] = fixture;
  for (std::uint64_t k = 0; k < 2; ++k) {
    p[0].send(frame(0x100));
    p[1].send(frame(0x200));
    bus.transfer(ports, k * kTick, (k + 1) * kTick, delivered);
  }
  EXPECT_EQ(delivered.size(), 2u);
  EXPECT_EQ(p[1].rx_depth(), 0u);
  EXPECT_EQ(p[1].tx_depth(), 2u);
  EXPECT_TRUE(bus.error_state(1).bus_off);
  bus.transfer(ports, 2 * kTick, 3 * kTick, delivered);
  EXPECT_FALSE(bus.error_state(1).bus_off);
  EXPECT_EQ(p[1].tx_depth(), 0u);
  ASSERT_EQ(bus.bus_off_episodes().size(), 1u);
  EXPECT_TRUE(bus.bus_off_episodes()[0].forced);
  EXPECT_EQ(bus.bus_off_episodes()[0].from_ns, 0u);
  EXPECT_EQ(bus.bus_off_episodes()[0].until_ns, 2 * kTick);
}

// --- bus errors and the error counters
// ---------------------------------------------------------------

// Every attempt of node 1 destroyed: TEC +8 per attempt, so the 32nd error (TEC 256) puts it in
// bus-off, after exactly 32 attempts of (frame bits - EOF - IFS + error flag, delimiter, IFS).
TEST(BusErrors, ThirtyTwoErrorsPutTheTransmitterInBusOff) {
  Fault f;
  f.kind = FaultKind::BusErrors;
  f.nodes = {1};
  f.error_rate = 1.0;
  f.restart_ms = 0.0;  // never restarts
  FaultyBus<3> fixture({f}, 1);
  auto& [inj, bus, p, ports, delivered] = fixture;
  const can::Frame fr = frame(0x1234);
  p[0].send(fr);
  bus.transfer(ports, 0, kTick, delivered);
  EXPECT_TRUE(delivered.empty());
  const NodeErrorState e = bus.error_state(0);
  EXPECT_TRUE(e.bus_off);
  EXPECT_EQ(e.tec, 256u);
  EXPECT_EQ(e.error_frames, 32u);
  EXPECT_EQ(bus.stats().error_frames, 32u);
  EXPECT_EQ(bus.error_state(1).rec, 32u);
  EXPECT_EQ(p[1].counters().bus_errors, 32u);
  EXPECT_EQ(p[0].counters().bus_errors, 32u);
  const std::uint64_t attempt = bits_to_ns(frame_bits(fr) - 10 + 17, 1'000'000);
  ASSERT_EQ(bus.bus_off_episodes().size(), 1u);
  EXPECT_EQ(bus.bus_off_episodes()[0].from_ns, 32 * attempt);
  EXPECT_FALSE(bus.bus_off_episodes()[0].forced);
  EXPECT_EQ(p[0].tx_depth(), 1u);  // the frame never left
  // Stays off: frames from the others still go, node 1 hears nothing.
  p[1].send(frame(0x2000));
  bus.transfer(ports, kTick, 2 * kTick, delivered);
  EXPECT_EQ(delivered.size(), 1u);
  EXPECT_EQ(p[0].rx_depth(), 0u);
  EXPECT_EQ(p[2].rx_depth(), 1u);
}

TEST(BusErrors, TheControllerRestartsAfterRestartMsAnd128Times11Bits) {
  Fault f;
  f.kind = FaultKind::BusErrors;
  f.nodes = {1};
  f.error_rate = 1.0;
  f.until_s = 0.01;  // the errors stop after 10 ms
  f.restart_ms = 5.0;
  FaultyBus<2> fixture({f}, 1);
  auto& [inj, bus, p, ports, delivered] = fixture;
  const can::Frame fr = frame(0x1234);
  p[0].send(fr);
  bus.transfer(ports, 0, kTick, delivered);
  bus.transfer(ports, kTick, 2 * kTick, delivered);
  const std::uint64_t attempt = bits_to_ns(frame_bits(fr) - 10 + 17, 1'000'000);
  const std::uint64_t off = 32 * attempt;
  ASSERT_EQ(bus.bus_off_episodes().size(), 1u);
  EXPECT_EQ(bus.bus_off_episodes()[0].until_ns, off + 5'000'000 + 128 * 11 * 1000);
  EXPECT_FALSE(bus.error_state(0).bus_off);
  EXPECT_EQ(bus.error_state(0).tec, 0u);
  ASSERT_EQ(delivered.size(), 1u);  // sent once back on the bus (its next arbitration)
  EXPECT_EQ(p[1].rx_depth(), 1u);
}

// Half the attempts destroyed: TEC rises 8 per error and falls 1 per success, a net +3.5 per
// attempt on average, so the node reaches bus-off and, restarted, again.
TEST(BusErrors, HalfTheAttemptsDestroyedStillEndsInBusOff) {
  Fault f;
  f.kind = FaultKind::BusErrors;
  f.nodes = {1};
  f.error_rate = 0.5;
  f.restart_ms = 1.0;
  FaultyBus<2> fixture({f}, 5);
  auto& [inj, bus, p, ports, delivered] = fixture;
  for (std::uint64_t k = 0; k < 50; ++k) {
    for (int j = 0; j < 10; ++j) p[0].send(frame(0x100));
    bus.transfer(ports, k * kTick, (k + 1) * kTick, delivered);
  }
  EXPECT_GE(bus.bus_off_episodes().size(), 2u);
  EXPECT_GT(delivered.size(), 0u);
  EXPECT_EQ(bus.stats().error_frames, inj.counts(0, 0).corrupted);
}

// --- babble
// ----------------------------------------------------------------------------------------

TEST(Babble, BackToBackTheFloodTakesTheWholeBus) {
  Fault f;
  f.kind = FaultKind::Babble;
  f.nodes = {2};
  f.babble_frame = frame(0);
  FaultyBus<3> fixture({f}, 1);
  auto& [inj, bus, p, ports, delivered] = fixture;
  p[0].send(frame(0x10));
  p[1].send(frame(0x20));
  bus.transfer(ports, 0, kTick, delivered);
  const std::uint64_t per = bits_to_ns(frame_bits(frame(0)), 1'000'000);
  ASSERT_EQ(delivered.size(), kTick / per);  // every complete frame time of the window
  for (const DeliveredFrame& d : delivered) {
    EXPECT_EQ(d.sender, 1u);
    EXPECT_EQ(d.frame.id, 0u);
  }
  EXPECT_EQ(p[0].tx_depth(), 1u);  // starved
  EXPECT_EQ(p[1].tx_depth(), 1u);  // its own frame waits behind the flood
  EXPECT_EQ(inj.counts(0, 1).babbled, delivered.size() + (bus.in_flight() ? 1 : 0));
}

TEST(Babble, WithAnIntervalItStartsOnTimeOnAnIdleBus) {
  Fault f;
  f.kind = FaultKind::Babble;
  f.nodes = {1};
  f.babble_frame = frame(0);
  f.interval_ms = 5.0;
  f.from_s = 0.001;
  FaultyBus<2> fixture({f}, 1);
  auto& [inj, bus, p, ports, delivered] = fixture;
  bus.transfer(ports, 0, kTick, delivered);
  const std::uint64_t per = bits_to_ns(frame_bits(frame(0)), 1'000'000);
  ASSERT_EQ(delivered.size(), 4u);  // at 1, 6, 11, 16 ms
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(delivered[k].t_end_ns, 1'000'000 + k * 5'000'000 + per);
  }
}

// --- crash and sensor faults in the simulation
// -------------------------------------------------------

std::string crash_scenario(const char* vehicle) {
  return with_faults(std::string("[[fault]]\nkind = \"crash\"\nnodes = [2]\nfrom_s = 1.0\n") +
                     "vehicle = \"" + vehicle + "\"\n");
}

TEST(Crash, TheControllerStopsAndLeavesTheBus) {
  Scenario s = parse(crash_scenario("hover"));
  s.duration_s = 6.0;
  Simulation sim(s, {});
  std::vector<DeliveredFrame> delivered;
  std::uint64_t steps_at_crash = 0;
  int frames_after = 0;
  while (!sim.finished()) {
    delivered.clear();
    sim.step(delivered);
    if (sim.tick() == 50) steps_at_crash = sim.controller(1).diagnostics().steps;
    if (sim.tick() > 51) {
      for (const DeliveredFrame& d : delivered) frames_after += d.sender == 1 ? 1 : 0;
    }
  }
  EXPECT_TRUE(sim.crashed(1));
  EXPECT_FALSE(sim.crashed(0));
  EXPECT_DOUBLE_EQ(sim.crash_time_s(1), 1.0);
  EXPECT_EQ(sim.controller(1).diagnostics().steps, steps_at_crash);
  EXPECT_GT(sim.controller(0).diagnostics().steps, steps_at_crash);
  EXPECT_EQ(frames_after, 0);
  // Hover: held the last setpoint 0.5 s, then braked at 2 m/s^2 from 2 m/s: still by t = 6 s.
  const Vec2 v = sim.world().vehicle(1).velocity;
  EXPECT_LT(std::hypot(v.x, v.y), 1e-9);
}

TEST(Crash, LastSetpointKeepsFlying) {
  Scenario s = parse(crash_scenario("last_setpoint"));
  s.duration_s = 6.0;
  Simulation sim(s, {});
  std::vector<DeliveredFrame> delivered;
  Vec2 at_crash{};
  while (!sim.finished()) {
    delivered.clear();
    sim.step(delivered);
    if (sim.tick() == 51) at_crash = sim.world().vehicle(1).velocity;
  }
  const Vec2 v = sim.world().vehicle(1).velocity;
  EXPECT_GT(std::hypot(v.x, v.y), 1.0);
  EXPECT_NEAR(v.x, at_crash.x, 1e-6);
  EXPECT_NEAR(v.y, at_crash.y, 1e-6);
}

TEST(SensorFaults, DropoutsAndBiasInTheirWindowsOnly) {
  Scenario s = parse(with_faults(doc(
      {"[[fault]]", "kind = \"fix_dropout\"", "nodes = [1]", "from_s = 0.1", "until_s = 0.2",
       "[[fault]]", "kind = \"fix_bias\"", "nodes = [2, 3]", "from_s = 0.1", "bias_m = [2.5, -1]",
       "[[fault]]", "kind = \"range_dropout\"", "nodes = [3]", "until_s = 0.1"})));
  Simulation sim(s, {});
  std::vector<DeliveredFrame> delivered;
  for (int k = 0; k < 12; ++k) {
    sim.prepare_tick();
    const double t = sim.time_s();
    const hal::LocalizationFix f1 = sim.node_hal(0).localization.fix();
    const hal::LocalizationFix f2 = sim.node_hal(1).localization.fix();
    const Vec2 truth2 = sim.world().vehicle(1).position;
    const bool in = t >= 0.1 - 1e-9 && t < 0.2 - 1e-9;
    EXPECT_EQ(f1.valid, !in) << t;
    const double bias = t >= 0.1 - 1e-9 ? 1.0 : 0.0;
    EXPECT_NEAR(f2.x_m, truth2.x + 2.5 * bias, 1e-4) << t;
    EXPECT_NEAR(f2.y_m, truth2.y - 1.0 * bias, 1e-4) << t;
    EXPECT_TRUE(f2.valid);
    EXPECT_EQ(sim.node_hal(2).range.scan().valid, t >= 0.1 - 1e-9) << t;
    EXPECT_TRUE(sim.node_hal(0).range.scan().valid);
    sim.step_controllers();
    sim.finish_tick(delivered);
  }
}

// A crashed agent flying its last setpoint through an obstacle: its clearance is recorded but
// not held to the bound (nobody controls it); its separation from the others still counts.
TEST(Crash, TheSafetyBoundsLeaveTheWrecksOwnClearanceOut) {
  const Scenario s = parse(doc(
      {"[scenario]", "name = \"crash_wall\"", "[run]", "duration_s = 30.0",
       "algorithm = \"sense_avoid\"", "[swarm]", "agents = 3", "[mission]", "route = [[100, 0]]",
       "[[obstacle]]", "vertices = [[30, 5], [34, 5], [34, 6.5], [30, 6.5]]", "[[fault]]",
       "kind = \"crash\"", "nodes = [2]", "from_s = 1.0", "vehicle = \"last_setpoint\""}));
  RecorderOptions o;
  o.out_dir = std::string(SWARM_TEST_OUT_DIR) + "/crash_wall";
  o.trace = false;
  const nlohmann::json m = run_scenario(s, {}, o);
  const nlohmann::json& safety = m["safety"];
  EXPECT_LT(safety["crashed_min_clearance_m"].get<double>(), 0.0);  // it went through
  EXPECT_GE(safety["min_clearance_m"].get<double>(), s.clearance_m);
  EXPECT_EQ(safety["clearance_violation_ticks"], 0);
  EXPECT_TRUE(safety["bounds_kept"].get<bool>());
  EXPECT_EQ(safety["min_separation_pair"][1], 2);  // pairs with the wreck are measured
  EXPECT_EQ(safety["crashed_agents"][0]["agent"], 2);
}

// --- validation
// -------------------------------------------------------------------------------------

TEST(FaultScenario, ParsesEveryKind) {
  const Scenario s = parse(with_faults(
      doc({"[[fault]]", "kind = \"frame_loss\"", "nodes = \"all\"", "loss = 0.2",  // 7-10
           "[[fault]]", "kind = \"frame_loss\"", "nodes = [2]", "model = \"burst\"",
           "p_enter_burst = 0.1", "p_leave_burst = 0.25", "from_s = 3", "until_s = 5", "[[fault]]",
           "kind = \"babble\"", "nodes = 3", "id = 0x10", "interval_ms = 2"})));
  ASSERT_EQ(s.faults.size(), 3u);
  EXPECT_EQ(s.faults[2].nodes, (std::vector<std::uint32_t>{3}));
  EXPECT_EQ(s.faults[0].nodes, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(s.faults[0].line, 7u);
  EXPECT_DOUBLE_EQ(s.faults[0].loss, 0.2);
  EXPECT_TRUE(std::isinf(s.faults[0].until_s));
  EXPECT_EQ(s.faults[1].model, LossModel::Burst);
  EXPECT_DOUBLE_EQ(s.faults[1].loss_in_burst, 1.0);
  EXPECT_DOUBLE_EQ(s.faults[1].until_s, 5.0);
  EXPECT_EQ(s.faults[2].babble_frame.id, 0x10u);
  EXPECT_EQ(s.faults[2].babble_frame.dlc, 8u);
  EXPECT_TRUE(parse(with_faults("")).faults.empty());
  EXPECT_TRUE(s.faults[0].senders.empty());  // every sender
}

TEST(FaultScenario, FrameLossSenders) {
  const Scenario s = parse(with_faults(doc(
      {"[[fault]]", "kind = \"frame_loss\"", "nodes = [2]", "senders = [3, 1]", "loss = 1.0"})));
  EXPECT_EQ(s.faults[0].senders, (std::vector<std::uint32_t>{1, 3}));
  const Scenario one = parse(with_faults(
      doc({"[[fault]]", "kind = \"frame_loss\"", "nodes = 2", "senders = 1", "loss = 0.5"})));
  EXPECT_EQ(one.faults[0].senders, (std::vector<std::uint32_t>{1}));
  expect_error(with_faults(doc({"[[fault]]", "kind = \"frame_loss\"", "nodes = [2]",
                                "senders = [4]", "loss = 1.0"})),
               "t.toml:10: fault[0].senders:", {"between 1 and swarm.agents (3)", "(got 4)"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"frame_loss\"", "nodes = [2]", "senders = []",
                                "loss = 1.0"})),
               "t.toml:10: fault[0].senders:", {"names no agent"});
  expect_error(
      with_faults(doc({"[[fault]]", "kind = \"tx_silent\"", "nodes = [1]", "senders = [2]"})),
      "t.toml:10: fault[0].senders:", {"is not a key of a tx_silent fault"});
}

TEST(FaultScenario, ErrorsNameTheFileLineAndKey) {
  expect_error(with_faults(doc({"[[fault]]", "nodes = [1]"})),
               "t.toml:7: fault[0].kind:", {"required key is missing", "\"crash\""});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"crahs\"", "nodes = [1]"})),
               "t.toml:8: fault[0].kind:", {"must be one of", "(got \"crahs\")"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"crash\"", "nodes = [4]"})),
               "t.toml:9: fault[0].nodes:", {"between 1 and swarm.agents (3)", "(got 4)"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"crash\"", "nodes = [1, 1]"})),
               "t.toml:9: fault[0].nodes:", {"names agent 1 twice"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"crash\""})),
               "t.toml:7: fault[0].nodes:", {"required key is missing"});
  expect_error(
      with_faults(doc({"[[fault]]", "kind = \"frame_loss\"", "nodes = [1]", "loss = 1.5"})),
      "t.toml:10: fault[0].loss:", {"must be >= 0 and <= 1", "(got 1.5)"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"frame_loss\"", "nodes = [1]"})),
               "t.toml:7: fault[0].loss:", {"required key is missing"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"frame_loss\"", "nodes = [1]", "loss = 0.1",
                                "p_leave_burst = 0.1"})),
               "t.toml:11: fault[0].p_leave_burst:", {"belongs to model = \"burst\""});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"tx_silent\"", "nodes = [1]", "from_s = 5",
                                "until_s = 5"})),
               "t.toml:11: fault[0].until_s:", {"must be after from_s (5)"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"crash\"", "nodes = [1]", "until_s = 5"})),
               "t.toml:10: fault[0].until_s:", {"does not come back"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"tx_silent\"", "nodes = [1]", "loss = 0.5"})),
               "t.toml:10: fault[0].loss:", {"is not a key of a tx_silent fault"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"tx_silent\"", "nodes = [1]", "los = 0.5"})),
               "t.toml:10: fault[0].los:", {"unknown key", "did you mean 'loss'?"});
  expect_error(with_faults(doc({"[[fault]]", "kind = \"babble\"", "nodes = [1]", "extended = false",
                                "id = 0x800"})),
               "t.toml:11: fault[0].id:", {"between 0 and 2047"});
  expect_error(
      with_faults(doc({"[[fault]]", "kind = \"fix_bias\"", "nodes = [1]", "bias_m = [1, nan]"})),
      "t.toml:10: fault[0].bias_m:", {"finite"});
  expect_error(
      with_faults(doc({"[[fault]]", "kind = \"bus_errors\"", "nodes = [1]", "error_rate = 0"})),
      "t.toml:10: fault[0].error_rate:", {"must be > 0 and <= 1"});
  expect_error(with_faults(doc({"[fault]", "kind = \"crash\""})),
               "t.toml:7: fault:", {"array of tables, written [[fault]]"});
}

TEST(FaultScenario, HostedModeRefusesWhatItCannotApply) {
  const Scenario ok = parse(with_faults(
      doc({"[[fault]]", "kind = \"tx_silent\"", "nodes = [1]", "[[fault]]", "kind = \"fix_bias\"",
           "nodes = [1]", "bias_m = [1, 0]", "[[fault]]", "kind = \"bus_off\"", "nodes = [2]"})));
  EXPECT_EQ(hosted_mode_problem(ok.faults, "t.toml"), "");
  const Scenario bad = parse(with_faults(doc({"[[fault]]", "kind = \"tx_silent\"", "nodes = [1]",
                                              "[[fault]]", "kind = \"crash\"", "nodes = [1]"})));
  const std::string m = hosted_mode_problem(bad.faults, "t.toml");
  EXPECT_EQ(m.rfind("t.toml:10: fault[1].kind: \"crash\" is not supported with --hosted", 0), 0u)
      << m;
}

// --- determinism and the outputs
// ------------------------------------------------------------------

std::vector<DeliveredFrame> fly(const Scenario& s, std::vector<std::uint64_t>* rx = nullptr) {
  Simulation sim(s, {});
  std::vector<DeliveredFrame> all, delivered;
  while (!sim.finished()) {
    delivered.clear();
    sim.step(delivered);
    all.insert(all.end(), delivered.begin(), delivered.end());
  }
  if (rx) {
    for (std::size_t i = 0; i < sim.agents(); ++i)
      rx->push_back(sim.node_hal(i).can.counters().rx_frames);
  }
  return all;
}

const char* kMix =
    "[[fault]]\nkind = \"frame_loss\"\nnodes = \"all\"\nmodel = \"burst\"\n"
    "p_enter_burst = 0.05\np_leave_burst = 0.2\n"
    "[[fault]]\nkind = \"bus_errors\"\nnodes = [2]\nerror_rate = 0.3\nfrom_s = 1\n"
    "[[fault]]\nkind = \"babble\"\nnodes = [3]\nid = 5\ninterval_ms = 7\nfrom_s = 2\nuntil_s = 3\n";

TEST(FaultDeterminism, SameSeedSameRunOtherSeedOtherLosses) {
  Scenario s = parse(with_faults(kMix));
  s.duration_s = 4.0;
  std::vector<std::uint64_t> rx1, rx2, rx3;
  const auto a = fly(s, &rx1);
  const auto b = fly(s, &rx2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(rx1, rx2);
  s.seed = 2;
  fly(s, &rx3);
  EXPECT_NE(rx1, rx3);
}

TEST(FaultDeterminism, AScenarioWithoutFaultsInstallsNothing) {
  Scenario s = parse(with_faults(""));
  Simulation sim(s, {});
  EXPECT_EQ(sim.faults(), nullptr);
  // The same scenario with a fault that never applies (after the end) flies the same frames:
  // installing the injector changes nothing by itself.
  s.duration_s = 3.0;
  Scenario late = parse(with_faults(doc(
      {"[[fault]]", "kind = \"frame_loss\"", "nodes = \"all\"", "loss = 0.5", "from_s = 100"})));
  late.duration_s = 3.0;
  EXPECT_EQ(fly(s), fly(late));
}

TEST(FaultMetrics, MetricsCarryTheFaultsAndTheirEvents) {
  Scenario s = parse(with_faults(kMix + std::string("[[fault]]\nkind = \"crash\"\nnodes = [1]\n"
                                                    "from_s = 3.5\n")));
  s.duration_s = 4.0;
  RecorderOptions o;
  o.out_dir = std::string(SWARM_TEST_OUT_DIR) + "/fault_metrics";
  o.trace = false;
  const nlohmann::json m = run_scenario(s, {}, o);
  ASSERT_TRUE(m.contains("faults"));
  ASSERT_EQ(m["faults"].size(), 4u);
  EXPECT_EQ(m["faults"][0]["kind"], "frame_loss");
  EXPECT_NEAR(m["faults"][0]["expected_loss"].get<double>(), 0.2, 1e-9);
  EXPECT_GT(m["faults"][0]["by_node"][0]["lost"].get<int>(), 0);
  EXPECT_GT(m["faults"][2]["by_node"][0]["frames"].get<int>(), 100);
  EXPECT_EQ(m["safety"]["crashed_agents"][0]["agent"], 1);
  EXPECT_GT(m["bus"]["error_frames"].get<int>(), 0);
  ASSERT_TRUE(m.contains("events"));
  int injected = 0;
  for (const auto& e : m["events"]) {
    EXPECT_TRUE(e.contains("t_s"));
    EXPECT_TRUE(e.contains("kind"));
    if (e["kind"] == "fault") ++injected;
  }
  EXPECT_EQ(injected, 4);
  const nlohmann::json plain = run_scenario(parse(with_faults("")), {}, o);
  EXPECT_FALSE(plain.contains("faults"));
  EXPECT_FALSE(plain.contains("events"));
  EXPECT_FALSE(plain["safety"].contains("crashed_agents"));
}

}  // namespace
}  // namespace swarm::sim
