#pragma once
// Sense, the first stage of a step: every sensor of the HAL read once. The fix goes through
// the FixFilter (what the controller flies by); the range scan is read into the step's one
// scan buffer, which the later stages read (detection, the leader's gap passage) and the
// safety filter closes narrow gaps in (safety_filter.hpp).
//
// Memory between steps: the FixFilter (40 bytes); the scan buffer is rewritten every step
// (1448 bytes) and kept only so that it is not on the stack.
#include "firmware/fix_filter.hpp"
#include "hal/hal.hpp"

namespace swarm::fw {

// One step's sensor readings.
struct SensorFrame {
  hal::LocalizationFix fix{};  // filtered
  hal::RangeScan scan{};
};

class Sense {
 public:
  void configure(float fix_sigma_m, float fix_velocity_sigma_mps, float dt_s) {
    filter_.configure(fix_sigma_m, fix_velocity_sigma_mps, dt_s);
  }
  // Reads the localization fix, then the range scan (in this order: a simulated backend may
  // draw their noise from one generator).
  const SensorFrame& read(hal::Localization& localization, hal::RangeSensor& range) {
    frame_.fix = filter_.update(localization.read());
    range.read(frame_.scan);
    return frame_;
  }
  // The scan of this step as the safety filter edits it (narrow gaps closed).
  hal::RangeScan& scan() { return frame_.scan; }
  const SensorFrame& frame() const { return frame_; }

 private:
  FixFilter filter_;
  SensorFrame frame_;
};

}  // namespace swarm::fw
