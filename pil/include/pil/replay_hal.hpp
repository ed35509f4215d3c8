#pragma once
// The replay backend: a HAL whose inputs come from one tick record (tick_record.hpp) and
// whose outputs are collected into the record's output block. Clock, localization, range
// sensor and motion are the simulator's mailboxes (hal/sim); the CAN port hands out the
// record's waiting frames, oldest first, refuses sends beyond the record's free mailboxes,
// and keeps what was sent in the order the simulator's port presents it (identifier order,
// first come first among equal identifiers), so both sides produce the same output block.
#include <cstdint>

#include "hal/hal.hpp"
#include "hal/sim/sim_hal.hpp"
#include "pil/tick_record.hpp"

namespace swarm::pil {

class ReplayCanPort final : public hal::CanPort {
 public:
  bool send(const can::WireFrame& frame) override;
  bool receive(can::WireFrame& frame) override;
  hal::CanCounters counters() const override { return counters_; }

  // Before a step: the frames to hand out, the counters and the free mailboxes of the tick.
  // `in` must outlive the step.
  void load(const TickInputs& in);
  // After a step: the frames taken and the sends of the step into out.rx_taken, tx,
  // tx_count and tx_refused.
  void collect(TickOutputs& out) const;

 private:
  const TickInputs* in_ = nullptr;
  std::size_t next_rx_ = 0;
  hal::CanCounters counters_{};
  std::array<can::WireFrame, kMaxTxFramesPerTick> tx_{};
  std::size_t tx_count_ = 0;
  std::size_t tx_refused_ = 0;
};

struct ReplayHal {
  explicit ReplayHal(std::uint32_t tick_period_us) : clock(tick_period_us) {}
  ReplayHal(const ReplayHal&) = delete;
  ReplayHal& operator=(const ReplayHal&) = delete;

  hal::sim::SimClock clock;
  ReplayCanPort can;
  hal::sim::SimLocalization localization;
  hal::sim::SimRangeSensor range;
  hal::sim::SimMotion motion;

  swarm::hal::Hal hal() { return swarm::hal::Hal{clock, can, localization, range, motion}; }

  void load(const TickInputs& in);
  void collect(TickOutputs& out) const;

 private:
  std::uint32_t commands_before_ = 0;
};

}  // namespace swarm::pil
