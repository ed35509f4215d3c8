#pragma once
// Which agent holds which V slot: a swarm-wide fact. It starts as agent ID = slot and changes
// only by a complete SlotAssignment set from the leader (all-or-nothing, per epoch), so every
// node applies the same table and no two agents ever hold one slot.
#include <array>
#include <cstdint>

#include "can_protocol/identifier.hpp"
#include "firmware/capacities.hpp"

namespace swarm::fw {

class SlotTable {
 public:
  // Identity table for n agents.
  void reset(std::uint8_t n) {
    n_ = n > kMaxAgents ? static_cast<std::uint8_t>(kMaxAgents) : n;
    for (std::uint8_t i = 0; i <= kMaxAgents; ++i) {
      slot_of_[i] = i <= n_ ? i : std::uint8_t{0};
      agent_of_[i] = slot_of_[i];
    }
  }
  std::uint8_t slot_of(can::NodeId agent) const {
    return agent <= kMaxAgents ? slot_of_[agent] : 0;
  }
  can::NodeId agent_of(std::uint8_t slot) const { return slot <= kMaxAgents ? agent_of_[slot] : 0; }
  std::uint8_t size() const { return n_; }

  // Replaces the table if `slot_of` (indexed by agent ID 1..n) is a permutation of 1..n with the
  // leader in slot 1; false (table unchanged) otherwise.
  bool assign(const std::array<std::uint8_t, kMaxAgents + 1>& slot_of, std::uint8_t n,
              can::NodeId leader) {
    if (n != n_ || n == 0 || leader < 1 || leader > n || slot_of[leader] != 1) return false;
    std::array<bool, kMaxAgents + 1> used{};
    for (std::uint8_t a = 1; a <= n; ++a) {
      const std::uint8_t s = slot_of[a];
      if (s < 1 || s > n || used[s]) return false;
      used[s] = true;
    }
    for (std::uint8_t a = 1; a <= n; ++a) {
      slot_of_[a] = slot_of[a];
      agent_of_[slot_of[a]] = a;
    }
    return true;
  }

 private:
  std::uint8_t n_ = 0;
  std::array<std::uint8_t, kMaxAgents + 1> slot_of_{};
  std::array<can::NodeId, kMaxAgents + 1> agent_of_{};
};

// Collects one epoch's SlotAssignment frames until the set is complete.
class SlotAssignmentCollector {
 public:
  // Returns true when this frame completes the set of its epoch (then `complete()` holds it).
  bool add(std::uint8_t epoch, can::NodeId agent, std::uint8_t slot, std::uint8_t count) {
    if (count == 0 || count > kMaxAgents || agent < 1 || agent > count) return false;
    if (!collecting_ || epoch != epoch_ || count != count_) {
      collecting_ = true;
      epoch_ = epoch;
      count_ = count;
      seen_.fill(false);
      received_ = 0;
    }
    if (!seen_[agent]) {
      seen_[agent] = true;
      ++received_;
    }
    slots_[agent] = slot;
    if (received_ == count_) {
      collecting_ = false;
      done_epoch_ = epoch_;
      has_done_ = true;
      return true;
    }
    return false;
  }
  const std::array<std::uint8_t, kMaxAgents + 1>& slots() const { return slots_; }
  std::uint8_t count() const { return count_; }
  bool completed(std::uint8_t epoch) const { return has_done_ && done_epoch_ == epoch; }

 private:
  bool collecting_ = false;
  bool has_done_ = false;
  std::uint8_t epoch_ = 0;
  std::uint8_t done_epoch_ = 0;
  std::uint8_t count_ = 0;
  std::uint8_t received_ = 0;
  std::array<bool, kMaxAgents + 1> seen_{};
  std::array<std::uint8_t, kMaxAgents + 1> slots_{};
};

}  // namespace swarm::fw
