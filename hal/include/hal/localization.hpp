#pragma once

namespace swarm::hal {

// Own state from on-board localization, world frame (x east, y north, metres),
// heading counter-clockwise from +x in radians.
struct LocalizationFix {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float vx_mps = 0.0f;
  float vy_mps = 0.0f;
  float heading_rad = 0.0f;
  bool valid = false;
};

class Localization {
 public:
  virtual LocalizationFix read() = 0;

 protected:
  ~Localization() = default;
};

}  // namespace swarm::hal
