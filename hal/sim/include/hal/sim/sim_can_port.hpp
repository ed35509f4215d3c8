#pragma once
// CAN port of the lockstep simulator: fixed-capacity queues that the simulated bus
// (sim_host/can_bus) drains and fills between controller steps. Allocation-free, since
// send() and receive() run inside firmware steps.
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can_port.hpp"

namespace swarm::hal::sim {

inline constexpr std::size_t kTxQueueCapacity = 32;
inline constexpr std::size_t kRxQueueCapacity = 256;

class SimCanPort final : public CanPort {
 public:
  // --- firmware side -----------------------------------------------------------------------
  // The transmit queue is kept in identifier order (lowest first, FIFO among equal IDs), as a
  // controller with prioritised mailboxes would present frames to arbitration.
  bool send(const can::WireFrame& frame) override;
  bool receive(can::WireFrame& frame) override;
  CanCounters counters() const override { return counters_; }

  // --- bus side ------------------------------------------------------------------------------
  bool tx_pending() const { return tx_count_ > 0; }
  const can::WireFrame& tx_head() const { return tx_[0]; }
  void pop_tx_head();
  // Delivers a frame received from the bus; false (and rx_dropped counted) when full.
  bool deliver(const can::WireFrame& frame);
  std::size_t tx_depth() const { return tx_count_; }
  std::size_t rx_depth() const { return rx_count_; }
  // Read-only peeks for recorders (processor-in-the-loop traces): the k-th frame of the
  // transmit queue in arbitration order, and the k-th oldest frame waiting to be received.
  const can::WireFrame& tx_frame(std::size_t k) const { return tx_[k]; }
  const can::WireFrame& rx_frame(std::size_t k) const {
    return rx_[(rx_head_ + k) % kRxQueueCapacity];
  }
  void count_bus_error() { ++counters_.bus_errors; }

 private:
  std::array<can::WireFrame, kTxQueueCapacity> tx_{};
  std::size_t tx_count_ = 0;
  std::array<can::WireFrame, kRxQueueCapacity> rx_{};
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  CanCounters counters_{};
};

}  // namespace swarm::hal::sim
