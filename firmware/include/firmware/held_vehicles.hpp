#pragma once
// Held vehicles: an agent out of the membership (unheard past offline_after_ticks) that was
// heard once is, for this agent, a vehicle still in the air where it may have stopped (a
// crashed controller's autopilot flies its last setpoint for a hold time, brakes and hovers;
// docs/ALGORITHM.md "Leader loss"): on the segment from its last pose along its last velocity
// (NeighbourTable::held_segment), drawn as discs along it. Nothing
// the survivors hear tells a crash from a silent transmitter, so it is held there for good.
// It is drawn into this step's range scan as a disc before obstacle detection, so that it is
// part of the obstacle picture every later stage reads: Algorithm 2 measures the gap it leaves
// (a gap it narrows below Safe_dist is too narrow: the paper's case 2, round the obstacles),
// avoidance steers round it and the safety layer keeps the corridor half-width from its edge.
//
// Radius: separation_m + 1 m (the separation layer's margin) - avoid_half_width_m, so that
// keeping the corridor half-width from the disc keeps the separation plus its margin from the
// vehicle's centre. (The soft separation constraint on its last position stays as well.)
//
// Cost: O(1) while no member has ever left (Membership::left()); else one pass over the agent
// IDs and, per held vehicle within sensor range, the beams its disc covers (at most 180).
#include <array>
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/membership.hpp"
#include "firmware/neighbour_table.hpp"
#include "firmware/obstacle_detection.hpp"
#include "hal/localization.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::fw {

float held_vehicle_radius_m(const AgentConfig& cfg);

// The beams of this step's scan that read a held vehicle's disc (one bit a beam).
struct HeldBeams {
  std::array<std::uint32_t, (hal::kRangeBeams + 31) / 32> bits{};
  bool any = false;
  void set(std::size_t i) {
    bits[i / 32] |= 1u << (i % 32);
    any = true;
  }
  bool test(std::size_t i) const { return ((bits[i / 32] >> (i % 32)) & 1u) != 0; }
};

// Draws every held vehicle into `scan` (a beam keeps the nearer of its return and the disc).
// Returns how many were drawn. A vehicle whose disc this agent is inside is left to the
// separation layer (a return at zero range would leave no feasible velocity). `held`: the
// beams a disc now reads (cleared first, only when some member ever left).
std::uint8_t draw_held_vehicles(hal::RangeScan& scan, const hal::LocalizationFix& fix,
                                const NeighbourTable& table, const Membership& members,
                                can::NodeId self, const AgentConfig& cfg, HeldBeams& held);

// A gap with a held vehicle for one of its sides is not closed by close_narrow_gaps
// (Gap::committed): the chords treat two obstacles as one so that the swarm goes round both,
// never between (the paper's case 2); a crashed vehicle is not one of the paper's obstacles,
// and the way between its disc and a wall is flown only where the avoidance corridor fits,
// which keeps the separation and its margin from the vehicle (the radius above). Closed, its
// chords run from a wall's end beside or behind an agent inside the passage to the disc, and
// shut the agent in (docs/ALGORITHM.md "Boxed in behind a crashed leader").
// An obstacle is the held vehicle's when most of its beams read a disc.
void open_gaps_beside_held_vehicles(Detection& detection, const HeldBeams& held);

}  // namespace swarm::fw
