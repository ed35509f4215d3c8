#pragma once
// Geometry of the leader-follower V formation, in the paper's numbering: slot 1 is the
// leader; odd slots 3, 5, 7, ... form the right leg, even slots 2, 4, 6, ... the left leg.
// Offsets are in the leader's body frame: x forward, y to the left, metres.
#include <cstdint>

#include "firmware/fmath.hpp"

namespace swarm::fw {

struct Offset {
  float forward_m = 0.0f;
  float left_m = 0.0f;
};

// What a follower's V slot is measured from (scenario key [swarm] slot_reference).
enum class SlotReference : std::uint8_t {
  Leader,   // the swarm leader: slot_offset() around UAV 1's pose (string-stable; default)
  Chained,  // the immediate leader: offset_from_immediate_leader() around the agent ahead on
            // the leg (the paper's leader-follower chain: errors travel down the leg)
};

struct VShape {
  float spacing_m = 10.0f;    // between neighbours along a leg
  float v_angle_rad = 0.61f;  // between each leg and the line behind the leader
  SlotReference reference = SlotReference::Leader;
};

constexpr bool is_left_leg(std::uint8_t slot) {
  return slot >= 2 && slot % 2 == 0;
}
constexpr std::uint8_t rank_on_leg(std::uint8_t slot) {
  return static_cast<std::uint8_t>(slot / 2);
}

// The slot ahead on the same leg: 1 for slots 2 and 3, otherwise slot - 2 (d21, d31, d42...).
constexpr std::uint8_t immediate_leader_slot(std::uint8_t slot) {
  return slot <= 3 ? std::uint8_t{1} : static_cast<std::uint8_t>(slot - 2);
}

// Offset of a slot from the leader (slot 1).
// The legs' direction, cos and sin of the V angle: computed once for a loop over the slots.
struct VLegs {
  explicit VLegs(const VShape& v)
      : spacing_m(v.spacing_m),
        cos_angle(fm::cos(v.v_angle_rad)),
        sin_angle(fm::sin(v.v_angle_rad)) {}
  float spacing_m;
  float cos_angle;
  float sin_angle;
};

inline Offset slot_offset(std::uint8_t slot, const VLegs& legs) {
  if (slot <= 1) return {};
  const float r = static_cast<float>(rank_on_leg(slot)) * legs.spacing_m;
  const float side = is_left_leg(slot) ? 1.0f : -1.0f;
  return {-r * legs.cos_angle, side * r * legs.sin_angle};
}

inline Offset slot_offset(std::uint8_t slot, const VShape& v) {
  if (slot <= 1) return {};
  return slot_offset(slot, VLegs(v));
}

// Offset of a slot from its immediate leader: one spacing back along its leg.
inline Offset offset_from_immediate_leader(std::uint8_t slot, const VShape& v) {
  if (slot <= 1) return {};
  const float side = is_left_leg(slot) ? 1.0f : -1.0f;
  return {-v.spacing_m * fm::cos(v.v_angle_rad), side * v.spacing_m * fm::sin(v.v_angle_rad)};
}

}  // namespace swarm::fw
