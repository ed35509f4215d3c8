#pragma once
// Obstacle_Detection (Algorithm 2 of the paper): from one range scan, the obstacles in
// detection range, their number, distance and the bearings of their edges, and the gap
// between two neighbouring obstacles ahead. Body frame: x forward, y left; bearings
// counter-clockwise from the heading, radians.
#include <array>
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/capacities.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::fw {

struct DetectedObstacle {
  float right_edge_rad = 0.0f;  // most clockwise beam that hits it
  float left_edge_rad = 0.0f;   // most counter-clockwise beam that hits it
  float distance_m = 0.0f;      // nearest return
  Point right_point;            // edge returns, body frame
  Point left_point;
  bool ahead = false;          // some part of it lies in the forward half-plane
  bool touches_right = false;  // split from its right neighbour by a range jump, not by free
                               // space: there is no gap between the two
};

struct Gap {
  Point right_point;         // facing edge of the obstacle on the right, body frame
  Point left_point;          // facing edge of the obstacle on the left
  float width_m = 0.0f;      // between the facing edges of two neighbouring obstacles
  Point centre;              // body frame
  float bearing_rad = 0.0f;  // of the centre: ObsAng when several obstacles are seen
  float distance_m = 0.0f;   // to the centre
};

struct Detection {
  bool obs_flag = false;   // ObsFlag: an obstacle in detection range
  std::uint8_t count = 0;  // obstacles stored (ahead and behind)
  std::uint8_t ahead = 0;  // ObsNum: obstacles ahead
  bool truncated = false;  // more than kMaxObstacles segments: the rest were not stored
  std::array<DetectedObstacle, kMaxObstacles> obstacles{};  // ordered right to left
  float nearest_m = 0.0f;                                   // ObsDist
  float obs_ang_rad = 0.0f;  // ObsAng: gap centre bearing, or the nearest obstacle's bearing
  bool has_gap = false;
  Gap gap;  // the gap chosen: widest among those nearest the heading
};

struct DetectionParams {
  float range_m = 0.0f;       // Detection_Range; 0 = the sensor's range
  float depth_jump_m = 3.0f;  // a range step this large between beams splits obstacles
  float safe_dist_m = 6.0f;   // gaps at least this wide are preferred when choosing
};

Detection detect_obstacles(const hal::RangeScan& scan, const DetectionParams& p);

// True when a return lies beside us (60..120 degrees to either side) closer than `reach`: the
// walls of a passage we are in.
bool walls_beside(const hal::RangeScan& scan, float reach);

}  // namespace swarm::fw
