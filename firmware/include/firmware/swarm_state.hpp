#pragma once
// Swarm state: what this agent knows of the swarm as a whole, and the ONLY writer of it: the
// phase, the reshape episode (epoch), whether this epoch's Turn-Back slots are in force, who
// the leader is, the slot tables and Algorithm 1's flags and decision (Navigation). On a
// follower it changes by the leader's words (the link hands them over: ReshapeCommand,
// SlotAssignment, GapReport); on the leader by its planner's calls (leader_planner.hpp), each a
// named transition of docs/ALGORITHM.md:
//
//   Formation --begin_episode--> Reshape --begin_turn_back--> TurnBack --formation_regained-->
//   Formation; TurnBack --continue_episode--> Reshape (obstacles again before the queue is out)
//
// The role is data: this agent leads while its ID is leader(), which starts as kFirstLeader
// (agent_config.hpp) and changes only by elect(), the leader election every agent runs on its
// own from what it heard (docs/ALGORITHM.md, "Leader loss"):
//
//   1. a member that claims the lead (its last AgentMotion said Role::Leader) with a lower ID
//      than leader() is followed once the claim stood for state_stale_after_ticks: after a
//      two-way partition the two leaders' swarms join under the lower ID (a claim only
//      replayed from a transmit queue flushed after a silence is over before that);
//   2. else, leader() not a member (unheard for offline_after_ticks): the lowest member ID
//      succeeds it. This agent is always a member, so there is always a leader.
//   3. a leader that hears a higher-ID member claim the lead without a break for
//      offline_after_ticks, while no member's Heartbeat names it leader, is not heard (the
//      claimant would have yielded to its first AgentMotion: rule 1; every agent's Heartbeat
//      names the leader its own election gives): it yields to the lowest such claimant and
//      follows it, and it
//      takes the whole of every separation correction from then on (unheard(): nobody else
//      knows where it is). Back on the bus it says Role::Follower, so nobody yields to it:
//      the successor keeps the swarm (no second disruption).
//
// An agent that becomes the leader by it, or a leader that hears a rival claim it beats, owes
// a take-over (take_over_due()): the leader planner starts another epoch and re-forms the V
// around itself by Turn-Back's registration.
//
// Memory between steps: all of it: two slot tables and the SlotAssignment collector (about
// 6 * kMaxAgents bytes), Navigation (its TShape, 9 * kMaxAgents bytes), a few flags;
// 1196 bytes at kMaxAgents = 64 on x86-64 (docs/ARCHITECTURE.md).
#include <cstdint>

#include "can_protocol/messages.hpp"
#include "firmware/agent_bits.hpp"
#include "firmware/agent_config.hpp"
#include "firmware/navigation.hpp"
#include "firmware/shape.hpp"
#include "firmware/slot_table.hpp"

namespace swarm::fw {

class SwarmState {
 public:
  explicit SwarmState(const AgentConfig& cfg);

  // --- the role ----------------------------------------------------------------------------
  can::NodeId leader() const { return leader_; }
  bool leads(can::NodeId id) const { return id == leader_; }

  // --- leader election (once per step, after membership) ------------------------------------
  enum class LeaderChange : std::uint8_t { None, Elected, Yielded };
  // `members`: who is heard (Membership); `claimants`: the members other than this agent whose
  // last AgentMotion claimed the lead; `followers`: those whose Heartbeat of the last
  // offline_after_ticks names this agent leader (they hear it: rule 3 does not apply while
  // any does). The rule above; what changed.
  LeaderChange elect(const AgentSet& members, const AgentBits& claimants, std::uint8_t n,
                     can::NodeId self, const AgentSet& followers = AgentSet{});
  // The same with the claimants as an AgentSet.
  LeaderChange elect(const AgentSet& members, const AgentSet& claimants, std::uint8_t n,
                     can::NodeId self, const AgentSet& followers = AgentSet{}) {
    AgentBits bits;
    for (std::size_t id = 1; id <= kMaxAgents; ++id) {
      bits.set(static_cast<can::NodeId>(id), claimants[id]);
    }
    return elect(members, bits, n, self, followers);
  }
  bool take_over_due() const { return take_over_due_; }
  // This agent yielded by rule 3: it has evidence that nobody hears it (kept for the mission).
  bool unheard() const { return unheard_; }
  // This agent leads and heard a higher-ID member claim the lead at the last election: that
  // member does not hear it (it would follow it: rule 1), so it cannot take its half of a
  // separation correction with this agent either.
  bool rival_heard() const { return rival_heard_; }
  // The successor leader's start (leader planner): another epoch, beyond this agent's and any
  // rival's, in Formation with no decision, so that every follower drops the old leader's
  // episode on the first ReshapeCommand of it. The slot table in force until then is kept: a
  // leader that yields goes back to it (elect()), not to the table it made as leader, which
  // has itself in slot 1 and which the leader it yields to may never replace (it announces a
  // table only when it takes over, and it takes over only a rival it heard claim the lead:
  // one that led for a tick between two AgentMotions was never heard; fault_bus_errors).
  void take_over();
  // A ReshapeCommand from an agent that is not leader(): a rival's epoch, which a take-over
  // must pass.
  void on_rival_reshape(const can::ReshapeCommand& m) {
    rival_epoch_ = m.epoch;
    has_rival_epoch_ = true;
  }
  // Leader changes so far (the election's term: it only grows, 32 bits within a mission).
  std::uint32_t term() const { return term_; }

  // --- the leader's words, as the link receives them (followers) ----------------------------
  // The leader's word on the swarm's phase. Followers start reshaping on it before their own
  // sensors see the obstacle.
  void on_reshape_command(const can::ReshapeCommand& m, const AgentConfig& cfg);
  void on_slot_assignment(const can::SlotAssignment& m, const AgentConfig& cfg);
  void on_gap_report(const can::GapReport& m);

  // --- the leader's transitions (leader_planner.cpp) ----------------------------------------
  void begin_episode();     // epoch + 1, Reshape, no Turn-Back slots
  void continue_episode();  // TurnBack -> Reshape in the same episode (another gap)
  void begin_turn_back() { phase_ = can::Phase::TurnBack; }
  // Turn-Back's table in force; false (table unchanged, still in force) if it is no
  // permutation with the leader in slot 1.
  bool apply_assignment(const std::array<std::uint8_t, kMaxAgents + 1>& slot_of, std::uint8_t n);
  void assignment_in_force() { assignment_applied_ = true; }
  void formation_regained() { phase_ = can::Phase::Formation; }
  // Reshape&Avoidance decided again (the leader): PSR <- false, then the fresh decision.
  void redecide(const ReshapeDecision& d) {
    nav_.finish();
    nav_.adopt(d);
  }

  // One pass of Algorithm 1 (Navigation::step) on this state's slot table.
  void navigate(const Detection& detection, float own_heading_rad, const SwarmPose& leader,
                const Shape& current, const AgentConfig& cfg, bool decide, bool turn_back,
                const AgentSet* counted = nullptr) {
    nav_.step(detection, own_heading_rad, leader, current, slots_, cfg, decide, turn_back, counted);
  }
  // A follower's pass: it decides nothing itself and never ends Turn-Back, so it needs no
  // CShape (the same as navigate() with decide and turn_back false, whatever `current`).
  void navigate(const Detection& detection, float own_heading_rad, const SwarmPose& leader,
                const AgentConfig& cfg) {
    nav_.step(detection, own_heading_rad, leader, cfg, false);
  }

  // --- reading -----------------------------------------------------------------------------
  can::Phase phase() const { return phase_; }
  std::uint8_t epoch() const { return epoch_; }
  bool assignment_applied() const { return assignment_applied_; }
  const SlotTable& slots() const { return slots_; }
  // The table when the episode began: the queue's order (followers).
  const SlotTable& queue_slots() const { return queue_slots_; }
  const Navigation& navigation() const { return nav_; }
  // Navigation's TShape on this state's slot table (worked out when first read).
  const Shape& tshape() { return nav_.tshape(slots_); }
  const ReshapeDecision& decision() const { return nav_.decision(); }
  // The leader's GapReport (followers).
  bool has_gap_centre() const { return has_gap_centre_; }
  Point gap_centre() const { return gap_centre_; }
  // Counts the passages of the episodes: another episode and a Turn-Back sent back into the
  // queue each start one (a follower's "out of the passage" holds within one).
  std::uint32_t passage() const { return passage_; }

 private:
  // Before every change of slots_: the TShape a pass left to be worked out is worked out on
  // the table of that pass (Navigation::tshape()).
  void before_slots_change() { nav_.settle_tshape(slots_); }

  can::NodeId leader_;
  can::Phase phase_ = can::Phase::Formation;
  std::uint8_t epoch_ = 0;
  bool assignment_applied_ = false;  // Turn-Back slots of this epoch in force
  SlotTable slots_;
  SlotTable queue_slots_;
  SlotTable followed_slots_;  // the table in force before this agent's last take-over
  SlotAssignmentCollector collector_;
  Navigation nav_;
  bool has_gap_centre_ = false;
  Point gap_centre_;
  std::uint32_t passage_ = 0;
  std::uint32_t term_ = 0;
  bool take_over_due_ = false;
  bool rival_heard_ = false;       // a higher-ID claimant was heard last step (edge: one take-over)
  std::uint16_t rival_ticks_ = 0;  // steps in a row with a higher-ID claimant (rule 3)
  std::uint16_t unheard_after_;    // offline_after_ticks
  std::uint16_t claim_after_;      // state_stale_after_ticks: a lower claim followed (rule 1)
  can::NodeId lower_claimant_ = 0;
  std::uint16_t lower_ticks_ = 0;  // steps in a row lower_claimant_ claimed the lead
  bool unheard_ = false;
  std::uint8_t rival_epoch_ = 0;
  bool has_rival_epoch_ = false;
};

}  // namespace swarm::fw
