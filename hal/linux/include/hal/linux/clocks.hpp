#pragma once
// Clocks of the Linux backend. The firmware's only time is hal::Clock, in ticks of its step.
//
//   LinuxMonotonicClock  free-running: ticks of CLOCK_MONOTONIC since the clock was made
//   SyncClock            lockstep: the tick of the last accepted SYNC frame of the master
//                        (can_protocol's MessageType::Sync, sender 0); nothing else moves it
#include <cstdint>

#include "can_protocol/frame.hpp"
#include "can_protocol/messages.hpp"
#include "can_protocol/sequence.hpp"
#include "hal/clock.hpp"

namespace swarm::hal::socketcan {

class LinuxMonotonicClock final : public Clock {
 public:
  // Tick 0 is now; tick_period_us must be positive.
  explicit LinuxMonotonicClock(std::uint32_t tick_period_us);
  Tick now() const override;
  std::uint32_t tick_period_us() const override { return period_us_; }
  // Microseconds since construction (for timeouts of the executables).
  std::uint64_t elapsed_us() const;

 private:
  std::uint64_t start_ns_;
  std::uint32_t period_us_;
};

// Why a SYNC frame was or was not taken.
enum class SyncVerdict : std::uint8_t {
  Accepted,     // the clock now reads its tick
  NotSync,      // decodes, but is another message: not for the clock
  Malformed,    // identifier, DLC, CRC or range check failed (can::decode)
  WrongSender,  // a SYNC claiming a sender other than the master (node 0)
  WrongStep,    // StepMs differs from this node's step
  Repeated,     // rolling counter unchanged: a repeat of the last SYNC
  Unexpected,   // tick not the next one (lockstep: exactly last + 1, or the first)
};
inline constexpr std::uint8_t kSyncVerdictCount = 7;
const char* to_string(SyncVerdict v);

class SyncClock final : public Clock {
 public:
  explicit SyncClock(std::uint8_t step_ms) : step_ms_(step_ms) {}
  Tick now() const override { return tick_; }
  std::uint32_t tick_period_us() const override { return step_ms_ * 1000u; }

  // Checks a frame received from the bus; on Accepted the clock reads its tick. The first
  // SYNC may carry any tick; after it each must be the next tick (lockstep never skips).
  SyncVerdict on_frame(const can::Frame& frame);
  bool started() const { return started_; }
  std::uint32_t count(SyncVerdict v) const { return counts_[static_cast<std::uint8_t>(v)]; }

 private:
  std::uint8_t step_ms_;
  Tick tick_ = 0;
  bool started_ = false;
  can::SequenceCheck sequence_{};
  std::uint32_t counts_[kSyncVerdictCount] = {};
};

}  // namespace swarm::hal::socketcan
