#include "firmware/swarm_state.hpp"

#include "firmware/fmath.hpp"

namespace swarm::fw {

SwarmState::SwarmState(const AgentConfig& cfg)
    : leader_(kFirstLeader),
      unheard_after_(cfg.offline_after_ticks),
      claim_after_(cfg.state_stale_after_ticks) {
  slots_.reset(cfg.agent_count);
  queue_slots_ = slots_;
  followed_slots_ = slots_;
}

void SwarmState::on_reshape_command(const can::ReshapeCommand& m, const AgentConfig& cfg) {
  if (leads(cfg.id) || cfg.algorithm != Algorithm::Dfrpsr) return;
  const bool new_episode = m.epoch != epoch_;
  if (new_episode) {
    epoch_ = m.epoch;
    queue_slots_ = slots_;  // a Turn-Back of this episode must not reorder the queue
    assignment_applied_ = false;
    has_gap_centre_ = false;
    ++passage_;
    nav_.finish();
  }
  if (m.phase == can::Phase::Formation) {
    if (nav_.psr()) nav_.finish();
    phase_ = can::Phase::Formation;
    return;
  }
  if (!new_episode && phase_ == can::Phase::TurnBack && m.phase == can::Phase::Reshape) {
    // The episode goes on through another gap: back into the queue, and Turn-Back after it
    // with the assignment that comes then.
    assignment_applied_ = false;
    ++passage_;
  }
  nav_.adopt(ReshapeDecision{m.reshape_case, m.merge, m.heading_deg * fm::kRadPerDeg});
  phase_ = m.phase;
}

void SwarmState::on_slot_assignment(const can::SlotAssignment& m, const AgentConfig& cfg) {
  if (leads(cfg.id) || m.epoch != epoch_ || m.agent_count != cfg.agent_count) return;
  if (!collector_.add(m.epoch, m.agent, m.slot, m.agent_count)) return;
  before_slots_change();
  if (slots_.assign(collector_.slots(), collector_.count(), leader_)) assignment_applied_ = true;
}

void SwarmState::on_gap_report(const can::GapReport& m) {
  gap_centre_ = {m.centre_x_m, m.centre_y_m};
  has_gap_centre_ = true;
}

void SwarmState::begin_episode() {
  epoch_ = static_cast<std::uint8_t>(epoch_ + 1u);
  phase_ = can::Phase::Reshape;
  assignment_applied_ = false;
  ++passage_;
}

void SwarmState::continue_episode() {
  phase_ = can::Phase::Reshape;
  assignment_applied_ = false;
  ++passage_;
}

bool SwarmState::apply_assignment(const std::array<std::uint8_t, kMaxAgents + 1>& slot_of,
                                  std::uint8_t n) {
  before_slots_change();
  const bool ok = slots_.assign(slot_of, n, leader_);
  assignment_applied_ = true;
  return ok;
}

SwarmState::LeaderChange SwarmState::elect(const AgentSet& members, const AgentBits& claimants,
                                           std::uint8_t n, can::NodeId self,
                                           const AgentSet& followers) {
  const std::uint8_t top = n > kMaxAgents ? static_cast<std::uint8_t>(kMaxAgents) : n;
  can::NodeId next = leader_;
  LeaderChange change = LeaderChange::None;
  bool rival = false;
  can::NodeId lowest_rival = 0;
  for (can::NodeId id = claimants.first(); id != 0 && id <= top; id = claimants.after(id)) {
    if (id == self || !members[id]) continue;
    if (id < next) {
      next = id;  // rule 1: the lowest claimant below the leader
      change = LeaderChange::Yielded;
    } else if (leader_ == self && id > self) {
      rival = true;  // a claim this leader beats: its followers must be taken over
      if (lowest_rival == 0) lowest_rival = id;
    }
  }
  // Rule 1 holds once the same claim stood for claim_after_ ticks: a transmit queue that a
  // silence filled goes out when it ends, with the claims of a leader that has yielded since;
  // its fresh AgentMotion (a state period later) says what it does now.
  if (change == LeaderChange::Yielded) {
    lower_ticks_ = next == lower_claimant_ && lower_ticks_ < 0xFFFFu
                       ? static_cast<std::uint16_t>(lower_ticks_ + 1u)
                       : (next == lower_claimant_ ? lower_ticks_ : std::uint16_t{1});
    lower_claimant_ = next;
    if (lower_ticks_ < claim_after_) {
      next = leader_;
      change = LeaderChange::None;
    }
  } else {
    lower_claimant_ = 0;
    lower_ticks_ = 0;
  }
  rival_ticks_ = rival && rival_ticks_ < 0xFFFFu ? static_cast<std::uint16_t>(rival_ticks_ + 1u)
                                                 : (rival ? rival_ticks_ : std::uint16_t{0});
  // A member that follows this leader hears it: the rival is the one that does not (a
  // receiver deaf to this leader alone), and yielding to it would hand the swarm to an agent
  // the others may not hear either way. Its claim is only counted from when nobody follows.
  // (Without a rival the count is 0 already: who follows matters only with one.)
  if (rival) {
    for (std::uint8_t id = 1; id <= top; ++id) {
      if (id != self && followers[id]) {
        rival_ticks_ = 0;
        break;
      }
    }
  }
  bool yield_unheard = false;
  if (change == LeaderChange::None && rival && rival_ticks_ >= unheard_after_) {
    next = lowest_rival;  // rule 3: nobody hears this leader
    change = LeaderChange::Yielded;
    yield_unheard = true;
  }
  if (change == LeaderChange::None && (leader_ > top || !members[leader_])) {
    for (std::uint8_t id = 1; id <= top; ++id) {
      if (members[id] || id == self) {  // rule 2: the lowest member
        next = id;
        change = LeaderChange::Elected;
        break;
      }
    }
  }
  if (change != LeaderChange::None && next != leader_) {
    if (change == LeaderChange::Yielded && leader_ == self) {
      before_slots_change();
      slots_ = followed_slots_;  // back to the table it followed (take_over())
      if (slots_.slot_of(next) != 1) {
        // The table it followed had this agent in slot 1: the successor takes slot 1 and
        // this agent the successor's slot, until the successor's table comes.
        std::array<std::uint8_t, kMaxAgents + 1> slot_of{};
        for (std::uint8_t id = 1; id <= top; ++id) slot_of[id] = slots_.slot_of(id);
        const std::uint8_t theirs = slot_of[next];
        const can::NodeId first = slots_.agent_of(1);
        if (first <= kMaxAgents) slot_of[first] = theirs;
        slot_of[next] = 1;
        slots_.assign(slot_of, top, next);
      }
      queue_slots_ = slots_;
      if (yield_unheard) unheard_ = true;
      rival_ticks_ = 0;
      rival = false;
    }
    leader_ = next;
    ++term_;
    if (leader_ == self) take_over_due_ = true;
  } else {
    change = LeaderChange::None;
  }
  if (leader_ == self && rival && !rival_heard_) take_over_due_ = true;
  rival_heard_ = rival;
  return change;
}

void SwarmState::take_over() {
  std::uint8_t base = epoch_;
  if (has_rival_epoch_ && static_cast<std::int8_t>(rival_epoch_ - epoch_) > 0) base = rival_epoch_;
  epoch_ = static_cast<std::uint8_t>(base + 1u);
  followed_slots_ = slots_;
  phase_ = can::Phase::Formation;
  assignment_applied_ = false;
  has_gap_centre_ = false;
  queue_slots_ = slots_;
  ++passage_;
  nav_.finish();
  take_over_due_ = false;
}

}  // namespace swarm::fw
