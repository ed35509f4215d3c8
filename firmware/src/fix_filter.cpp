#include "firmware/fix_filter.hpp"

namespace swarm::fw {

void FixFilter::configure(float fix_sigma_m, float velocity_sigma_mps, float dt_s) {
  r_ = fix_sigma_m * fix_sigma_m;
  const float s = velocity_sigma_mps * dt_s;
  q_ = s * s;
  dt_ = dt_s;
  started_ = false;
}

hal::LocalizationFix FixFilter::update(const hal::LocalizationFix& fix) {
  if (!fix.valid) {
    started_ = false;
    return fix;
  }
  if (!(r_ > 0.0f)) return fix;  // an ideal fix needs no filter
  hal::LocalizationFix out = fix;
  if (started_) {
    // Predict with the mean of the velocities measured at the two fixes.
    x_ += 0.5f * (vx_ + fix.vx_mps) * dt_;
    y_ += 0.5f * (vy_ + fix.vy_mps) * dt_;
    p_ += q_;
    const float ex = fix.x_m - x_, ey = fix.y_m - y_;
    const float gate = kResetSigmas * kResetSigmas * (p_ + r_);
    if (ex * ex + ey * ey > gate) {
      started_ = false;
      ++resets_;
    } else {
      const float k = p_ / (p_ + r_);
      x_ += k * ex;
      y_ += k * ey;
      p_ = (1.0f - k) * p_;
    }
  }
  if (!started_) {
    x_ = fix.x_m;
    y_ = fix.y_m;
    p_ = r_;
    started_ = true;
  }
  vx_ = fix.vx_mps;
  vy_ = fix.vy_mps;
  out.x_m = x_;
  out.y_m = y_;
  return out;
}

}  // namespace swarm::fw
