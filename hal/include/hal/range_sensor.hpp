#pragma once
#include <array>
#include <cstddef>

namespace swarm::hal {

// A planar scanning range sensor with a fixed number of beams, 1 degree apart, all round:
// beam i points at bearing kFirstBeamDeg + i degrees from the heading (counter-clockwise
// positive). A beam without a return reads max_range_m.
inline constexpr std::size_t kRangeBeams = 360;
inline constexpr float kFirstBeamDeg = -180.0f;
inline constexpr float kBeamStepDeg = 1.0f;

struct RangeScan {
  std::array<float, kRangeBeams> range_m{};
  float max_range_m = 0.0f;
  bool valid = false;
};

class RangeSensor {
 public:
  virtual void read(RangeScan& scan) = 0;

 protected:
  ~RangeSensor() = default;
};

}  // namespace swarm::hal
