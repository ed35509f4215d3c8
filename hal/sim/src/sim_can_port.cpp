#include "hal/sim/sim_can_port.hpp"

#include "hal/sim/tx_order.hpp"

namespace swarm::hal::sim {

bool SimCanPort::send(const can::WireFrame& frame) {
  if (tx_count_ == kTxQueueCapacity) {
    ++counters_.tx_dropped;
    return false;
  }
  insert_in_tx_order(tx_, tx_count_, frame);
  ++tx_count_;
  ++counters_.tx_frames;
  return true;
}

void SimCanPort::pop_tx_head() {
  if (tx_count_ == 0) return;
  for (std::size_t i = 1; i < tx_count_; ++i) tx_[i - 1] = tx_[i];
  --tx_count_;
}

bool SimCanPort::receive(can::WireFrame& frame) {
  if (rx_count_ == 0) return false;
  frame = rx_[rx_head_];
  rx_head_ = (rx_head_ + 1) % kRxQueueCapacity;
  --rx_count_;
  ++counters_.rx_frames;
  return true;
}

bool SimCanPort::deliver(const can::WireFrame& frame) {
  if (rx_count_ == kRxQueueCapacity) {
    ++counters_.rx_dropped;
    return false;
  }
  rx_[(rx_head_ + rx_count_) % kRxQueueCapacity] = frame;
  ++rx_count_;
  return true;
}

}  // namespace swarm::hal::sim
