#include "pil/sim_hal_record.hpp"

namespace swarm::pil {

static_assert(kMaxRxFramesPerTick >= hal::sim::kRxQueueCapacity,
              "a record must hold every frame the simulator's port can queue");
static_assert(kMaxTxFramesPerTick >= hal::sim::kTxQueueCapacity,
              "a record must hold every frame the simulator's port can accept in a step");

void inputs_from(const hal::sim::SimHal& node, TickInputs& in) {
  in.tick = node.clock.now();
  in.fix = node.localization.fix();
  in.scan = node.range.scan();
  in.counters = node.can.counters();
  in.tx_free = static_cast<std::uint8_t>(hal::sim::kTxQueueCapacity - node.can.tx_depth());
  const std::size_t waiting = node.can.rx_depth();
  for (std::size_t k = 0; k < waiting; ++k) in.rx[k] = node.can.rx_frame(k);
  in.rx_count = static_cast<std::uint16_t>(waiting);
}

bool apply_outputs(const TickOutputs& out, hal::sim::SimHal& node) {
  can::WireFrame f;
  for (std::uint16_t k = 0; k < out.rx_taken; ++k) {
    if (!node.can.receive(f)) return false;
  }
  for (std::uint16_t k = 0; k < out.tx_count && k < out.tx.size(); ++k) {
    if (!node.can.send(out.tx[k])) return false;
  }
  // The node's port refused these sends because its mailboxes were full; so is the
  // simulator's now, and it counts the refusals the same way (the frame's content is not
  // recorded and does not matter).
  for (std::uint16_t k = 0; k < out.tx_refused; ++k) {
    if (node.can.send(can::Frame{})) return false;
  }
  for (std::uint8_t k = 0; k < out.motion_commands; ++k) node.motion.command(out.setpoint);
  return true;
}

}  // namespace swarm::pil
