#pragma once
// One AgentController fed by tick records (tick_record.hpp): for each record, the inputs go
// into a ReplayHal, the controller runs one step(), and what it did through the HAL becomes
// the record's outputs. The one runner behind both users of the record: the
// processor-in-the-loop replay (PilRunner, on the host and in the Cortex-M image) and a
// hosted node (sim_host/hosted_node.hpp), so a record means the same in both. Freestanding;
// nothing on the heap.
#include <cstddef>
#include <cstdint>

#include "firmware/agent_controller.hpp"
#include "pil/replay_hal.hpp"
#include "pil/tick_record.hpp"

namespace swarm::pil {

// Measures the controller's step (the image's SysTick meter; nothing on the host).
class StepMeter {
 public:
  virtual void begin_step() = 0;
  virtual std::uint32_t end_step() = 0;  // meter counts since begin_step()

 protected:
  ~StepMeter() = default;
};

// Room for the one controller a runner builds; the caller decides where it lives (a static
// object of its own on the target, so that the image's size report states the controller's
// size).
struct ControllerStorage {
  alignas(fw::AgentController) std::byte bytes[sizeof(fw::AgentController)];
};

class TickRunner {
 public:
  // Builds the controller in `storage`, which must outlive the runner; `security` (the swarm
  // key's schedule, owned by the caller and outliving the runner) seals and opens its frames,
  // nullptr flies classic frames.
  TickRunner(const fw::AgentConfig& config, std::uint32_t tick_period_us,
             ControllerStorage& storage, fw::FrameSecurity* security = nullptr);
  ~TickRunner();
  TickRunner(const TickRunner&) = delete;
  TickRunner& operator=(const TickRunner&) = delete;

  // Runs the tick of `in` (whose frames must outlive the call) and writes its outputs;
  // returns the meter's counts for the step alone (0 without a meter).
  std::uint32_t step(const TickInputs& in, TickOutputs& out, StepMeter* meter = nullptr);

  const fw::AgentController& controller() const { return *controller_; }
  // The port's counters after the last step (the record's, plus what the step did).
  hal::CanCounters port_counters() const { return hal_.can.counters(); }

 private:
  ReplayHal hal_;
  fw::AgentController* controller_;
};

}  // namespace swarm::pil
