#include "pil/tick_runner.hpp"

#include <new>

namespace swarm::pil {

TickRunner::TickRunner(const fw::AgentConfig& config, std::uint32_t tick_period_us,
                       ControllerStorage& storage, fw::FrameSecurity* security)
    : hal_(tick_period_us),
      controller_(new (storage.bytes) fw::AgentController(config, hal_.hal(), security)) {}

TickRunner::~TickRunner() {
  controller_->~AgentController();
}

std::uint32_t TickRunner::step(const TickInputs& in, TickOutputs& out, StepMeter* meter) {
  hal_.load(in);
  if (meter != nullptr) meter->begin_step();
  controller_->step();
  const std::uint32_t counts = meter != nullptr ? meter->end_step() : 0u;
  hal_.collect(out);
  return counts;
}

}  // namespace swarm::pil
