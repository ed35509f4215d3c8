#pragma once
// Who is in the swarm, from its traffic, in ticks: an agent is a member while some frame of it
// (heartbeat, state, ...) was accepted within offline_after_ticks (AgentConfig; 3 s by
// default, 30 state periods: frame loss alone does not put a node out), and, before anyone
// could have been heard, for offline_after_ticks from boot. A node that is not a member is out
// of the queue tables (its follower follows the agent ahead of it: the predecessor rule), out
// of Turn-Back's registration (it keeps one of the V's outermost slots, left empty) and out of
// every check that ends a phase, so it cannot hold one.
//
// Rejoining: a node heard again is a member again at once: back in the queue tables and in
// the next registration. Turn-Back's end is checked over the agents registered (the members
// when the registration started, less any that go silent since): a node back during Turn-Back
// keeps the slot it was given and is counted again from the next episode.
//
// The leader is a member like any other, only while heard: its loss is what starts a leader
// election (SwarmState::elect, docs/ALGORITHM.md "Leader loss"). This agent is always one.
#include <array>
#include <cstdint>

#include "firmware/capacities.hpp"
#include "firmware/neighbour_table.hpp"
#include "firmware/shape.hpp"
#include "hal/clock.hpp"

namespace swarm::fw {

class Membership {
 public:
  // Every agent 1..n a member (at most kMaxAgents: the table's capacity).
  void reset(std::uint8_t n) {
    n_ = n > kMaxAgents ? static_cast<std::uint8_t>(kMaxAgents) : n;
    live_.fill(false);
    for (std::uint8_t id = 1; id <= n_; ++id) live_[id] = true;
    registered_ = live_;
    live_count_ = n_;
    settled_ = false;
  }

  // Once per step, after receiving. The frame ticks in `table` never go back (the link
  // stamps each frame with its step's tick), so while every agent is a member nothing can
  // change until the one heard longest ago reaches the timeout: the scan over every ID (the
  // same result every step until then) is skipped, and runs again when it does, when somebody
  // is out (who may be heard again at any step) or in the timeout from boot's last step.
  void update(const NeighbourTable& table, can::NodeId self, hal::Tick now, hal::Tick boot,
              std::uint16_t offline_after) {
    const bool grace = now - boot < offline_after;
    if (live_count_ == n_ &&
        (grace || (settled_ && self == settled_self_ && now - oldest_ < offline_after))) {
      return;
    }
    std::uint8_t count = 0;
    hal::Tick oldest = now;
    for (std::uint8_t id = 1; id <= n_; ++id) {
      bool live = id == self || grace;
      if (!live) {
        hal::Tick at = 0;
        live = table.heard(id, now, offline_after, at);
        if (live && now - at > now - oldest) oldest = at;
      }
      if (live_[id] && !live) ++left_;
      live_[id] = live;
      registered_[id] = registered_[id] && live;
      count = static_cast<std::uint8_t>(count + live);
    }
    live_count_ = count;
    settled_ = !grace && count == n_;
    settled_self_ = self;
    oldest_ = oldest;
  }

  // Turn-Back's registration starts: the members now are the agents it places and waits for.
  void freeze_registered() { registered_ = live_; }

  bool member(can::NodeId id) const { return id <= kMaxAgents && live_[id]; }
  const AgentSet& members() const { return live_; }
  // The agents the current Turn-Back placed and still hears.
  const AgentSet& registered() const { return registered_; }
  std::uint8_t count() const { return live_count_; }
  // Times a member went silent past its timeout.
  std::uint32_t left() const { return left_; }

 private:
  std::uint8_t n_ = 0;
  AgentSet live_{};
  AgentSet registered_{};
  std::uint32_t left_ = 0;
  std::uint8_t live_count_ = 0;  // members among 1..n_
  // The last scan found every agent heard (not by the timeout from boot): oldest_ is the
  // frame tick of the one heard longest ago then, for self settled_self_.
  bool settled_ = false;
  can::NodeId settled_self_ = 0;
  hal::Tick oldest_ = 0;
};

}  // namespace swarm::fw
