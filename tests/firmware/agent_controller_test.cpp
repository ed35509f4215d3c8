#include "firmware/agent_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hal/sim/sim_hal.hpp"

using namespace swarm;
using namespace swarm::fw;

namespace {

AgentConfig follower_config(can::NodeId id, std::uint8_t n) {
  AgentConfig c;
  c.id = id;
  c.agent_count = n;
  c.v = VShape{10.0f, 0.6f};
  c.route_length = 1;
  c.route[0] = {1000.0f, 0.0f};
  return c;
}

struct Node {
  explicit Node(const AgentConfig& c) : hal(20000), controller(c, hal.hal()) {
    hal.range.scan().range_m.fill(40.0f);
    hal.range.scan().max_range_m = 40.0f;
    hal.range.scan().valid = true;
    set_fix(0.0f, 0.0f, 0.0f, 0.0f);
  }
  void set_fix(float x, float y, float vx, float vy) {
    hal::LocalizationFix f;
    f.x_m = x;
    f.y_m = y;
    f.vx_mps = vx;
    f.vy_mps = vy;
    f.valid = true;
    hal.localization.set(f);
  }
  void step_at(hal::Tick t) {
    hal.clock.set(t);
    controller.step();
  }
  std::vector<can::Message> drain_tx() {
    std::vector<can::Message> out;
    while (hal.can.tx_pending()) {
      can::Message m;
      EXPECT_EQ(can::decode(hal.can.tx_head().classic(), m), can::Status::Ok);
      out.push_back(m);
      hal.can.pop_tx_head();
    }
    return out;
  }
  hal::sim::SimHal hal;
  AgentController controller;
};

can::Frame frame_of(const can::AgentPose& p, can::NodeId sender, std::uint8_t counter) {
  can::Frame f;
  EXPECT_EQ(can::encode(p, sender, counter, f), can::Status::Ok);
  return f;
}
can::Frame frame_of(const can::AgentMotion& m, can::NodeId sender, std::uint8_t counter) {
  can::Frame f;
  EXPECT_EQ(can::encode(m, sender, counter, f), can::Status::Ok);
  return f;
}
can::Frame frame_of(const can::Heartbeat& m, can::NodeId sender, std::uint8_t counter) {
  can::Frame f;
  EXPECT_EQ(can::encode(m, sender, counter, f), can::Status::Ok);
  return f;
}

}  // namespace

TEST(AgentController, BroadcastRatesOverOneSecond) {
  Node n(follower_config(2, 3));
  int pose = 0, motion = 0, heartbeat = 0;
  for (hal::Tick t = 0; t < 50; ++t) {
    n.step_at(t);
    for (const can::Message& m : n.drain_tx()) {
      EXPECT_EQ(m.sender, 2);
      pose += m.type == can::MessageType::AgentPose;
      motion += m.type == can::MessageType::AgentMotion;
      heartbeat += m.type == can::MessageType::Heartbeat;
    }
  }
  EXPECT_EQ(pose, 10);
  EXPECT_EQ(motion, 10);
  EXPECT_EQ(heartbeat, 1);
  EXPECT_EQ(n.controller.diagnostics().steps, 50u);
}

TEST(AgentController, CountersRollPerMessageType) {
  Node n(follower_config(2, 3));
  std::vector<std::uint8_t> counters;
  for (hal::Tick t = 0; t < 200; ++t) {
    n.step_at(t);
    for (const can::Message& m : n.drain_tx()) {
      if (m.type == can::MessageType::AgentPose) counters.push_back(m.counter);
    }
  }
  ASSERT_EQ(counters.size(), 40u);
  for (std::size_t i = 1; i < counters.size(); ++i) {
    EXPECT_EQ(counters[i], (counters[i - 1] + 1) % 16);
  }
}

TEST(AgentController, FollowerWaitsForTheLeaderThenFailsSafeWhenItIsLost) {
  Node n(follower_config(2, 3));
  n.step_at(0);
  EXPECT_EQ(n.controller.status().mode, can::Mode::Standby);  // never heard: waiting
  EXPECT_FLOAT_EQ(n.hal.motion.setpoint().vx_mps, 0.0f);
  EXPECT_EQ(n.controller.diagnostics().leader_lost, 0u);
  n.hal.can.deliver(frame_of(can::AgentPose{20.0f, 0.0f, 0.0f}, 1, 0));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
  n.step_at(1);
  EXPECT_EQ(n.controller.status().mode, can::Mode::Formation);
  n.hal.can.deliver(frame_of(can::Heartbeat{}, 3, 0));  // agent 3 still heard: the bus is not
  n.step_at(1 + 20);
  n.step_at(1 + 26);  // leader silent beyond the 25-tick staleness bound
  EXPECT_EQ(n.controller.status().mode, can::Mode::Failsafe);
  EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::LeaderLost);
  EXPECT_FLOAT_EQ(n.hal.motion.setpoint().vx_mps, 0.0f);  // no reference: hover in place
  EXPECT_EQ(n.controller.diagnostics().leader_lost, 1u);
  const auto lost = static_cast<std::size_t>(can::FailsafeReason::LeaderLost);
  EXPECT_EQ(n.controller.diagnostics().failsafe_steps[lost], 1u);
  EXPECT_EQ(n.controller.diagnostics().failsafe_entries[lost], 1u);
}

// Nobody heard for the staleness bound after someone was: the bus-silent failsafe (hover,
// no election, counted), on the bus in the Heartbeat; left at the first frame heard.
TEST(AgentController, AnAgentThatHearsNobodyHoldsTheBusSilentFailsafeAndLeavesIt) {
  Node n(follower_config(2, 3));
  n.hal.can.deliver(frame_of(can::AgentPose{20.0f, 0.0f, 0.0f}, 1, 0));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
  n.step_at(0);
  EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::None);
  bool said = false;
  for (hal::Tick t = 1; t <= 200; ++t) {  // 4 s unheard: past offline_after too
    // Trouble on the bus all along: frames from an ID outside the swarm, rejected (a babbler's;
    // without any, the agent would be the last survivor: the next test).
    n.hal.can.deliver(frame_of(can::AgentPose{0.0f, 0.0f, 0.0f}, 9, static_cast<std::uint8_t>(t)));
    n.step_at(t);
    for (const can::Message& m : n.drain_tx()) {
      if (m.type == can::MessageType::Heartbeat && t > 30) {
        EXPECT_EQ(m.heartbeat.failsafe, can::FailsafeReason::BusSilent);
        EXPECT_EQ(m.heartbeat.mode, can::Mode::Failsafe);
        said = true;
      }
    }
    if (t < 25) {
      EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::None) << t;
    } else if (t >= 26) {
      EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::BusSilent) << t;
    }
  }
  EXPECT_TRUE(said) << "no Heartbeat carried the failsafe";
  EXPECT_EQ(n.controller.diagnostics().leader_elections, 0u) << "it elected itself";
  EXPECT_EQ(n.controller.status().role, can::Role::Follower);
  const auto silent = static_cast<std::size_t>(can::FailsafeReason::BusSilent);
  EXPECT_GE(n.controller.diagnostics().failsafe_steps[silent], 170u);
  EXPECT_EQ(n.controller.diagnostics().failsafe_entries[silent], 1u);
  EXPECT_EQ(n.controller.diagnostics().leader_lost, 0u);
  n.hal.can.deliver(frame_of(can::AgentPose{20.0f, 0.0f, 0.0f}, 1, 1));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 1));
  n.step_at(201);
  EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::None);
  EXPECT_EQ(n.controller.status().mode, can::Mode::Formation);
}

TEST(AgentController, TheLastSurvivorOnAQuietBusElectsItselfAfterTheMembershipTimeout) {
  // The leader heard once, then nothing: no frame rejected, none of ours refused. The agent
  // holds the bus-silent hover until nobody was heard for offline_after, then it is alone:
  // it elects itself and leads.
  const AgentConfig cfg = follower_config(2, 2);
  Node n(cfg);
  n.hal.can.deliver(frame_of(can::AgentPose{20.0f, 0.0f, 0.0f}, 1, 0));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
  n.step_at(0);
  hal::Tick led = 0;
  for (hal::Tick t = 1; t <= 250 && led == 0; ++t) {
    n.step_at(t);
    n.drain_tx();
    if (t > 26 && t < cfg.offline_after_ticks) {
      EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::BusSilent) << t;
    }
    if (n.controller.status().role == can::Role::Leader) led = t;
  }
  EXPECT_EQ(led, cfg.offline_after_ticks);
  EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::None);
  EXPECT_EQ(n.controller.diagnostics().leader_elections, 1u);
  const auto silent = static_cast<std::size_t>(can::FailsafeReason::BusSilent);
  EXPECT_EQ(n.controller.diagnostics().failsafe_entries[silent], 1u);
}

TEST(AgentController, FollowerFliesTowardsItsSlotBehindTheLeader) {
  Node n(follower_config(2, 3));
  n.hal.can.deliver(frame_of(can::AgentPose{20.0f, 0.0f, 0.0f}, 1, 0));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
  n.step_at(0);
  const ControllerStatus& s = n.controller.status();
  EXPECT_EQ(s.mode, can::Mode::Formation);
  EXPECT_EQ(s.leader, 1);
  ASSERT_TRUE(s.target_valid);
  const Offset o = slot_offset(2, VShape{10.0f, 0.6f});
  EXPECT_NEAR(s.target.x, 20.0f + 2.0f * 0.02f + o.forward_m, 1e-4);
  EXPECT_NEAR(s.target.y, o.left_m, 1e-4);
  EXPECT_GT(n.hal.motion.setpoint().vx_mps, 2.0f);  // slot ahead of us: faster than the leader
  EXPECT_GT(n.hal.motion.setpoint().vy_mps, 0.0f);  // left leg
  EXPECT_EQ(n.hal.motion.commands(), 1u);
}

// [swarm] slot_reference: agent 4's V slot, with agent 2 (the agent ahead of it on the left
// leg) 3 m off its own slot. The leader reference puts agent 4 at its offset from UAV 1; the
// chained V one spacing back along the leg from agent 2, wherever agent 2 is; with agent 2
// silent the chained V falls back to the leader. Either way agent 4 reports agent 2 as its
// immediate leader.
namespace {
struct SlotTarget {
  Point target;
  can::NodeId leader;
};
SlotTarget v_slot_target(SlotReference reference, bool agent2_heard) {
  AgentConfig c = follower_config(4, 5);
  c.v.reference = reference;
  Node n(c);
  n.hal.can.deliver(frame_of(can::AgentPose{20.0f, 0.0f, 0.0f}, 1, 0));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
  if (agent2_heard) {
    const Offset o2 = slot_offset(2, c.v);
    n.hal.can.deliver(frame_of(can::AgentPose{20.0f + o2.forward_m - 3.0f, o2.left_m, 0.0f}, 2, 0));
    n.hal.can.deliver(frame_of(
        can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Follower, 1, 2}, 2, 0));
  }
  n.step_at(0);
  EXPECT_TRUE(n.controller.status().target_valid);
  EXPECT_EQ(n.controller.status().mode, can::Mode::Formation);
  return {n.controller.status().target, n.controller.status().leader};
}
}  // namespace

TEST(AgentController, ChainedVReferencesTheSlotToTheAgentAheadOnTheLeg) {
  const VShape v{10.0f, 0.6f};
  const Offset o4 = slot_offset(4, v), o2 = slot_offset(2, v);
  const Offset step = offset_from_immediate_leader(4, v);
  const float ahead = 2.0f * 0.02f;  // both poses extrapolated one tick at 2 m/s
  const float pose_lsb = 0.01f;      // AgentPose carries positions in 1 cm steps

  const SlotTarget leader = v_slot_target(SlotReference::Leader, true);
  EXPECT_EQ(leader.leader, 2);
  EXPECT_NEAR(leader.target.x, 20.0f + ahead + o4.forward_m, 1e-4);
  EXPECT_NEAR(leader.target.y, o4.left_m, 1e-4);

  const SlotTarget chained = v_slot_target(SlotReference::Chained, true);
  EXPECT_EQ(chained.leader, 2);
  EXPECT_NEAR(chained.target.x, 20.0f + ahead + o2.forward_m - 3.0f + step.forward_m, pose_lsb);
  EXPECT_NEAR(chained.target.y, o2.left_m + step.left_m, pose_lsb);
  // agent 2's error, passed on down the leg
  EXPECT_NEAR(chained.target.x - leader.target.x, -3.0f, pose_lsb);
  EXPECT_NEAR(chained.target.y - leader.target.y, 0.0f, pose_lsb);

  const SlotTarget fallback = v_slot_target(SlotReference::Chained, false);
  EXPECT_EQ(fallback.leader, 2);
  EXPECT_NEAR(fallback.target.x, leader.target.x, 1e-4);
  EXPECT_NEAR(fallback.target.y, leader.target.y, 1e-4);
}

// Slots 2 and 3 have the leader ahead of them: the chained V is the leader's V there.
TEST(AgentController, ChainedVIsTheLeadersVForTheFirstRank) {
  for (const SlotReference r : {SlotReference::Leader, SlotReference::Chained}) {
    AgentConfig c = follower_config(3, 5);
    c.v.reference = r;
    Node n(c);
    n.hal.can.deliver(frame_of(can::AgentPose{20.0f, 0.0f, 0.0f}, 1, 0));
    n.hal.can.deliver(frame_of(
        can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
    n.step_at(0);
    const Offset o = slot_offset(3, c.v);
    EXPECT_EQ(n.controller.status().leader, 1);
    EXPECT_NEAR(n.controller.status().target.x, 20.0f + 0.04f + o.forward_m, 1e-4);
    EXPECT_NEAR(n.controller.status().target.y, o.left_m, 1e-4);
  }
}

TEST(AgentController, SpeedIsNeverCommandedBeyondTheLimit) {
  Node n(follower_config(2, 3));
  n.hal.can.deliver(frame_of(can::AgentPose{500.0f, 0.0f, 0.0f}, 1, 0));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{2.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
  n.step_at(0);
  const hal::MotionSetpoint sp = n.hal.motion.setpoint();
  EXPECT_LE(std::hypot(sp.vx_mps, sp.vy_mps), 4.0f + 1e-5f);
}

TEST(AgentController, RejectsOwnIdRepeatsBadFramesAndStrangers) {
  Node n(follower_config(2, 3));
  const can::Frame good = frame_of(can::AgentPose{1.0f, 1.0f, 0.0f}, 1, 5);
  n.hal.can.deliver(good);
  n.hal.can.deliver(good);                                              // stale repeat
  n.hal.can.deliver(frame_of(can::AgentPose{1.0f, 1.0f, 0.0f}, 2, 0));  // claims our ID
  n.hal.can.deliver(frame_of(can::AgentPose{1.0f, 1.0f, 0.0f}, 9, 0));  // not in the swarm
  can::Frame bad = good;
  bad.data[4] ^= 0x10;
  n.hal.can.deliver(bad);
  can::Frame short_dlc = good;
  short_dlc.dlc = 5;
  n.hal.can.deliver(short_dlc);
  can::Frame unknown = good;
  unknown.id = 0x1FFFFF00u | 1u;
  n.hal.can.deliver(unknown);
  n.step_at(0);
  const Diagnostics& d = n.controller.diagnostics();
  EXPECT_EQ(d.rx_frames, 7u);
  EXPECT_EQ(d.rx_accepted, 1u);
  EXPECT_EQ(d.rx_repeated, 1u);
  EXPECT_EQ(d.rx_own_id, 1u);
  EXPECT_EQ(d.rx_foreign_id, 1u);
  EXPECT_EQ(d.rx_rejected[static_cast<int>(can::Status::BadCrc)], 1u);
  EXPECT_EQ(d.rx_rejected[static_cast<int>(can::Status::WrongDlc)], 1u);
  EXPECT_GE(d.rx_rejected[static_cast<int>(can::Status::UnknownId)] +
                d.rx_rejected[static_cast<int>(can::Status::ReservedBits)],
            1u);
  EXPECT_EQ(d.rejected_total(), 6u);
}

TEST(AgentController, SkippedTicksAreOverrunsAndRepeatedTicksAreRefused) {
  Node n(follower_config(2, 3));
  n.step_at(0);
  n.step_at(1);
  n.step_at(1);
  n.step_at(5);
  EXPECT_EQ(n.controller.diagnostics().overruns, 3u);
  EXPECT_EQ(n.controller.diagnostics().repeated_ticks, 1u);
  EXPECT_EQ(n.controller.diagnostics().steps, 3u);
}

TEST(AgentController, InvalidLocalizationHoldsPosition) {
  Node n(follower_config(2, 3));
  n.hal.localization.set(hal::LocalizationFix{});
  n.step_at(0);
  EXPECT_EQ(n.controller.status().mode, can::Mode::Standby);  // never valid: not a failsafe
  EXPECT_EQ(n.controller.status().failsafe, can::FailsafeReason::None);
  EXPECT_EQ(n.controller.diagnostics().localization_invalid, 1u);
  for (const can::Message& m : n.drain_tx()) EXPECT_NE(m.type, can::MessageType::AgentPose);
}

TEST(AgentController, LeaderFliesTheRouteAtCruiseSpeedAndStopsAtTheEnd) {
  AgentConfig c = follower_config(1, 3);
  c.route_length = 2;
  c.route[0] = {10.0f, 0.0f};
  c.route[1] = {10.0f, 100.0f};
  Node n(c);
  n.step_at(0);
  EXPECT_EQ(n.controller.status().role, can::Role::Leader);
  EXPECT_NEAR(n.hal.motion.setpoint().vx_mps, 2.0f, 1e-5);
  n.set_fix(9.0f, 0.0f, 2.0f, 0.0f);  // within the waypoint radius: next leg, north
  n.step_at(1);
  EXPECT_EQ(n.controller.status().waypoint, 1);
  EXPECT_GT(n.hal.motion.setpoint().vy_mps, 1.9f);
  n.set_fix(10.0f, 99.5f, 0.0f, 2.0f);
  n.step_at(2);
  EXPECT_TRUE(n.controller.status().route_done);
  EXPECT_FLOAT_EQ(n.hal.motion.setpoint().vy_mps, 0.0f);
}

TEST(AgentController, SeparationLayerPushesAwayFromACloseNeighbour) {
  Node n(follower_config(2, 3));
  n.set_fix(0.0f, 0.0f, 0.0f, 0.0f);
  // Leader far ahead-left so the slot pull is small sideways; agent 3 one metre to our right.
  n.hal.can.deliver(frame_of(can::AgentPose{8.2f, -5.6f, 0.0f}, 1, 0));
  n.hal.can.deliver(
      frame_of(can::AgentMotion{0.0f, 0.0f, can::Mode::Formation, can::Role::Leader, 0, 1}, 1, 0));
  n.hal.can.deliver(frame_of(can::AgentPose{0.0f, -1.0f, 0.0f}, 3, 0));
  n.hal.can.deliver(frame_of(
      can::AgentMotion{0.0f, 0.0f, can::Mode::Formation, can::Role::Follower, 1, 3}, 3, 0));
  n.step_at(0);
  EXPECT_GT(n.hal.motion.setpoint().vy_mps, 1.0f);  // pushed to the left, away from agent 3
}

TEST(AgentController, FollowerAdoptsTheLeadersReshapeCommand) {
  Node n(follower_config(3, 3));
  can::Frame f;
  ASSERT_EQ(can::encode(can::ReshapeCommand{1, can::ReshapeCase::Gap, can::Merge::RightIntoLeft,
                                            can::Phase::Reshape, 8.0f, 10.0f},
                        1, 0, f),
            can::Status::Ok);
  n.hal.can.deliver(f);
  n.step_at(0);
  EXPECT_TRUE(n.controller.navigation().psr());
  EXPECT_EQ(n.controller.navigation().decision().merge, can::Merge::RightIntoLeft);
}

TEST(AgentController, HeartbeatUptimeSaturatesInsteadOfStopping) {
  Node n(follower_config(2, 3));
  n.step_at(0);
  n.drain_tx();
  // 13 days later (beyond the 20-bit field's 12.1 days), on a heartbeat tick of node 2.
  const hal::Tick later = 13u * 86400u * 50u + 48u;
  n.step_at(later);
  bool heartbeat = false;
  for (const can::Message& m : n.drain_tx()) {
    if (m.type != can::MessageType::Heartbeat) continue;
    heartbeat = true;
    EXPECT_EQ(m.heartbeat.uptime_s, 1048575u);
  }
  EXPECT_TRUE(heartbeat);
  EXPECT_EQ(n.controller.diagnostics().encode_errors, 0u);
}
