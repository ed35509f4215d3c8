#pragma once
// A set of agent IDs (1..kMaxAgents) as bits, walked in ascending ID order by its set bits
// alone: for the sets that are nearly empty while every step asks them (the agents claiming
// the lead, read by the leader election), where AgentSet's walk visits every ID.
#include <array>
#include <cstddef>
#include <cstdint>

#include "can_protocol/identifier.hpp"
#include "firmware/capacities.hpp"

namespace swarm::fw {

class AgentBits {
 public:
  void set(can::NodeId id, bool on) {
    if (id > kMaxAgents) return;
    const std::uint32_t bit = std::uint32_t{1} << (id % 32u);
    words_[id / 32u] = on ? (words_[id / 32u] | bit) : (words_[id / 32u] & ~bit);
  }
  bool test(can::NodeId id) const {
    return id <= kMaxAgents && ((words_[id / 32u] >> (id % 32u)) & 1u) != 0;
  }
  // The lowest ID in the set above `id` (first(): above 0), or 0 when there is none.
  can::NodeId after(can::NodeId id) const {
    std::size_t w = (id + 1u) / 32u;
    if (w >= kWords) return 0;
    std::uint32_t bits = words_[w] & (~std::uint32_t{0} << ((id + 1u) % 32u));
    while (bits == 0) {
      if (++w == kWords) return 0;
      bits = words_[w];
    }
    return static_cast<can::NodeId>(w * 32u + static_cast<unsigned>(__builtin_ctz(bits)));
  }
  can::NodeId first() const { return after(0); }

 private:
  static constexpr std::size_t kWords = (kMaxAgents + 1u + 31u) / 32u;  // bit = ID (0 unused)
  std::array<std::uint32_t, kWords> words_{};
};

}  // namespace swarm::fw
