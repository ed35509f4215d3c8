#pragma once
// The transmit order of a CAN controller with prioritised mailboxes: frames in identifier
// order, lowest first, first-in first-out among equal identifiers. Shared by the simulator's
// port and the replay port, so the two present frames to the bus identically.
#include <cstddef>

#include "can_protocol/frame.hpp"

namespace swarm::hal::sim {

// Inserts `frame` into frames[0..count) after every frame with an identifier <= its own.
// The caller has checked that frames has room for count + 1 entries.
template <typename Frames, typename Frame>
void insert_in_tx_order(Frames& frames, std::size_t count, const Frame& frame) {
  std::size_t pos = count;
  while (pos > 0 && frames[pos - 1].id > frame.id) {
    frames[pos] = frames[pos - 1];
    --pos;
  }
  frames[pos] = frame;
}

}  // namespace swarm::hal::sim
