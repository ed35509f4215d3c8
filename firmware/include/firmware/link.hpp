#pragma once
// Link, the stage that takes the bus in: every frame received this step decoded, checked
// (sender, rolling counter per sender and message type) and put where it belongs: the
// others' broadcast state into the neighbour table, the leader's words (ReshapeCommand,
// SlotAssignment, GapReport from the agent SwarmState names leader) to SwarmState, the only
// writer of what they change. Then membership: who has been heard within the timeout.
//
// Memory between steps: the neighbour table (per agent: latest pose and motion, the ticks
// they came, rolling-counter state per message type) and the membership sets:
// about 62 bytes per agent of kMaxAgents (4036 bytes at 64).
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/diagnostics.hpp"
#include "firmware/frame_security.hpp"
#include "firmware/membership.hpp"
#include "firmware/neighbour_table.hpp"
#include "firmware/shape.hpp"
#include "firmware/swarm_state.hpp"
#include "hal/can_port.hpp"
#include "hal/localization.hpp"

namespace swarm::fw {

// The table as one step sees it: every neighbour's state at this step's tick, unusable once
// older than the configured age. What the stages after the link read of the others.
struct NeighbourView {
  const NeighbourTable& table;
  hal::Tick now;
  std::uint16_t stale_after;
  float dt_s;
  bool state(can::NodeId id, NeighbourState& out) const {
    return table.state(id, now, stale_after, dt_s, out);
  }
  // NeighbourTable::locate and describe at this view's tick: state() in two halves.
  bool locate(can::NodeId id, NeighbourState& out) const {
    return table.locate(id, now, stale_after, dt_s, out);
  }
  void describe(can::NodeId id, NeighbourState& out) const { table.describe(id, out); }
  // An agent whose state is stale now (silent, crashed, or its frames lost) but that was seen
  // within `within` ticks: where it was last seen. The safety filter keeps clear of it there
  // (safety_filter.cpp).
  bool lost(can::NodeId id, std::uint32_t within, Point& where) const {
    NeighbourState s;
    return !table.locate(id, now, stale_after, dt_s, s) &&
           table.last_position(id, now, within, where);
  }
  // An agent heard once whose state is stale now: the point nearest `me` of where it may be
  // (NeighbourTable::held_segment: its last pose, flown on for `hold_s`, braked at
  // `brake_mps2`).
  bool held(can::NodeId id, Point me, float hold_s, float brake_mps2, Point& nearest) const {
    NeighbourState s;
    Point a;
    Point b;
    if (table.locate(id, now, stale_after, dt_s, s) ||
        !table.held_segment(id, hold_s, brake_mps2, a, b)) {
      return false;
    }
    const Point ab{b.x - a.x, b.y - a.y};
    const float len2 = ab.x * ab.x + ab.y * ab.y;
    float t = len2 > 0.0f ? ((me.x - a.x) * ab.x + (me.y - a.y) * ab.y) / len2 : 0.0f;
    t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
    nearest = {a.x + t * ab.x, a.y + t * ab.y};
    return true;
  }
};

// CShape: this agent's own fix and the state of every neighbour known now.
Shape current_shape(const hal::LocalizationFix& fix, const NeighbourView& others, can::NodeId self,
                    std::uint8_t agent_count);

class Link {
 public:
  // security: the swarm key's frame security, shared with the broadcast (nullptr: no key,
  // classic frames only).
  Link(std::uint8_t agent_count, FrameSecurity* security) : security_(security) {
    members_.reset(agent_count);
  }

  // Reads the port until it is empty or kMaxRxFramesPerStep frames were taken. With a key,
  // every frame is opened (FrameSecurity::open) before it is decoded; one that does not open
  // is counted and changes nothing.
  void receive(hal::CanPort& can, hal::Tick now, const AgentConfig& cfg, SwarmState& swarm,
               Diagnostics& diag);
  // Once per step, after receive().
  void update_membership(can::NodeId self, hal::Tick now, hal::Tick boot,
                         std::uint16_t offline_after) {
    members_.update(table_, self, now, boot, offline_after);
  }
  // The leader's Turn-Back starts: the members now are the agents it places and waits for.
  void freeze_registered() { members_.freeze_registered(); }

  NeighbourView view(hal::Tick now, std::uint16_t stale_after, float dt_s) const {
    return NeighbourView{table_, now, stale_after, dt_s};
  }
  const NeighbourTable& neighbours() const { return table_; }
  const Membership& membership() const { return members_; }

 private:
  void dispatch(const can::Message& m, hal::Tick now, const AgentConfig& cfg, SwarmState& swarm,
                Diagnostics& diag);

  // The 8-byte block to decode, or false (counted) for a frame that must not be used.
  bool open(const can::WireFrame& in, hal::Tick now, can::Frame& out, Diagnostics& diag);

  FrameSecurity* security_;
  NeighbourTable table_;
  Membership members_;  // who is in the swarm, and in this episode (membership.hpp)
};

}  // namespace swarm::fw
