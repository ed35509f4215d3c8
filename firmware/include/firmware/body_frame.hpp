#pragma once
// The one body-to-world rotation of the firmware. Body frame: x forward, y to the left, metres;
// world frame: the heading counter-clockwise from +x. Built once per heading (one sine and one
// cosine), applied to as many vectors as needed.
#include "firmware/agent_config.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"

namespace swarm::fw {

class BodyToWorld {
 public:
  explicit BodyToWorld(float heading_rad) : c_(fm::cos(heading_rad)), s_(fm::sin(heading_rad)) {}

  // A body-frame vector in world axes.
  Point operator()(float forward_m, float left_m) const {
    return {c_ * forward_m - s_ * left_m, s_ * forward_m + c_ * left_m};
  }
  Point operator()(Offset o) const { return (*this)(o.forward_m, o.left_m); }
  Point operator()(Point body) const { return (*this)(body.x, body.y); }

  // The world position of a body offset from origin, summed left to right as
  // origin + c f - s l (the order fixes the bits the host and the target compute alike).
  Point at(Point origin, Offset o) const {
    return {origin.x + c_ * o.forward_m - s_ * o.left_m,
            origin.y + s_ * o.forward_m + c_ * o.left_m};
  }

 private:
  float c_;
  float s_;
};

}  // namespace swarm::fw
