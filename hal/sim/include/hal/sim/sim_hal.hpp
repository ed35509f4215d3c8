#pragma once
// The simulator's HAL backend: plain mailboxes. Before each controller step the host
// writes the plant's state (clock, localization fix, range scan) into them; after the step
// it reads the motion setpoint. Nothing here knows about the world model, so the same
// mailboxes serve a recorded-trace replay.
#include "hal/hal.hpp"
#include "hal/sim/sim_can_port.hpp"

namespace swarm::hal::sim {

class SimClock final : public Clock {
 public:
  explicit SimClock(std::uint32_t tick_period_us) : period_us_(tick_period_us) {}
  Tick now() const override { return tick_; }
  std::uint32_t tick_period_us() const override { return period_us_; }
  void set(Tick t) { tick_ = t; }

 private:
  Tick tick_ = 0;
  std::uint32_t period_us_;
};

class SimLocalization final : public Localization {
 public:
  LocalizationFix read() override { return fix_; }
  void set(const LocalizationFix& fix) { fix_ = fix; }
  const LocalizationFix& fix() const { return fix_; }

 private:
  LocalizationFix fix_{};
};

class SimRangeSensor final : public RangeSensor {
 public:
  void read(RangeScan& scan) override { scan = scan_; }
  RangeScan& scan() { return scan_; }
  const RangeScan& scan() const { return scan_; }

 private:
  RangeScan scan_{};
};

class SimMotion final : public MotionCommand {
 public:
  void command(const MotionSetpoint& sp) override {
    setpoint_ = sp;
    ++commands_;
  }
  const MotionSetpoint& setpoint() const { return setpoint_; }
  std::uint32_t commands() const { return commands_; }

 private:
  MotionSetpoint setpoint_{};
  std::uint32_t commands_ = 0;
};

// One node's complete backend.
struct SimHal {
  explicit SimHal(std::uint32_t tick_period_us) : clock(tick_period_us) {}
  SimHal(const SimHal&) = delete;
  SimHal& operator=(const SimHal&) = delete;

  SimClock clock;
  SimCanPort can;
  SimLocalization localization;
  SimRangeSensor range;
  SimMotion motion;

  Hal hal() { return Hal{clock, can, localization, range, motion}; }
};

}  // namespace swarm::hal::sim
