#pragma once
// Obstacle_Detection (Algorithm 2 of the paper): from one range scan, the obstacles in
// detection range, their number, distance and the bearings of their edges, and the gaps
// between obstacles ahead. Body frame: x forward, y left; bearings counter-clockwise from the
// heading, radians.
//
// A gap's width is the distance between the two sides as the scan shows them: each side is
// the polyline through its returns (consecutive beams' returns joined by chords), fitted with
// a few straight runs (within 1 cm; wider for noisy returns), and the width is the shortest
// distance between the two fitted sides (docs/ALGORITHM.md, "Gap width"). The returns lie on
// the obstacles and, for convex obstacles, so do the chords: the width is never below the
// true distance between the obstacles by more than twice the fit tolerance, and above it by at
// most the part of each side that falls between two beams (the error bound derived there).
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
  std::uint16_t first_beam = 0;  // beam index of the right edge (the obstacle runs
  std::uint16_t last_beam = 0;   // counter-clockwise from first to last, maybe across 359 -> 0)
  bool ahead = false;            // some part of it lies in the forward half-plane
  bool touches_right = false;    // split from its right neighbour by a range jump, not by free
                                 // space: there is no gap between the two
};

struct Gap {
  Point right_point;         // the two nearest points of the sides, body frame: on the side
  Point left_point;          // to the right (clockwise) and on the side to the left
  float width_m = 0.0f;      // between them: the narrowest the scan shows the passage
  Point centre;              // between them, body frame
  float bearing_rad = 0.0f;  // of the centre: ObsAng when several obstacles are seen
  float distance_m = 0.0f;   // to the centre
  std::uint8_t right = 0;    // obstacles (indices into Detection::obstacles) at the mouth
  std::uint8_t left = 0;
  std::uint16_t right_outer_beam = 0;  // the sides' far ends: the right side runs from this
  std::uint16_t left_outer_beam = 0;   // beam to the mouth, the left from the mouth to this
  float fit_tolerance_m = 0.0f;        // the sides' returns lie within this of the fitted runs
  bool exact = true;       // false: a side needed more than kMaxGapRuns runs even at the widest
                           // tolerance; width_m is then 0 (never wider than the gap)
  bool committed = false;  // the passage the leader is in (GapPassage::mark_committed): never
                           // closed by close_narrow_gaps
};

struct Detection {
  bool obs_flag = false;   // ObsFlag: an obstacle in detection range
  std::uint8_t count = 0;  // obstacles stored (ahead and behind)
  std::uint8_t ahead = 0;  // ObsNum: obstacles ahead
  bool truncated = false;  // more than kMaxObstacles segments: the rest were not stored
  std::array<DetectedObstacle, kMaxObstacles> obstacles{};  // ordered right to left
  float nearest_m = 0.0f;                                   // ObsDist
  float obs_ang_rad = 0.0f;  // ObsAng: gap centre bearing, or the nearest obstacle's bearing
  std::uint8_t gap_count = 0;
  std::array<Gap, kMaxObstacles> gaps{};  // every gap ahead, right to left
  bool has_gap = false;
  // No beam of the scan returns nearer than its max range times 0.999 (the limit every stage
  // takes when the detection range is the sensor's): the safety filter then adds no obstacle
  // constraint without sweeping the beams again. (In padding: the struct does not grow.)
  bool open_air = false;
  Gap gap;  // the gap chosen (choose_gap): wide enough first, then the nearest
};

struct DetectionParams {
  float range_m = 0.0f;       // Detection_Range; 0 = the sensor's range
  float depth_jump_m = 3.0f;  // a range step this large between beams splits obstacles
  float safe_dist_m = 6.0f;   // gaps at least this wide are preferred when choosing
};

// The width search fits each side of a gap with at most kMaxGapRuns straight runs, within a
// tolerance that starts at kGapFitTolerance and doubles (noisy returns) up to kMaxGapTolerance.
inline constexpr std::size_t kMaxGapRuns = 16;
inline constexpr float kGapFitTolerance = 0.01f;
inline constexpr float kMaxGapTolerance = 0.64f;

Detection detect_obstacles(const hal::RangeScan& scan, const DetectionParams& p);

// Chooses Detection::gap among Detection::gaps (wide enough first; then the nearest; a tie
// within 2 m goes to the one closest to the heading) and sets ObsAng from it. detect_obstacles
// calls it; call it again after changing widths (the leader's memory of narrow gaps).
void choose_gap(Detection& d, float safe_dist_m);

// Algorithm 3's case (False, True), "treated as one obstacle": every gap narrower than
// `safe_dist_m` is closed in `scan`, so that obstacle avoidance goes round both obstacles and
// never into the gap. Each beam from the right side's far end to the left side's reads no
// farther than the chord between those two far ends (the front of the two as one, where they
// span less than a half-turn) and, between the mouth edges, than the chord across the mouth
// (the narrow end of a passage we are in). A committed gap is left open, and so is a gap
// whose two sides we already stand between, closer together across us than `safe_dist_m`
// (inside the narrow passage: closed, it shuts both ways out, and the agent hovers there for
// good; fault campaign scene 907). `d` must be the detection of this scan.
void close_narrow_gaps(hal::RangeScan& scan, const Detection& d, float safe_dist_m);

// True when a return lies beside us (60..120 degrees to either side) closer than `reach`: the
// walls of a passage we are in.
bool walls_beside(const hal::RangeScan& scan, float reach);

}  // namespace swarm::fw
