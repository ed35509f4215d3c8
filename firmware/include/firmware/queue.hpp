#pragma once
// The queue the two legs merge into, and each agent's temporary leader in it, by the
// paper's protocol (odd IDs form the right leg, even IDs the left; 1 is the leader):
//
//   left leg into right leg (ObsAng <= 0): every agent follows ID - 1     queue 1,2,3,4,5,...
//   right leg into left leg (ObsAng > 0):  odd ID follows ID - 3,
//                                          even ID follows ID + 1          queue 1,3,2,5,4,7,6,...
//
// Where the rule names an agent that does not exist, the agent follows its predecessor in
// that same queue order instead: ID 3 (rule: 0) follows the leader 1, and the highest even
// ID N of an even-sized swarm (rule: N + 1) follows N - 2, the agent ahead of it once N + 1
// is missing from 1,3,2,...,N-1,N-2,N. So every agent has exactly one temporary leader ahead of
// it and the queue is one line.
#include <array>
#include <cstdint>

#include "can_protocol/message_set.hpp"
#include "firmware/capacities.hpp"

namespace swarm::fw {

// Queue order (IDs, leader first) for n agents; returns the number written (= n).
inline std::uint8_t queue_order(can::Merge merge, std::uint8_t n,
                                std::array<can::NodeId, kMaxAgents>& order) {
  if (n > kMaxAgents) n = static_cast<std::uint8_t>(kMaxAgents);
  std::uint8_t k = 0;
  if (n == 0) return 0;
  order[k++] = 1;
  if (merge != can::Merge::RightIntoLeft) {
    for (std::uint8_t id = 2; id <= n; ++id) order[k++] = id;
    return k;
  }
  // Pairs (3,2), (5,4), (7,6), ...: the odd agent of each rank goes first.
  for (std::uint8_t rank = 1; k < n; ++rank) {
    const auto odd = static_cast<std::uint8_t>(2 * rank + 1);
    const auto even = static_cast<std::uint8_t>(2 * rank);
    if (odd <= n) order[k++] = odd;
    if (even <= n) order[k++] = even;
  }
  return k;
}

// The temporary leader of `id` (0 for the leader itself, or an ID outside 1..n).
inline can::NodeId temporary_leader(can::NodeId id, can::Merge merge, std::uint8_t n) {
  std::array<can::NodeId, kMaxAgents> order{};
  const std::uint8_t k = queue_order(merge, n, order);
  for (std::uint8_t i = 1; i < k; ++i) {
    if (order[i] == id) return order[i - 1];
  }
  return 0;
}

// The temporary leader of `id` when some agents are out (present(id) false: silent past their
// timeout, firmware/membership.hpp): past each that is out to the one ahead of it, the same
// predecessor rule, back to the leader at most.
template <typename Present>
inline can::NodeId temporary_leader(can::NodeId id, can::Merge merge, std::uint8_t n,
                                    const Present& present) {
  can::NodeId tl = temporary_leader(id, merge, n);
  for (std::uint8_t k = 0; k < n && tl > 1 && !present(tl); ++k) {
    tl = temporary_leader(tl, merge, n);
  }
  return tl;
}

// Position in the queue (0 = leader), or -1 if `id` is not in it.
inline int queue_position(can::NodeId id, can::Merge merge, std::uint8_t n) {
  std::array<can::NodeId, kMaxAgents> order{};
  const std::uint8_t k = queue_order(merge, n, order);
  for (std::uint8_t i = 0; i < k; ++i) {
    if (order[i] == id) return i;
  }
  return -1;
}

}  // namespace swarm::fw
