#include "firmware/navigation.hpp"

#include "firmware/body_frame.hpp"
#include "firmware/fmath.hpp"
#include "firmware/formation.hpp"

namespace swarm::fw {

float max_deviation(const Shape& a, const Shape& b, std::uint8_t n, const AgentSet* counted) {
  float worst = 0.0f;
  for (std::uint8_t i = 0; i < n && i < kMaxAgents; ++i) {
    if (counted != nullptr && !(*counted)[i + 1u]) continue;
    if (!a.known[i] || !b.known[i]) return -1.0f;
    const float dx = a.points(0, i) - b.points(0, i);
    const float dy = a.points(1, i) - b.points(1, i);
    worst = fm::max(worst, fm::hypot(dx, dy));
  }
  return worst;
}

ReshapeDecision reshape_and_avoidance(const Detection& d, float own_heading_rad,
                                      float safe_dist_m) {
  ReshapeDecision r;
  if (!d.obs_flag) return r;
  // STATE <- (Gap >= Safe_dist, ObsNum > 1)
  const bool several = d.ahead > 1 && d.has_gap;
  if (!several) {
    r.reshape_case = can::ReshapeCase::SingleObstacle;  // (-, False): collision avoidance
    return r;
  }
  if (d.gap.width_m < safe_dist_m) {
    r.reshape_case = can::ReshapeCase::NarrowGap;  // (False, True): treated as one obstacle
    return r;
  }
  r.reshape_case = can::ReshapeCase::Gap;  // (True, True): the legs merge into a queue
  if (d.obs_ang_rad > kAlignedObsAngRad) {
    r.merge = can::Merge::RightIntoLeft;
  } else {
    r.merge = can::Merge::LeftIntoRight;  // negative, or aligned: the hard-coded priority
  }
  r.heading_rad = fm::wrap_pi(own_heading_rad + d.obs_ang_rad);
  return r;
}

void Navigation::adopt(const ReshapeDecision& decision) {
  if (decision.reshape_case == can::ReshapeCase::None) return;
  if (psr_) {
    // One episode, one decision: the merge direction is latched (ObsAng changes sign as the
    // leader aligns); only an upgrade changes it: a second obstacle comes into view (single
    // obstacle -> narrow gap -> gap). A downgrade (the latched gap is too narrow after all)
    // starts another episode (the leader's track_gap). The heading through the gap follows the
    // latest detection.
    const bool upgrade = static_cast<std::uint8_t>(decision.reshape_case) >
                         static_cast<std::uint8_t>(decision_.reshape_case);
    if (!upgrade) {
      if (decision_.reshape_case == can::ReshapeCase::Gap &&
          decision.reshape_case == can::ReshapeCase::Gap) {
        decision_.heading_rad = decision.heading_rad;
      }
      return;
    }
  }
  ++reshape_count_;
  decision_ = decision;
  psr_ = true;
}

void Navigation::finish() {
  psr_ = false;
  decision_ = ReshapeDecision{};
}

void Navigation::step(const Detection& detection, float own_heading_rad, const SwarmPose& leader,
                      const Shape& current, const SlotTable& slots, const AgentConfig& cfg,
                      bool decide, bool turn_back, const AgentSet* counted) {
  step(detection, own_heading_rad, leader, cfg, decide);
  // Update CShape: `current`, which the check below reads.
  if (psr_ && turn_back) turn_back_check(current, slots, cfg, counted);
}

void Navigation::step(const Detection& detection, float own_heading_rad, const SwarmPose& leader,
                      const AgentConfig& cfg, bool decide) {
  obs_flag_ = detection.obs_flag;
  if (obs_flag_) {
    if (decide) adopt(reshape_and_avoidance(detection, own_heading_rad, cfg.safe_dist_m));
    obs_flag_ = false;
  } else {
    // Update TShape: what it is made of; its points when read (tshape()).
    tshape_leader_ = leader;
    tshape_v_ = cfg.v;
    tshape_agents_ = cfg.agent_count;
    tshape_due_ = true;
  }
}

void Navigation::settle_tshape(const SlotTable& slots) {
  if (!tshape_due_) return;
  tshape_due_ = false;
  tshape_.clear();
  if (!tshape_leader_.known) return;
  const BodyToWorld to_world(tshape_leader_.leader_heading_rad);
  const VLegs legs(tshape_v_);
  for (std::uint8_t id = 1; id <= tshape_agents_ && id <= kMaxAgents; ++id) {
    const Point p =
        to_world.at(tshape_leader_.leader_position, slot_offset(slots.slot_of(id), legs));
    tshape_.set(id, p.x, p.y);
  }
}

void Navigation::turn_back_check(const Shape& current, const SlotTable& slots,
                                 const AgentConfig& cfg, const AgentSet* counted) {
  // Algorithm 4's exit: TShape == CShape, within the slot tolerance for every agent (every
  // member of the episode, when the caller says who is).
  const float dev = max_deviation(current, tshape(slots), cfg.agent_count, counted);
  if (dev >= 0.0f && dev <= cfg.slot_tolerance_m) finish();
}

}  // namespace swarm::fw
