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
#include "firmware/agent_config.hpp"
#include "firmware/membership.hpp"
#include "firmware/neighbour_table.hpp"
#include "hal/localization.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::fw {

float held_vehicle_radius_m(const AgentConfig& cfg);

// Draws every held vehicle into `scan` (a beam keeps the nearer of its return and the disc).
// Returns how many were drawn. A vehicle whose disc this agent is inside is left to the
// separation layer (a return at zero range would leave no feasible velocity).
std::uint8_t draw_held_vehicles(hal::RangeScan& scan, const hal::LocalizationFix& fix,
                                const NeighbourTable& table, const Membership& members,
                                can::NodeId self, const AgentConfig& cfg);

}  // namespace swarm::fw
