// The processor-in-the-loop trace is complete before QEMU is involved: a fresh controller fed
// only the recorded inputs, through the same runner the image uses, reproduces every recorded
// output bit for bit. Plus the format's own guards: every AgentConfig field travels, damaged
// files are refused, and the comparison finds a single flipped bit.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/capacities.hpp"
#include "hal/sim/sim_hal.hpp"
#include "pil/sim_hal_record.hpp"
#include "pil/trace_format.hpp"
#include "sim_host/pil.hpp"
#include "sim_host/scenario.hpp"

namespace {

namespace pil = swarm::sim::pil;
namespace replay = swarm::pil;

swarm::sim::Scenario reference_scenario() {
  return swarm::sim::load_scenario(SWARM_MCU_SCENARIO,
                                   static_cast<std::uint32_t>(swarm::fw::kMaxAgents));
}

std::vector<std::vector<std::uint8_t>> record(const swarm::sim::Scenario& s,
                                              const std::vector<std::uint8_t>& agents) {
  std::vector<pil::MemorySink> sinks(agents.size());
  std::vector<replay::ByteSink*> ptrs;
  for (auto& k : sinks) ptrs.push_back(&k);
  pil::record_scenario(s, agents, ptrs);
  std::vector<std::vector<std::uint8_t>> out;
  for (auto& k : sinks) out.push_back(std::move(k.bytes));
  return out;
}

pil::TraceFile parse_trace(const std::vector<std::uint8_t>& bytes) {
  pil::MemorySource src(bytes);
  return pil::read_trace(src, "trace");
}

class PilReplay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new swarm::sim::Scenario(reference_scenario());
    traces_ = new std::vector<std::vector<std::uint8_t>>(
        record(*scenario_, {SWARM_MCU_LEADER, SWARM_MCU_FOLLOWER}));
  }
  static void TearDownTestSuite() {
    delete traces_;
    delete scenario_;
  }
  static swarm::sim::Scenario* scenario_;
  static std::vector<std::vector<std::uint8_t>>* traces_;
};
swarm::sim::Scenario* PilReplay::scenario_ = nullptr;
std::vector<std::vector<std::uint8_t>>* PilReplay::traces_ = nullptr;

void expect_identical_replay(const std::vector<std::uint8_t>& bytes, std::uint8_t agent) {
  const pil::TraceFile trace = parse_trace(bytes);
  ASSERT_EQ(trace.config.id, agent);
  ASSERT_GT(trace.outputs.size(), 0u);
  const pil::ResultFile result = pil::replay_on_host(bytes);
  const pil::Comparison c = pil::compare(trace, result);
  EXPECT_TRUE(c.identical()) << pil::describe(c);
  EXPECT_EQ(c.compared, trace.outputs.size());
  EXPECT_EQ(result.trailer.mismatched_ticks, 0u);
  // Not a vacuous match: the agent heard its neighbours, spoke, and moved.
  EXPECT_GT(trace.rx_frames, trace.outputs.size());
  std::size_t sent = 0, moving = 0;
  for (const replay::TickOutputs& o : trace.outputs) {
    sent += o.tx_count;
    if (o.setpoint.vx_mps != 0.0f || o.setpoint.vy_mps != 0.0f) ++moving;
  }
  EXPECT_GT(sent, trace.outputs.size() / 10);
  EXPECT_GT(moving, trace.outputs.size() / 2);
}

TEST_F(PilReplay, LeaderReplaysBitForBit) {
  expect_identical_replay((*traces_)[0], SWARM_MCU_LEADER);
}

TEST_F(PilReplay, FollowerReplaysBitForBit) {
  expect_identical_replay((*traces_)[1], SWARM_MCU_FOLLOWER);
}

// The chained V (scenarios/paper_chained.toml): agent 4 flies its slot relative to agent 2.
// The trace carries the slot reference, so the replay flies the same; without it the replay
// would fly the leader-referenced slot and differ from the first Turn-Back on.
TEST(PilReplayChained, SecondRankFollowerReplaysBitForBit) {
  const swarm::sim::Scenario s = swarm::sim::load_scenario(
      SWARM_MCU_CHAINED_SCENARIO, static_cast<std::uint32_t>(swarm::fw::kMaxAgents));
  ASSERT_EQ(s.slot_reference, swarm::sim::SlotReference::Chained);
  const auto traces = record(s, {4});
  EXPECT_EQ(parse_trace(traces[0]).config.v.reference, swarm::fw::SlotReference::Chained);
  expect_identical_replay(traces[0], 4);
}

TEST_F(PilReplay, TraceCarriesTheSimulationsConfigAndPeriod) {
  const pil::TraceFile t = parse_trace((*traces_)[1]);
  EXPECT_EQ(t.header.tick_period_us, scenario_->step_ms * 1000u);
  EXPECT_EQ(t.header.tick_count,
            static_cast<std::uint32_t>(scenario_->duration_s * 1000.0 / scenario_->step_ms + 0.5));
  EXPECT_EQ(t.config.agent_count, scenario_->agents);
  EXPECT_EQ(t.header.host_max_agents, swarm::fw::kMaxAgents);
}

TEST_F(PilReplay, AChangedInputChangesTheReplay) {
  // The replay depends on the recorded inputs, not on anything else: perturb one localization
  // fix of the follower (byte offset of tick 100's x) and the outputs must differ from there.
  std::vector<std::uint8_t> bytes = (*traces_)[1];
  const pil::TraceFile t = parse_trace(bytes);
  std::size_t offset = 0;  // of tick 100's record: read past the header and 100 records
  {
    pil::MemorySource src(bytes);
    std::vector<std::uint8_t> rbuf(1 << 16);
    replay::Reader r(src, rbuf.data(), rbuf.size());
    replay::TraceHeader h;
    swarm::fw::AgentConfig c;
    ASSERT_TRUE(replay::read_trace_header(r, h, c));
    auto in = std::make_unique<replay::TickInputs>();
    replay::TickOutputs out;
    for (int k = 0; k < 100; ++k) {
      ASSERT_TRUE(replay::read_inputs(r, *in));
      ASSERT_TRUE(replay::read_outputs(r, out));
    }
    offset = r.offset();
  }
  bytes[offset + 4 + 3] ^= 0x01;  // tick (4 bytes), then fix.x: flip a bit of its top byte
  const pil::ResultFile result = pil::replay_on_host(bytes);
  const pil::Comparison c = pil::compare(t, result);
  ASSERT_FALSE(c.identical());
  ASSERT_TRUE(c.first_index.has_value());
  EXPECT_GE(*c.first_index, 100u);
}

TEST_F(PilReplay, AResultOfAnotherConfigurationIsRefused) {
  const pil::TraceFile trace = parse_trace((*traces_)[1]);
  pil::ResultFile result = pil::replay_on_host((*traces_)[1]);
  ASSERT_TRUE(pil::compare(trace, result).identical());
  EXPECT_EQ(result.header.config_digest, replay::agent_config_digest(trace.config));
  result.header.config_digest ^= 1u;
  const pil::Comparison c = pil::compare(trace, result);
  EXPECT_FALSE(c.identical());
  EXPECT_NE(c.problem.find("another configuration"), std::string::npos) << c.problem;
}

// The simulator's side of a hosted node's step (pil/sim_hal_record.hpp): a record's outputs
// applied to the simulator's HAL leave it as the step itself would have, and outputs that do
// not fit its port are refused rather than half applied silently.
TEST(SimHalRecord, OutputsApplyAsTheStepWouldAndThoseThatDoNotFitAreRefused) {
  swarm::hal::sim::SimHal node(20000);
  swarm::can::Frame f;
  f.id = 0x0C800002;
  f.dlc = 8;
  node.can.deliver(f);
  node.can.deliver(f);
  auto in = std::make_unique<replay::TickInputs>();
  replay::inputs_from(node, *in);
  EXPECT_EQ(in->rx_count, 2u);
  EXPECT_EQ(in->tx_free, swarm::hal::sim::kTxQueueCapacity);

  replay::TickOutputs out;
  out.rx_taken = 2;
  out.motion_commands = 1;
  out.setpoint = {1.0f, -0.5f, 0.25f};
  out.tx_count = 2;
  out.tx[0].id = 0x0C800001;
  out.tx[1].id = 0x10C00001;
  ASSERT_TRUE(replay::apply_outputs(out, node));
  EXPECT_EQ(node.can.rx_depth(), 0u);
  EXPECT_EQ(node.can.tx_depth(), 2u);
  EXPECT_EQ(node.can.tx_frame(1).id, 0x10C00001u);
  EXPECT_EQ(node.can.counters().rx_frames, 2u);
  EXPECT_EQ(node.can.counters().tx_frames, 2u);
  EXPECT_EQ(node.motion.commands(), 1u);
  EXPECT_EQ(node.motion.setpoint().vy_mps, -0.5f);

  replay::TickOutputs more = out;  // takes frames that are not there
  more.tx_count = 0;
  EXPECT_FALSE(replay::apply_outputs(more, node));
  replay::TickOutputs refused;  // a refusal while the port has room
  refused.tx_refused = 1;
  EXPECT_FALSE(replay::apply_outputs(refused, node));
  // Filled up, the port refuses and counts as the node's did.
  swarm::hal::sim::SimHal full(20000);
  replay::TickOutputs fill;
  fill.tx_count = static_cast<std::uint16_t>(swarm::hal::sim::kTxQueueCapacity);
  fill.tx_refused = 2;
  ASSERT_TRUE(replay::apply_outputs(fill, full));
  EXPECT_EQ(full.can.counters().tx_dropped, 2u);
}

TEST(PilCompare, FindsASingleFlippedBitAndNamesTheField) {
  replay::TickOutputs a;
  a.motion_commands = 1;
  a.setpoint = {1.0f, 2.0f, 0.5f};
  a.tx_count = 2;
  a.tx[0].id = 0x0C800001;
  a.tx[0].len = 8;
  a.tx[1].id = 0x0C840001;
  a.tx[1].len = 8;
  replay::TickOutputs b = a;
  EXPECT_FALSE(pil::first_difference(a, b).has_value());
  b.tx[1].data[5] ^= 0x10;
  auto d = pil::first_difference(a, b);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->field, "tx[1].data[5]");
  b = a;
  b.setpoint.vy_mps = std::nextafter(2.0f, 3.0f);  // one ulp away
  d = pil::first_difference(a, b);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->field, "setpoint.vy_mps");
  b = a;
  b.setpoint.heading_rad = -a.setpoint.heading_rad;
  EXPECT_EQ(pil::first_difference(a, b)->field, "setpoint.heading_rad");
  b = a;
  b.tx_refused = 1;
  EXPECT_EQ(pil::first_difference(a, b)->field, "tx_refused");
  b = a;
  b.rx_taken = 3;  // the controller took other frames than the recorded one
  EXPECT_EQ(pil::first_difference(a, b)->field, "rx_taken");
}

TEST(TraceFormat, EveryAgentConfigFieldRoundTrips) {
  swarm::fw::AgentConfig c;
  c.id = 3;
  c.agent_count = 7;
  c.algorithm = swarm::fw::Algorithm::SenseAvoid;
  c.v = {12.5f, 0.7f, swarm::fw::SlotReference::Chained};  // not the default: it must travel
  c.cruise_speed_mps = 1.25f;
  c.max_speed_mps = 3.5f;
  c.max_accel_mps2 = 1.75f;
  c.route_length = 3;
  c.route[0] = {1.0f, -2.0f};
  c.route[1] = {30.0f, 4.5f};
  c.route[2] = {-7.0f, 8.25f};
  c.waypoint_radius_m = 2.5f;
  c.fix_sigma_m = 0.25f;
  c.fix_velocity_sigma_mps = 0.075f;
  c.slot_gain_per_s = 0.65f;
  c.separation_m = 3.25f;
  c.separation_gain_per_s = 1.55f;
  c.avoid_half_width_m = 2.2f;
  c.gap_lookahead_m = 6.5f;
  c.exit_margin_m = 3.3f;
  c.safe_dist_m = 6.6f;
  c.queue_spacing_m = 7.5f;
  c.slot_tolerance_m = 1.1f;
  c.detection_range_m = 35.0f;
  c.obstacle_split_m = 2.75f;
  c.same_gap_lateral_m = 3.5f;
  c.same_gap_along_m = 14.0f;
  c.neighbour_reach_m = 28.0f;
  c.queue_arrived_m = 1.25f;
  c.link_loss_hold_s = 0.75f;
  c.state_period_ticks = 6;
  c.heartbeat_period_ticks = 51;
  c.offline_after_ticks = 152;
  c.state_stale_after_ticks = 27;
  c.registration_work_per_step = 123457;
  c.slot_frames_per_tick = 3;
  c.slot_repeats = 2;

  pil::MemorySink sink;
  std::uint8_t buf[64];
  replay::Writer w(sink, buf, sizeof buf);
  replay::write_agent_config(w, c);
  ASSERT_TRUE(w.flush());
  EXPECT_EQ(sink.bytes.size(), replay::agent_config_bytes(c));
  pil::MemorySource src(sink.bytes);
  replay::Reader r(src, buf, sizeof buf);
  swarm::fw::AgentConfig d;
  ASSERT_TRUE(replay::read_agent_config(r, d));
  EXPECT_TRUE(r.at_end());
  EXPECT_EQ(d.id, c.id);
  EXPECT_EQ(d.agent_count, c.agent_count);
  EXPECT_EQ(d.algorithm, c.algorithm);
  EXPECT_EQ(d.v.spacing_m, c.v.spacing_m);
  EXPECT_EQ(d.v.v_angle_rad, c.v.v_angle_rad);
  EXPECT_EQ(d.v.reference, c.v.reference);
  EXPECT_EQ(d.cruise_speed_mps, c.cruise_speed_mps);
  EXPECT_EQ(d.max_speed_mps, c.max_speed_mps);
  EXPECT_EQ(d.max_accel_mps2, c.max_accel_mps2);
  EXPECT_EQ(d.route_length, c.route_length);
  for (std::size_t i = 0; i < d.route.size(); ++i) {
    EXPECT_EQ(d.route[i].x, c.route[i].x) << i;
    EXPECT_EQ(d.route[i].y, c.route[i].y) << i;
  }
  EXPECT_EQ(d.waypoint_radius_m, c.waypoint_radius_m);
  EXPECT_EQ(d.fix_sigma_m, c.fix_sigma_m);
  EXPECT_EQ(d.fix_velocity_sigma_mps, c.fix_velocity_sigma_mps);
  EXPECT_EQ(d.slot_gain_per_s, c.slot_gain_per_s);
  EXPECT_EQ(d.separation_m, c.separation_m);
  EXPECT_EQ(d.separation_gain_per_s, c.separation_gain_per_s);
  EXPECT_EQ(d.avoid_half_width_m, c.avoid_half_width_m);
  EXPECT_EQ(d.gap_lookahead_m, c.gap_lookahead_m);
  EXPECT_EQ(d.exit_margin_m, c.exit_margin_m);
  EXPECT_EQ(d.safe_dist_m, c.safe_dist_m);
  EXPECT_EQ(d.queue_spacing_m, c.queue_spacing_m);
  EXPECT_EQ(d.slot_tolerance_m, c.slot_tolerance_m);
  EXPECT_EQ(d.detection_range_m, c.detection_range_m);
  EXPECT_EQ(d.obstacle_split_m, c.obstacle_split_m);
  EXPECT_EQ(d.same_gap_lateral_m, c.same_gap_lateral_m);
  EXPECT_EQ(d.same_gap_along_m, c.same_gap_along_m);
  EXPECT_EQ(d.neighbour_reach_m, c.neighbour_reach_m);
  EXPECT_EQ(d.queue_arrived_m, c.queue_arrived_m);
  EXPECT_EQ(d.link_loss_hold_s, c.link_loss_hold_s);
  EXPECT_EQ(d.state_period_ticks, c.state_period_ticks);
  EXPECT_EQ(d.heartbeat_period_ticks, c.heartbeat_period_ticks);
  EXPECT_EQ(d.offline_after_ticks, c.offline_after_ticks);
  EXPECT_EQ(d.state_stale_after_ticks, c.state_stale_after_ticks);
  EXPECT_EQ(d.registration_work_per_step, c.registration_work_per_step);
  EXPECT_EQ(d.slot_frames_per_tick, c.slot_frames_per_tick);
  EXPECT_EQ(d.slot_repeats, c.slot_repeats);
  // Serialised again, the copy gives the same bytes: nothing was lost on the way.
  pil::MemorySink again;
  replay::Writer w2(again, buf, sizeof buf);
  replay::write_agent_config(w2, d);
  ASSERT_TRUE(w2.flush());
  EXPECT_EQ(again.bytes, sink.bytes);
}

TEST(TraceFormat, AgentConfigHasNoFieldTheTraceDoesNotCarry) {
  // AgentConfig travels field by field (pil/src/agent_config_codec.cpp). A new field
  // changes the struct's size: add it to write_fields() and read_fields(), raise
  // kAgentConfigVersion
  // (and to EveryAgentConfigFieldRoundTrips above), then update this number.
  EXPECT_EQ(sizeof(swarm::fw::AgentConfig), 252u)
      << "swarm::fw::AgentConfig changed: the PIL trace must carry the new field";
}

// The block is versioned and sized, and its digest (what a hosted node's Hello and the
// image's result carry) is FNV-1a 64 of exactly the block's bytes: one serialisation, one
// fingerprint of it.
TEST(TraceFormat, AgentConfigBlockIsVersionedAndItsDigestIsOfItsBytes) {
  swarm::fw::AgentConfig c;
  c.id = 2;
  c.agent_count = 5;
  pil::MemorySink sink;
  replay::Writer w(sink, nullptr, 0);
  replay::write_agent_config(w, c);
  const std::vector<std::uint8_t> block = sink.bytes;
  ASSERT_EQ(block.size(), replay::agent_config_bytes(c));
  EXPECT_EQ(block[0] | (block[1] << 8), replay::kAgentConfigVersion);
  EXPECT_EQ(static_cast<std::size_t>(block[2] | (block[3] << 8)), block.size() - 4);
  EXPECT_EQ(replay::agent_config_digest(c), replay::fnv1a64(block.data(), block.size()));

  const auto reads = [](std::vector<std::uint8_t> bytes) {
    replay::Reader r(bytes.data(), bytes.size());
    swarm::fw::AgentConfig d;
    return replay::read_agent_config(r, d);
  };
  EXPECT_TRUE(reads(block));
  std::vector<std::uint8_t> bad = block;
  bad[0] ^= 0x01;  // another version
  EXPECT_FALSE(reads(bad));
  bad = block;
  bad[2] = static_cast<std::uint8_t>(bad[2] + 1);  // a length the fields do not fill
  EXPECT_FALSE(reads(bad));

  // Every field counts: the slot repeats (the last field) and the chained V reference.
  swarm::fw::AgentConfig d = c;
  d.slot_repeats = static_cast<std::uint8_t>(c.slot_repeats + 1);
  EXPECT_NE(replay::agent_config_digest(d), replay::agent_config_digest(c));
  d = c;
  d.v.reference = swarm::fw::SlotReference::Chained;
  EXPECT_NE(replay::agent_config_digest(d), replay::agent_config_digest(c));
}

TEST(TraceFormat, RefusesDamagedFiles) {
  const std::vector<std::uint8_t> not_a_trace = {'S', 'W', 'P', 'I', 'L', 'X', 'X', 'X', 1, 0};
  EXPECT_THROW(parse_trace(not_a_trace), std::runtime_error);

  swarm::sim::Scenario s = reference_scenario();
  s.duration_s = 1.0;
  std::vector<std::uint8_t> t = record(s, {1})[0];
  EXPECT_NO_THROW(parse_trace(t));
  std::vector<std::uint8_t> truncated(t.begin(), t.end() - 1);
  EXPECT_THROW(parse_trace(truncated), std::runtime_error);
  std::vector<std::uint8_t> longer = t;
  longer.push_back(0);
  EXPECT_THROW(parse_trace(longer), std::runtime_error);
  std::vector<std::uint8_t> version = t;
  version[8] = 99;
  EXPECT_THROW(parse_trace(version), std::runtime_error);

  // The runner refuses them too, and says so in the result's trailer.
  const pil::ResultFile r = pil::replay_on_host(truncated);
  EXPECT_EQ(r.trailer.status, replay::RunStatus::BadTrace);
  EXPECT_EQ(r.trailer.ticks + 1u, parse_trace(t).outputs.size());
}

}  // namespace
