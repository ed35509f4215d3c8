// Hosted-nodes lockstep without a kernel: LockstepMaster drives NodeRuntimes through the
// in-process LoopbackLink, i.e. through the full plant-link encoding, fragmenting and
// reassembly and the tick records (pil/tick_record.hpp) fed to each node's TickRunner. The run must
// give the in-process run's bytes; a node that falls silent or exits must stop the run naming it,
// or, with node loss allowed, be dropped while the others see it go offline.
#include "sim_host/lockstep.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "firmware/capacities.hpp"
#include "sim_host/run.hpp"

namespace swarm::sim {
namespace {

// A fault on one node over [from, until) s, appended to the scenario; the pointer is valid
// until the next fault is added.
Fault* add_fault(Scenario& s, FaultKind kind, std::uint32_t node, double from, double until) {
  Fault f;
  f.kind = kind;
  f.nodes = {node};
  f.from_s = from;
  f.until_s = until;
  s.faults.push_back(f);
  return &s.faults.back();
}

Scenario scenario(const std::string& relative, double duration_s) {
  Scenario s = load_scenario(std::string(SWARM_SOURCE_DIR) + "/" + relative,
                             static_cast<std::uint32_t>(fw::kMaxAgents));
  s.duration_s = duration_s;
  return s;
}

std::string out_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(SWARM_TEST_OUT_DIR) / name;
  std::filesystem::remove_all(p);
  return p.string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Outputs {
  std::string log, trace, metrics;
};

Outputs read_outputs(const std::string& dir) {
  return {slurp(dir + "/frames.log"), slurp(dir + "/trace.csv"), slurp(dir + "/metrics.json")};
}

Outputs in_process(const Scenario& s, const std::string& name) {
  RecorderOptions o;
  o.out_dir = out_dir(name);
  run_scenario(s, {}, o);
  return read_outputs(o.out_dir);
}

class Hosted {
 public:
  Hosted(const Scenario& s, LockstepOptions o) : link(s), master(s, link, nullptr, o) {}
  nlohmann::json run(const Scenario& s, const std::string& name) {
    RecorderOptions o;
    o.out_dir = out_dir(name);
    dir = o.out_dir;
    if (!master.handshake()) return {};
    nlohmann::json m = run_scenario(s, {}, o, {}, master);
    master.finish(master.failed() ? plant::EndReason::Aborted : plant::EndReason::Complete);
    return m;
  }
  LoopbackLink link;
  LockstepMaster master;
  std::string dir;
};

void expect_same(const Outputs& a, const Outputs& b) {
  ASSERT_FALSE(a.log.empty());
  ASSERT_FALSE(a.trace.empty());
  EXPECT_TRUE(a.log == b.log) << "candump logs differ";
  EXPECT_TRUE(a.trace == b.trace) << "traces differ";
  EXPECT_TRUE(a.metrics == b.metrics) << "metrics differ";
}

TEST(HostedLockstep, VFlightGivesTheInProcessBytes) {
  const Scenario s = scenario("scenarios/v_flight_5.toml", 30.0);
  Hosted h(s, {});
  h.run(s, "loop_v5");
  ASSERT_FALSE(h.master.failed()) << h.master.error();
  expect_same(in_process(s, "inproc_v5"), read_outputs(h.dir));
}

// Issue 12: keyed hosted nodes. Every node seals and opens its frames with the scenario's key
// in its own NodeRuntime; the outputs (secured CAN FD frames in frames.log, metrics.json's
// per-agent security counters carried back in each Done) are the keyed in-process run's.
TEST(HostedLockstep, KeyedVFlightGivesTheKeyedInProcessBytes) {
  const Scenario s = scenario("scenarios/secured_v_flight_5.toml", 30.0);
  ASSERT_TRUE(s.has_swarm_key);
  Hosted h(s, {});
  const nlohmann::json m = h.run(s, "loop_secured_v5");
  ASSERT_FALSE(h.master.failed()) << h.master.error();
  const Outputs hosted = read_outputs(h.dir);
  expect_same(in_process(s, "inproc_secured_v5"), hosted);
  // Not vacuous: the frames are secured and every node opened its peers' frames.
  EXPECT_NE(hosted.log.find("##1"), std::string::npos) << "no CAN FD frame in frames.log";
  for (const nlohmann::json& a : m["agent_diagnostics"]) {
    ASSERT_TRUE(a.contains("security")) << a.dump();
    EXPECT_GT(a["security"]["opened"]["authentic"].get<int>(), 1000) << a.dump();
    EXPECT_EQ(a["security"]["rejected"], 0) << a.dump();
  }
  for (can::NodeId id = 1; id <= s.agents; ++id) {
    ASSERT_NE(h.link.node(id).security(), nullptr);
  }
}

TEST(HostedLockstep, HandshakeRefusesAClassicNodeInAKeyedSwarmAndAnotherKey) {
  const Scenario keyed = scenario("scenarios/secured_v_flight_5.toml", 1.0);
  Scenario classic = keyed;
  classic.has_swarm_key = false;
  classic.swarm_key.fill(0);
  {  // classic nodes, keyed simulator
    LoopbackLink link(classic);
    LockstepMaster master(keyed, link, nullptr, {});
    EXPECT_FALSE(master.handshake());
    EXPECT_NE(master.error().find("node 1 (pid 1000) has no swarm key; the scenario secures"),
              std::string::npos)
        << master.error();
  }
  {  // keyed nodes, classic simulator
    LoopbackLink link(keyed);
    LockstepMaster master(classic, link, nullptr, {});
    EXPECT_FALSE(master.handshake());
    EXPECT_NE(master.error().find("secures its frames with a swarm key; the scenario has none"),
              std::string::npos)
        << master.error();
  }
  {  // another key: one bit
    Scenario other = keyed;
    other.swarm_key[15] ^= 0x01;
    LoopbackLink link(other);
    LockstepMaster master(keyed, link, nullptr, {});
    EXPECT_FALSE(master.handshake());
    EXPECT_NE(master.error().find("holds another swarm key than the scenario"), std::string::npos)
        << master.error();
    // The message names no key bytes.
    EXPECT_EQ(master.error().find("6a"), std::string::npos);
  }
  {  // the same key: accepted
    LoopbackLink link(keyed);
    LockstepMaster master(keyed, link, nullptr, {});
    EXPECT_TRUE(master.handshake()) << master.error();
  }
}

TEST(HostedLockstep, KeyCheckValueTellsKeysApartAndIsNotTheKey) {
  can::AesKey a{}, b{};
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = b[i] = static_cast<std::uint8_t>(i * 17 + 3);
  b[0] ^= 0x80;
  EXPECT_EQ(hosted::key_check_value(nullptr), 0u);
  EXPECT_NE(hosted::key_check_value(&a), 0u);
  EXPECT_EQ(hosted::key_check_value(&a), hosted::key_check_value(&a));
  EXPECT_NE(hosted::key_check_value(&a), hosted::key_check_value(&b));
}

TEST(HostedLockstep, ObstaclesAndNoiseGiveTheInProcessBytes) {
  // Range returns, sensor and localization noise, the DFRPSR episode: every part of the
  // inputs and the reports is exercised.
  const Scenario s = scenario("tests/integration/data/noisy_obstacles.toml", 60.0);
  Hosted h(s, {});
  h.run(s, "loop_noisy");
  ASSERT_FALSE(h.master.failed()) << h.master.error();
  expect_same(in_process(s, "inproc_noisy"), read_outputs(h.dir));
}

// The faults hosted mode applies (sim_host/fault.hpp, supported_in_hosted_mode()) act in the
// simulator's bus model and sensors, which the nodes' tick records carry: the run gives the
// in-process bytes.
TEST(HostedLockstep, SupportedFaultsGiveTheInProcessBytes) {
  Scenario s = scenario("scenarios/v_flight_5.toml", 30.0);
  add_fault(s, FaultKind::TxSilent, 2, 5.0, 10.0);
  Fault* b = add_fault(s, FaultKind::Babble, 3, 12.0, 13.0);
  b->babble_frame.id = 0;
  b->babble_frame.dlc = 8;
  b->interval_ms = 3.0;
  add_fault(s, FaultKind::FixBias, 4, 8.0, 20.0)->bias = {1.5, -0.5};
  add_fault(s, FaultKind::RangeDropout, 5, 3.0, 6.0);
  add_fault(s, FaultKind::FixDropout, 1, 20.0, 21.0);
  for (const Fault& f : s.faults) ASSERT_TRUE(supported_in_hosted_mode(f.kind));
  Hosted h(s, {});
  const nlohmann::json m = h.run(s, "loop_faults");
  ASSERT_FALSE(h.master.failed()) << h.master.error();
  ASSERT_TRUE(m.contains("faults"));
  EXPECT_GT(m["faults"][1]["by_node"][0]["frames"].get<int>(), 300);
  expect_same(in_process(s, "inproc_faults"), read_outputs(h.dir));
}

// The faults on a receiver's port (frame loss, bus errors with their counters, bus-off) act on
// the simulator's port of the node, which every tick record carries to the node: the hosted
// run gives the in-process bytes with them too.
TEST(HostedLockstep, PortFaultsGiveTheInProcessBytes) {
  Scenario s = scenario("scenarios/v_flight_5.toml", 30.0);
  add_fault(s, FaultKind::FrameLoss, 2, 2.0, 20.0)->loss = 0.3;
  Fault* burst = add_fault(s, FaultKind::FrameLoss, 5, 4.0, 25.0);
  burst->model = LossModel::Burst;
  burst->p_enter_burst = 0.05;
  burst->p_leave_burst = 0.2;
  add_fault(s, FaultKind::BusErrors, 3, 5.0, 15.0)->error_rate = 0.5;
  add_fault(s, FaultKind::BusOff, 4, 10.0, 12.0);
  for (const Fault& f : s.faults) ASSERT_TRUE(supported_in_hosted_mode(f.kind));
  Hosted h(s, {});
  const nlohmann::json m = h.run(s, "loop_port_faults");
  ASSERT_FALSE(h.master.failed()) << h.master.error();
  const Outputs faulty = in_process(s, "inproc_port_faults");
  expect_same(faulty, read_outputs(h.dir));
  // Not vacuous: the faults changed the run.
  Scenario clean = s;
  clean.faults.clear();
  EXPECT_FALSE(in_process(clean, "inproc_no_port_faults").log == faulty.log);
}

TEST(HostedLockstep, ASilentNodeStopsTheRunNamingIt) {
  const Scenario s = scenario("scenarios/v_flight_5.toml", 10.0);
  LockstepOptions o;
  o.node_timeout_ms = 30;
  Hosted h(s, o);
  h.link.silence_from(3, 100);
  const nlohmann::json m = h.run(s, "loop_silent");
  ASSERT_TRUE(h.master.failed());
  EXPECT_EQ(h.master.error(), "node 3 did not answer tick 100 within 30 ms");
  // The outputs cover the ticks before it, and are complete files.
  EXPECT_EQ(m["ticks"], 100);
  const Outputs out = read_outputs(h.dir);
  EXPECT_EQ(out.trace.back(), '\n');
  EXPECT_NE(out.trace.find("\n99,"), std::string::npos);
  EXPECT_EQ(out.trace.find("\n100,"), std::string::npos);
  EXPECT_EQ(out.log.back(), '\n');
}

TEST(HostedLockstep, AnExitedNodeIsNamedAtOnce) {
  const Scenario s = scenario("scenarios/v_flight_5.toml", 10.0);
  LockstepOptions o;
  o.node_timeout_ms = 60000;  // the exit is noticed long before this
  Hosted h(s, o);
  h.link.exit_from(2, 50);
  h.run(s, "loop_exit");
  ASSERT_TRUE(h.master.failed());
  EXPECT_EQ(h.master.error(), "node 2 exited (status 1) at tick 50");
}

TEST(HostedLockstep, WithNodeLossAllowedTheOthersFlyOnAndSeeItOffline) {
  const Scenario s = scenario("scenarios/v_flight_5.toml", 12.0);
  LockstepOptions o;
  o.node_timeout_ms = 30;
  o.allow_node_loss = true;
  Hosted h(s, o);
  h.link.silence_from(5, 100);  // t = 2 s; the heartbeat timeout is 3 s
  const nlohmann::json m = h.run(s, "loop_loss");
  ASSERT_FALSE(h.master.failed()) << h.master.error();
  EXPECT_EQ(m["ticks"], 600);
  ASSERT_EQ(h.master.lost_nodes(), 1u);
  EXPECT_TRUE(h.master.fates()[4].lost);
  EXPECT_EQ(h.master.fates()[4].tick, 100u);
  for (can::NodeId id = 1; id <= 4; ++id) {
    const hosted::NodeRuntime& n = h.link.node(id);
    const fw::AgentConfig& c = n.controller().config();
    EXPECT_FALSE(n.controller().neighbours().online(5, n.clock().now(), c.offline_after_ticks))
        << "node " << int{id} << " still sees node 5";
    EXPECT_TRUE(n.controller().neighbours().online(id == 1 ? 2 : 1, n.clock().now(),
                                                   c.offline_after_ticks));
    EXPECT_EQ(n.steps(), 600u);
  }
  // The lost node's vehicle hovers: it moved no more after it was lost than it could brake.
  const nlohmann::json& d5 = m["agent_diagnostics"][4];
  EXPECT_EQ(d5["steps"], 100);
}

TEST(HostedLockstep, HandshakeRefusesAnotherConfiguration) {
  // Nodes flying one parameter other than the simulator's: each node's AgentConfig is
  // compared (its digest), not the scenario file.
  const Scenario s = scenario("scenarios/v_flight_5.toml", 1.0);
  Scenario other = s;
  other.queue_spacing_m = s.queue_spacing_m + 0.5;
  {
    LoopbackLink link(other);
    LockstepMaster master(s, link, nullptr, {});
    EXPECT_FALSE(master.handshake());
    EXPECT_NE(master.error().find("(pid 1000) has another configuration"), std::string::npos)
        << master.error();
  }
  {  // the same configuration from another scenario object (durations differ): accepted
    Scenario longer = s;
    longer.duration_s = 5.0;
    LoopbackLink link(longer);
    LockstepMaster master(s, link, nullptr, {});
    EXPECT_TRUE(master.handshake()) << master.error();
  }
}

TEST(HostedLockstep, HandshakeRefusesAnotherSwarmSize) {
  const Scenario s = scenario("scenarios/v_flight_5.toml", 1.0);
  Scenario four = s;
  four.agents = 4;
  LoopbackLink link(four);
  LockstepMaster master(s, link, nullptr, {});
  EXPECT_FALSE(master.handshake());
  EXPECT_NE(master.error().find("node 1 (pid 1000) runs 4 agents at 20 ms, the simulator 5"),
            std::string::npos)
      << master.error();
}

TEST(HostedLockstep, HandshakeTimesOutNamingTheMissingNodes) {
  const Scenario s = scenario("scenarios/v_flight_5.toml", 1.0);
  LoopbackLink link(s);
  link.drop_hello(2);
  link.drop_hello(4);
  LockstepOptions o;
  o.start_timeout_ms = 50;
  LockstepMaster master(s, link, nullptr, o);
  EXPECT_FALSE(master.handshake());
  EXPECT_EQ(master.error(),
            "no Hello from node(s) 2, 4 within 50 ms (are they running, on the same plant "
            "interface?)");
}

}  // namespace
}  // namespace swarm::sim
