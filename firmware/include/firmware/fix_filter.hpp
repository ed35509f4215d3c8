#pragma once
// The position the controller flies by: the localization fix filtered with its own velocity
// (docs/ALGORITHM.md, "Localization noise"). Per axis a Kalman filter on a position driven by
// the measured velocity: predict x += v dt with v the mean of the last two fixes' velocities
// (variance + (sigma_v dt)^2), then correct with
// the fix (variance sigma_fix^2). Both axes share the variance, so the state is three floats
// and the gain converges to its steady value within a few seconds. With sigma_fix = 0 (an
// ideal fix) the fix passes unchanged, bit for bit. A fix further than kResetSigmas standard
// deviations from the prediction (a relocalisation, a jump) restarts the filter there.
#include <cstdint>

#include "hal/localization.hpp"

namespace swarm::fw {

class FixFilter {
 public:
  static constexpr float kResetSigmas = 8.0f;

  // fix_sigma_m: standard deviation of each coordinate of a fix; velocity_sigma_mps: of each
  // component of the measured velocity; dt_s: the step.
  void configure(float fix_sigma_m, float velocity_sigma_mps, float dt_s);
  // The fix with x and y replaced by the filtered position. An invalid fix passes as it is
  // and restarts the filter on the next valid one.
  hal::LocalizationFix update(const hal::LocalizationFix& fix);

  float variance() const { return p_; }
  std::uint32_t resets() const { return resets_; }

 private:
  float r_ = 0.0f;  // fix variance
  float q_ = 0.0f;  // process variance per step: (sigma_v dt)^2
  float dt_ = 0.0f;
  bool started_ = false;
  float x_ = 0.0f, y_ = 0.0f;
  float vx_ = 0.0f, vy_ = 0.0f;  // the velocity of the last fix
  float p_ = 0.0f;               // variance of x_ (and y_)
  std::uint32_t resets_ = 0;
};

}  // namespace swarm::fw
