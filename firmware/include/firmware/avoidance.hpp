#pragma once
// Sense & avoid on the agent's own range scan (the paper's collision avoidance, which it
// takes from earlier work; this is our design, docs/ALGORITHM.md):
//
//   The returns of the scan are points around the agent. A direction is free when no return
//   lies in the corridor ahead along it: length max(min_lookahead, speed * lookahead_s),
//   half-width corridor_half_width (the clearance we want from obstacles plus the vehicle).
//   If the desired velocity's direction is free it is flown as is. Otherwise the free
//   direction closest to it is flown at the same speed, searched in steps on the side chosen
//   at the start of the manoeuvre first (so the agent does not dither between two ways
//   around), then on the other. No free direction within max_deviation: stop and hover.
//   A dead end (AvoidParams::may_turn_back, the swarm leader): the search goes on to the
//   way back (180 deg), and the point where the way was blocked is remembered. While it is,
//   every corridor reaches that far (to the remembered point plus the half-width, within
//   the sensor's range): a way back into the dead end is not free though its first metres
//   are, so the agent does not dither at the mouth of a passage whose far part is closed
//   (a crashed vehicle's disc in it), and goes round along the faces. It is forgotten once
//   the desired direction is free that far, or the point is out of sensor range.
//   Independently, a return closer than the corridor half-width pushes straight away from it.
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/safe_velocity.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::fw {

struct AvoidParams {
  float corridor_half_width_m = 2.0f;
  float lookahead_s = 3.0f;
  float min_lookahead_m = 6.0f;
  float step_rad = 5.0f * 0.0174532925f;
  float max_deviation_rad = 150.0f * 0.0174532925f;
  float push_gain_per_s = 2.0f;
  bool may_turn_back = false;  // a dead end may be left the way it came (above)
  // Only the obstacles close the side a manoeuvre is going round (the swarm leader, whose side
  // is the swarm's way round): a direction on it that only agents which make way block is
  // flown, not the other way round (below).
  bool keep_side_past_agents = false;
};

struct AvoidState {
  std::int8_t side = 0;   // +1 turning left (counter-clockwise), -1 right, 0 not avoiding
  bool dead_end = false;  // a dead end met and not yet left behind (may_turn_back)
  Point dead_end_at;      // world frame: where the way was blocked, the corridor's far end
};

struct AvoidResult {
  Point velocity;        // world frame
  bool active = false;   // the desired velocity was changed
  bool blocked = false;  // no free direction: hovering
};

// `others` (count `n_others`, world-frame offsets from us) are agents close by: a direction that
// leads into one of them is not free either, so dodging an obstacle never means flying into a
// neighbour. The first `n_yielding` of them make way (they run the separation layer): with
// AvoidParams::keep_side_past_agents they alone do not close the manoeuvre's side. Without it a
// follower catching up along a face in front of the leader turned the leader back along the
// face, and it swept the face to and fro (campaign scenes 475, 595, 828: docs/ALGORITHM.md).
// `here`: our world position (the dead end's memory is kept in the world frame).
AvoidResult avoid_obstacles(const hal::RangeScan& scan, float heading_rad, Point desired,
                            const AvoidParams& p, AvoidState& state, const Point* others = nullptr,
                            std::size_t n_others = 0, Point here = {0.0f, 0.0f},
                            std::size_t n_yielding = 0);

// The obstacles' part of the safety layer (safe_velocity.hpp): towards every return of the
// scan, no faster than the agent could still stop `stop_distance` short of it, reacting after
// `reaction_s` and braking with `brake`. One hard constraint along every kBeamsPerSector-th
// beam, whose bound makes it and its neighbour imply the limit of every beam between them
// (at most 0.1 % below the limit of the tightest beam); directions whose returns cannot bind
// within `max_speed` add nothing. Every bound is >= 0: standing still is always allowed.
void add_obstacle_constraints(const hal::RangeScan& scan, float heading_rad, float stop_distance,
                              float brake, float reaction_s, float max_speed,
                              VelocityConstraints& out);

}  // namespace swarm::fw
