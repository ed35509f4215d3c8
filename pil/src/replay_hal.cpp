#include "pil/replay_hal.hpp"

#include "hal/sim/tx_order.hpp"

namespace swarm::pil {

void ReplayCanPort::load(const TickInputs& in) {
  in_ = &in;
  next_rx_ = 0;
  counters_ = in.counters;
  tx_count_ = 0;
  tx_refused_ = 0;
}

bool ReplayCanPort::receive(can::WireFrame& frame) {
  if (in_ == nullptr || next_rx_ >= in_->rx_count) return false;
  frame = in_->rx[next_rx_++];
  ++counters_.rx_frames;
  return true;
}

bool ReplayCanPort::send(const can::WireFrame& frame) {
  const std::size_t free = in_ == nullptr ? 0 : in_->tx_free;
  if (tx_count_ >= free || tx_count_ >= tx_.size()) {
    ++counters_.tx_dropped;
    ++tx_refused_;
    return false;
  }
  hal::sim::insert_in_tx_order(tx_, tx_count_, frame);  // as the simulator's port does
  ++tx_count_;
  ++counters_.tx_frames;
  return true;
}

void ReplayCanPort::collect(TickOutputs& out) const {
  out.rx_taken = static_cast<std::uint16_t>(next_rx_);
  out.tx_count = static_cast<std::uint16_t>(tx_count_);
  for (std::size_t i = 0; i < tx_count_; ++i) out.tx[i] = tx_[i];
  out.tx_refused = static_cast<std::uint16_t>(tx_refused_);
}

void ReplayHal::load(const TickInputs& in) {
  clock.set(in.tick);
  localization.set(in.fix);
  range.scan() = in.scan;
  can.load(in);
  commands_before_ = motion.commands();
}

void ReplayHal::collect(TickOutputs& out) const {
  const std::uint32_t n = motion.commands() - commands_before_;
  out.motion_commands = static_cast<std::uint8_t>(n > 255u ? 255u : n);
  out.setpoint = motion.setpoint();
  can.collect(out);
}

}  // namespace swarm::pil
