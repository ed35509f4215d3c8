#pragma once
#include <cstdint>

#include "can_protocol/frame.hpp"

namespace swarm::hal {

struct CanCounters {
  std::uint32_t tx_frames = 0;   // accepted for transmission
  std::uint32_t rx_frames = 0;   // handed to the firmware
  std::uint32_t tx_dropped = 0;  // send() refused: transmit queue full
  std::uint32_t rx_dropped = 0;  // lost before the firmware read them: receive queue full
  std::uint32_t bus_errors = 0;  // error frames, bus-off, driver errors
};

// Non-blocking port of a CAN FD controller: classic and CAN FD frames (can::WireFrame), as a
// CAN FD controller sends and receives both. Without a swarm key the controller sends only
// classic frames; with one, the secured messages go as CAN FD (docs/PROTOCOL.md).
class CanPort {
 public:
  // Queues a frame; false (and tx_dropped counted) when the transmit queue is full.
  virtual bool send(const can::WireFrame& frame) = 0;
  // Takes the oldest received frame; false when none is pending.
  virtual bool receive(can::WireFrame& frame) = 0;
  virtual CanCounters counters() const = 0;

 protected:
  ~CanPort() = default;
};

}  // namespace swarm::hal
