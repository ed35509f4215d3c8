#pragma once
// The processor-in-the-loop replay loop, the same code on the host (tests) and in the
// Cortex-M image: read a trace header, build the agent's controller (a TickRunner) from the
// AgentConfig it carries, then for every tick record run the recorded inputs through it under
// the platform's step meter, and write the outputs and the meter count to the result stream.
// Freestanding; everything lives in the runner object and the caller's controller storage,
// nothing on the heap.
#include <cstddef>
#include <cstdint>
#include <optional>

#include "firmware/frame_security.hpp"
#include "pil/byte_stream.hpp"
#include "pil/tick_runner.hpp"
#include "pil/trace_format.hpp"

namespace swarm::pil {

// What the runner needs from the machine it runs on: a step meter and what it measures.
class Platform : public StepMeter {
 public:
  virtual std::uint32_t meter_hz() const = 0;
  virtual std::uint32_t stack_used_bytes() const = 0;  // 0: not measured

 protected:
  ~Platform() = default;
};

class PilRunner {
 public:
  PilRunner() = default;
  PilRunner(const PilRunner&) = delete;
  PilRunner& operator=(const PilRunner&) = delete;

  // Replays the whole trace; the result stream always ends with a trailer carrying the status
  // (unless the result itself cannot be written).
  // The controller is built in `storage`. With `key` (the swarm key: the image's key slot)
  // it seals and opens its frames as in a keyed run (the trace must be of one: its frames
  // are then CAN FD); without, it flies classic frames. Only the key's schedule is kept.
  RunStatus run(ByteSource& trace, ByteSink& result, Platform& platform, ControllerStorage& storage,
                const can::AesKey* key = nullptr);

  const ResultTrailer& trailer() const { return trailer_; }
  const TraceHeader& header() const { return header_; }
  const fw::AgentConfig& config() const { return config_; }

 private:
  RunStatus finish(Writer& w, const Platform& platform, RunStatus status);

  std::uint8_t in_buf_[4096]{};
  std::uint8_t out_buf_[1024]{};
  TraceHeader header_{};
  fw::AgentConfig config_{};
  TickInputs inputs_{};
  TickOutputs expected_{};
  TickOutputs actual_{};
  std::optional<fw::FrameSecurity> security_;  // before the runner's controller, which uses it
  std::optional<TickRunner> runner_;
  ResultTrailer trailer_{};
};

}  // namespace swarm::pil
