#pragma once
// Counters of everything the controller refused, lost or could not do. Saturating is not
// needed at 32 bits within a mission; the heartbeat carries an 8-bit saturated summary.
#include <array>
#include <cstdint>

#include "can_protocol/message_set.hpp"
#include "can_protocol/status.hpp"

namespace swarm::fw {

struct Diagnostics {
  std::uint32_t steps = 0;
  std::uint32_t overruns = 0;        // ticks skipped between two steps
  std::uint32_t repeated_ticks = 0;  // step() called twice for one tick: refused
  std::uint32_t rx_frames = 0;       // frames read from the CAN port
  std::uint32_t rx_accepted = 0;
  std::array<std::uint32_t, can::kStatusCount> rx_rejected{};  // by decoder status
  std::uint32_t rx_own_id = 0;                                 // a frame claiming our own node ID
  std::uint32_t rx_foreign_id = 0;      // sender outside 1..agent_count for agent messages
  std::uint32_t rx_not_for_agents = 0;  // valid message a node of this role ignores
  std::uint32_t rx_repeated = 0;        // stale repeat (rolling counter unchanged)
  std::uint32_t rx_lost = 0;            // frames missed, from counter gaps
  std::uint32_t rx_resync = 0;          // counter jumped beyond the maximum delta
  std::uint32_t rx_backlog = 0;         // steps that left frames in the queue (work bound hit)
  std::uint32_t tx_frames = 0;
  std::uint32_t tx_refused = 0;     // CAN port queue full
  std::uint32_t encode_errors = 0;  // a value outside its signal's range (not sent)
  std::uint32_t localization_invalid = 0;
  std::uint32_t leader_lost = 0;  // steps without usable leader state (Failsafe, hovering)
  // Leader election (SwarmState::elect): a lost leader succeeded, a lower-ID claimant
  // followed, and the take-overs this agent made as the successor leader.
  std::uint32_t leader_elections = 0;
  std::uint32_t leader_yields = 0;
  std::uint32_t leader_take_overs = 0;
  // Steps in which no velocity could keep every neighbour's braking constraint (crowded
  // against obstacles): the obstacles' held, the neighbours' worst violation was minimised.
  std::uint32_t separation_infeasible = 0;
  // Failsafe states by reason (indexed by can::FailsafeReason; [0], none, stays 0): steps held
  // in each and times each was entered. leader_lost above is failsafe_steps[LeaderLost].
  std::array<std::uint32_t, can::kFailsafeReasonCount> failsafe_steps{};
  std::array<std::uint32_t, can::kFailsafeReasonCount> failsafe_entries{};

  // Frame security (issue 12; per reason in FrameSecurity's counters): received frames that
  // did not open (no state changed by them), frames not sent because they could not be
  // sealed, and CAN FD frames heard by a node without a swarm key.
  std::uint32_t rx_unauthentic = 0;
  std::uint32_t tx_unsealed = 0;
  std::uint32_t rx_fd_without_key = 0;
  // Passages a follower dropped from its ReportedPassages (gap_passage.hpp) because more than
  // its capacity were reported in one episode: the oldest is then no longer kept committed.
  std::uint32_t reported_passages_dropped = 0;
  std::uint32_t rejected_total() const {
    std::uint32_t n = rx_own_id + rx_foreign_id + rx_repeated + rx_unauthentic + rx_fd_without_key;
    for (std::uint32_t r : rx_rejected) n += r;
    return n;
  }
};

}  // namespace swarm::fw
