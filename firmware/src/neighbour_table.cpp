#include "firmware/neighbour_table.hpp"

#include "firmware/fmath.hpp"

namespace swarm::fw {

bool NeighbourTable::online(can::NodeId id, hal::Tick now, std::uint16_t offline_after) const {
  if (!valid_id(id)) return false;
  const Entry& e = entries_[id];
  return e.has_heartbeat && now - e.heartbeat_tick < offline_after;
}

float NeighbourTable::hold_speed(float vx, float vy) {
  return fm::hypot(vx, vy);
}

std::uint8_t NeighbourTable::online_count(hal::Tick now, std::uint16_t offline_after) const {
  std::uint8_t n = 0;
  for (std::size_t id = 1; id <= kMaxAgents; ++id) {
    if (online(static_cast<can::NodeId>(id), now, offline_after)) ++n;
  }
  return n;
}

bool NeighbourTable::state(can::NodeId id, hal::Tick now, std::uint16_t stale_after, float dt_s,
                           NeighbourState& out) const {
  if (!locate(id, now, stale_after, dt_s, out)) return false;
  describe(id, out);
  return true;
}

}  // namespace swarm::fw
