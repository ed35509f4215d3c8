#pragma once
// What this agent knows of the others, from their broadcasts: latest pose and motion with
// the tick they arrived, heartbeat liveness, and the rolling-counter state per message.
// Indexed by node ID; capacity kMaxAgents, IDs beyond it are rejected by the caller.
#include <array>
#include <cstdint>

#include "can_protocol/messages.hpp"
#include "can_protocol/sequence.hpp"
#include "firmware/agent_bits.hpp"
#include "firmware/agent_config.hpp"
#include "firmware/capacities.hpp"
#include "firmware/fmath.hpp"
#include "hal/clock.hpp"

namespace swarm::fw {

struct NeighbourState {
  Point position;  // extrapolated to the asking tick
  Point velocity;
  float age_s = 0.0f;  // how old the pose is (what the neighbour may have changed since)
  float heading_rad = 0.0f;
  can::Mode mode = can::Mode::Standby;
  can::NodeId leader = 0;
  std::uint8_t slot = 0;
};

class NeighbourTable {
 public:
  // Sequence slots per message type that neighbours send.
  enum Stream : std::uint8_t {
    kPose,
    kMotion,
    kHeartbeat,
    kReshape,
    kObstacle,
    kGap,
    kSlot,
    kStreamCount
  };

  // Counter check for a frame from `id` on `stream`; false for a stale repeat. This and the
  // writers below run for every frame heard: defined here, so the link inlines them.
  bool accept_sequence(can::NodeId id, Stream stream, std::uint8_t counter, std::uint32_t& lost,
                       std::uint32_t& resyncs) {
    if (!valid_id(id) || stream >= kStreamCount) return false;
    std::uint8_t missed = 0;
    switch (entries_[id].sequence[stream].check(counter, missed)) {
      case can::Sequence::Repeated:
        return false;
      case can::Sequence::Lost:
        lost += missed;
        return true;
      case can::Sequence::Resync:
        ++resyncs;
        return true;
      case can::Sequence::First:
      case can::Sequence::Fresh:
        return true;
    }
    return true;
  }

  void on_pose(can::NodeId id, const can::AgentPose& m, hal::Tick now) {
    if (!valid_id(id)) return;
    entries_[id].pose = m;
    entries_[id].pose_tick = now;
    entries_[id].has_pose = true;
  }
  void on_motion(can::NodeId id, const can::AgentMotion& m, hal::Tick now) {
    if (!valid_id(id)) return;
    entries_[id].motion = m;
    entries_[id].motion_tick = now;
    entries_[id].has_motion = true;
    claimants_.set(id, m.role == can::Role::Leader);
  }
  void on_heartbeat(can::NodeId id, const can::Heartbeat& m, hal::Tick now) {
    if (!valid_id(id)) return;
    entries_[id].heartbeat_tick = now;
    entries_[id].named_leader = m.leader;
    entries_[id].has_heartbeat = true;
  }
  // Any accepted frame of `id` (membership: a node is in the swarm while it is heard).
  void on_frame(can::NodeId id, hal::Tick now) {
    if (!valid_id(id)) return;
    entries_[id].frame_tick = now;
    entries_[id].has_frame = true;
    any_frame_tick_ = now;
    has_any_frame_ = true;
  }

  // Heartbeat seen within offline_after ticks.
  bool online(can::NodeId id, hal::Tick now, std::uint16_t offline_after) const;
  // State (pose and motion) no older than stale_after ticks, extrapolated to `now`
  // with the tick length dt_s. False if unknown or stale.
  bool state(can::NodeId id, hal::Tick now, std::uint16_t stale_after, float dt_s,
             NeighbourState& out) const;
  // The two halves of state(), for callers that need only where a neighbour is (CShape) or
  // first cull by distance (the safety filter: most of 64 are beyond its reach): locate()
  // fills position and age_s and says whether state() would succeed; describe() then fills
  // the rest (velocity, heading, mode, leader, slot) for an `id` that locate() found. The
  // same numbers as state(), which is the two in a row.
  bool locate(can::NodeId id, hal::Tick now, std::uint16_t stale_after, float dt_s,
              NeighbourState& out) const {
    if (!valid_id(id)) return false;
    const Entry& e = entries_[id];
    if (!e.has_pose || !e.has_motion) return false;
    if (now - e.pose_tick > stale_after || now - e.motion_tick > stale_after) return false;
    // A frame received at tick k left its sender at tick k-1 at the latest: age counts from
    // there.
    const float age_s = static_cast<float>(now - e.pose_tick + 1u) * dt_s;
    out.age_s = age_s;
    out.position = {e.pose.x_m + e.motion.vx_mps * age_s, e.pose.y_m + e.motion.vy_mps * age_s};
    return true;
  }
  void describe(can::NodeId id, NeighbourState& out) const {
    const Entry& e = entries_[id];
    out.velocity = {e.motion.vx_mps, e.motion.vy_mps};
    out.heading_rad = e.pose.heading_deg * fm::kRadPerDeg;
    out.mode = e.motion.mode;
    out.leader = e.motion.leader;
    out.slot = e.motion.slot;
  }
  std::uint8_t online_count(hal::Tick now, std::uint16_t offline_after) const;
  // Some frame of `id` accepted within `timeout` ticks (membership asks it of every ID each
  // step: defined here to be inlined).
  bool heard(can::NodeId id, hal::Tick now, std::uint16_t timeout) const {
    if (!valid_id(id)) return false;
    const Entry& e = entries_[id];
    return e.has_frame && now - e.frame_tick < timeout;
  }
  // The same, and the tick of that frame in `at` when true.
  bool heard(can::NodeId id, hal::Tick now, std::uint16_t timeout, hal::Tick& at) const {
    if (!heard(id, now, timeout)) return false;
    at = entries_[id].frame_tick;
    return true;
  }
  // Any sender heard within `timeout` ticks (the link stage's bus-silent check): O(1), from
  // the latest on_frame of anyone.
  bool heard_any(hal::Tick now, std::uint16_t timeout) const {
    return has_any_frame_ && now - any_frame_tick_ < timeout;
  }
  // Where `id` was last heard to be (its last AgentPose) if that was within `within` ticks;
  // false if never heard or longer ago.
  bool last_position(can::NodeId id, hal::Tick now, std::uint32_t within, Point& out) const {
    if (!valid_id(id) || !entries_[id].has_pose || now - entries_[id].pose_tick > within) {
      return false;
    }
    out = {entries_[id].pose.x_m, entries_[id].pose.y_m};
    return true;
  }
  // Where `id` may be, held since it fell silent (it was heard once): on the segment from
  // its last AgentPose along its last AgentMotion velocity v, flown for `hold_s` (the
  // autopilot's link-loss hold) and then braked at `brake_mps2` to a stop, v |v| / (2 a)
  // further: where a vehicle whose controller stopped comes to a hover. False if never heard.
  bool held_segment(can::NodeId id, float hold_s, float brake_mps2, Point& from, Point& to) const {
    if (!valid_id(id) || !entries_[id].has_pose) return false;
    const Entry& e = entries_[id];
    from = {e.pose.x_m, e.pose.y_m};
    to = from;
    if (!e.has_motion || brake_mps2 <= 0.0f) return true;
    const float vx = e.motion.vx_mps;
    const float vy = e.motion.vy_mps;
    const float speed = vx * vx + vy * vy > 0.0f ? hold_speed(vx, vy) : 0.0f;
    const float k = hold_s + 0.5f * speed / brake_mps2;
    to = {from.x + vx * k, from.y + vy * k};
    return true;
  }
  // The last AgentMotion of `id` said it leads (its claim; leader election reads it).
  bool claims_lead(can::NodeId id) const {
    return valid_id(id) && entries_[id].has_motion && entries_[id].motion.role == can::Role::Leader;
  }
  // Every `id` that claims_lead(), as bits (the election walks them alone).
  const AgentBits& claimants() const { return claimants_; }
  // The last Heartbeat of `id`, heard within `within` ticks, named `leader` the swarm's leader
  // (evidence that `id` hears `leader`: leader election's rule 3 reads it).
  bool names_leader(can::NodeId id, can::NodeId leader, hal::Tick now, std::uint32_t within) const {
    if (!valid_id(id) || !entries_[id].has_heartbeat) return false;
    const Entry& e = entries_[id];
    return e.named_leader == leader && now - e.heartbeat_tick <= within;
  }

 private:
  struct Entry {
    can::AgentPose pose{};
    can::AgentMotion motion{};
    hal::Tick pose_tick = 0;
    hal::Tick motion_tick = 0;
    hal::Tick heartbeat_tick = 0;
    can::NodeId named_leader = 0;  // its last Heartbeat's Leader
    hal::Tick frame_tick = 0;
    bool has_pose = false;
    bool has_motion = false;
    bool has_heartbeat = false;
    bool has_frame = false;
    std::array<can::SequenceCheck, kStreamCount> sequence{};
  };
  static constexpr bool valid_id(can::NodeId id) { return id >= 1 && id <= kMaxAgents; }
  static float hold_speed(float vx, float vy);

  std::array<Entry, kMaxAgents + 1> entries_{};  // index = node ID; 0 unused
  AgentBits claimants_;                          // claims_lead() of every ID
  hal::Tick any_frame_tick_ = 0;                 // the latest on_frame of any sender
  bool has_any_frame_ = false;
};

}  // namespace swarm::fw
