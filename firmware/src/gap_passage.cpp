#include "firmware/gap_passage.hpp"

#include "firmware/body_frame.hpp"
#include "firmware/fmath.hpp"

namespace swarm::fw {
namespace {

float dot(Point a, Point b) {
  return a.x * b.x + a.y * b.y;
}

Point unit(Point v) {
  const float n = fm::hypot(v.x, v.y);
  return n > 1.0e-6f ? Point{v.x / n, v.y / n} : Point{1.0f, 0.0f};
}

// A gap of the scan in world coordinates: its centre and the axis through it (perpendicular to
// the line between its two nearest points, forward).
struct WorldGap {
  Point centre;
  Point axis;
};

WorldGap to_world(const Gap& g, Point here, float heading) {
  const BodyToWorld rotate(heading);
  const Point c = rotate(g.centre);
  const Point edge = rotate(g.left_point.x - g.right_point.x, g.left_point.y - g.right_point.y);
  return {{here.x + c.x, here.y + c.y}, unit({edge.y, -edge.x})};
}

// The same passage as `t`: its centre beside t's axis by less than half its width (at least
// same_gap_lateral_m), within same_gap_along_m along it (the far end of a passage comes into view
// from inside it and moves the nearest points along the passage), and its axis within 45 degrees of
// t's (not the space between two walls in a row, seen from the gap in the first).
bool same_passage(const GapTrack& t, const WorldGap& g, const AgentConfig& cfg) {
  const Point d{g.centre.x - t.centre.x, g.centre.y - t.centre.y};
  const float lateral = fm::abs(d.x * t.axis.y - d.y * t.axis.x);
  const float along = dot(d, t.axis);
  return lateral < fm::max(cfg.same_gap_lateral_m, 0.5f * t.width_m) &&
         along > -cfg.same_gap_along_m && along < cfg.same_gap_along_m &&
         dot(g.axis, t.axis) > 0.7071f;
}

// A passage found too narrow further along it: `m` lies ahead along g's axis, within
// `reach` (the sensor's range) of its centre, beside the axis by less than half g's width (at
// least same_gap_lateral_m), the axes within 45 degrees. A passage is no wider than its
// narrowest part: seen again from its mouth (the leader backed out, or came round), one found
// too narrow deeper in stays too narrow (fault campaign scenes 201 and 253: a crashed
// vehicle's disc at the far end closed it; seen from the mouth 20 m before, the passage was
// taken again, and the leader went in and out of it to the end of the run).
bool narrower_along(const GapTrack& m, const WorldGap& g, float width, float reach,
                    const AgentConfig& cfg) {
  const Point d{m.centre.x - g.centre.x, m.centre.y - g.centre.y};
  const float lateral = fm::abs(d.x * g.axis.y - d.y * g.axis.x);
  const float along = dot(d, g.axis);
  return lateral < fm::max(cfg.same_gap_lateral_m, 0.5f * width) && along > -cfg.same_gap_along_m &&
         along < reach && dot(g.axis, m.axis) > 0.7071f;
}

}  // namespace

bool GapPassage::track(const Detection& detection, const hal::LocalizationFix& fix,
                       const hal::RangeScan& scan, const AgentConfig& cfg) {
  const Point here{fix.x_m, fix.y_m};
  if (gap_.latched && !gap_.passed) {
    if (walls_beside(scan, 0.5f * gap_.width_m + 3.0f)) gap_.entered = true;
    const float refuse_below =
        gap_.entered ? kCommittedCorridors * cfg.avoid_half_width_m : cfg.safe_dist_m;
    // The passage as this scan sees it: the detected gap nearest the latched centre.
    const Gap* seen = nullptr;
    WorldGap seen_world{};
    float seen_d = 0.0f;
    for (std::uint8_t k = 0; k < detection.gap_count; ++k) {
      const WorldGap w = to_world(detection.gaps[k], here, fix.heading_rad);
      if (!same_passage(gap_, w, cfg)) continue;
      const float d = fm::hypot(w.centre.x - gap_.centre.x, w.centre.y - gap_.centre.y);
      if (seen == nullptr || d < seen_d) {
        seen = &detection.gaps[k];
        seen_world = w;
        seen_d = d;
      }
    }
    if (seen != nullptr) {
      gap_.centre = seen_world.centre;
      gap_.axis = seen_world.axis;
      if (seen->exact) {
        // A look narrower than Safe_dist counts once it is seen kNarrowLooksToRefuse times in
        // a row (fault campaign scene 170: one scan's split of the left block's inner face
        // into two obstacles, a 1.35 m "gap" beside the successor inside an 8.1 m gap, made
        // the passage too narrow, remembered for the mission, and closed the gap round the
        // leader: it hovered in it to the end of the run).
        const bool narrow = seen->width_m < refuse_below;
        gap_.narrow_looks = narrow ? static_cast<std::uint8_t>(gap_.narrow_looks + 1u) : 0u;
        if (!narrow || gap_.narrow_looks >= kNarrowLooksToRefuse) {
          gap_.width_m = fm::min(gap_.width_m, seen->width_m);
        }
      }
      if (gap_.width_m < refuse_below) {
        remember_narrow_gap(gap_);
        gap_ = GapTrack{};
        return false;
      }
    }
  }
  if (detection.has_gap && detection.gap.width_m >= cfg.safe_dist_m) {
    const WorldGap w = to_world(detection.gap, here, fix.heading_rad);
    // Nothing latched yet, or through it and this is the next one, ahead.
    const bool take =
        !gap_.latched || (gap_.passed && !same_passage(gap_, w, cfg) &&
                          dot({w.centre.x - here.x, w.centre.y - here.y}, w.axis) > 0.0f);
    if (take) {
      if (gap_.latched) exit_ = ExitLine{};
      gap_ = GapTrack{};
      gap_.latched = true;
      gap_.centre = w.centre;
      gap_.axis = w.axis;
      gap_.width_m = detection.gap.width_m;
    }
  }
  if (gap_.latched && !gap_.passed) {
    const float along = dot({here.x - gap_.centre.x, here.y - gap_.centre.y}, gap_.axis);
    if (along > 1.0f && !walls_beside(scan, 0.5f * gap_.width_m + 3.0f)) gap_.passed = true;
  }
  return true;
}

bool GapPassage::queue_in_passage(const NeighbourView& others, const Membership& members,
                                  can::NodeId leader, const AgentConfig& cfg) const {
  for (can::NodeId id = 1; id <= cfg.agent_count; ++id) {
    if (id == leader) continue;
    if (!members.member(id)) continue;  // silent past its timeout: not waited for
    NeighbourState s;
    if (!others.state(id, s)) return true;
    const Point d{s.position.x - gap_.centre.x, s.position.y - gap_.centre.y};
    if (dot(d, gap_.axis) < cfg.exit_margin_m) return true;
  }
  return false;
}

void GapPassage::remember_narrow_gap(const GapTrack& g) {
  GapTrack& slot = narrow_gaps_.gaps[narrow_gaps_.next];
  if (slot.latched) ++narrow_gaps_.overwritten;
  slot = g;
  slot.latched = true;
  narrow_gaps_.next =
      static_cast<std::uint8_t>((narrow_gaps_.next + 1u) % NarrowGapMemory::kCapacity);
}

void GapPassage::apply_memory(Detection& detection, const hal::LocalizationFix& fix,
                              const AgentConfig& cfg, float reach_m) const {
  const Point here{fix.x_m, fix.y_m};
  bool changed = false;
  for (std::uint8_t k = 0; k < detection.gap_count; ++k) {
    Gap& g = detection.gaps[k];
    const WorldGap w = to_world(g, here, fix.heading_rad);
    for (const GapTrack& m : narrow_gaps_.gaps) {
      if (m.latched && m.width_m < g.width_m &&
          (same_passage(m, w, cfg) || narrower_along(m, w, g.width_m, reach_m, cfg))) {
        g.width_m = m.width_m;
        changed = true;
      }
    }
  }
  if (changed) choose_gap(detection, cfg.safe_dist_m);
}

void GapPassage::mark_committed(Detection& detection, const hal::LocalizationFix& fix,
                                const AgentConfig& cfg) const {
  if (!gap_.latched || gap_.passed || !gap_.entered) return;
  const Point here{fix.x_m, fix.y_m};
  for (std::uint8_t k = 0; k < detection.gap_count; ++k) {
    Gap& g = detection.gaps[k];
    if (same_passage(gap_, to_world(g, here, fix.heading_rad), cfg)) g.committed = true;
  }
}

void mark_reported_passage(Detection& detection, Point reported, const hal::LocalizationFix& fix,
                           const AgentConfig& cfg) {
  const Point here{fix.x_m, fix.y_m};
  for (std::uint8_t k = 0; k < detection.gap_count; ++k) {
    Gap& g = detection.gaps[k];
    const WorldGap w = to_world(g, here, fix.heading_rad);
    GapTrack seen;
    seen.latched = true;
    seen.centre = w.centre;
    seen.axis = w.axis;
    seen.width_m = g.width_m;
    if (same_passage(seen, WorldGap{reported, w.axis}, cfg)) g.committed = true;
  }
}

void ReportedPassages::note(Point reported, const AgentConfig& cfg) {
  // One passage: the reported centre moves along the passage as the leader's looks narrow it
  // down, never by more than the passage's length (the match window along the axis).
  if (count > 0) {
    const Point last = centres[count - 1u];
    if (fm::hypot(reported.x - last.x, reported.y - last.y) < cfg.same_gap_along_m) {
      centres[count - 1u] = reported;
      return;
    }
  }
  if (count == kCapacity) {
    for (std::size_t i = 1; i < kCapacity; ++i) centres[i - 1u] = centres[i];
    --count;
    ++overwritten;
  }
  centres[count++] = reported;
}

void ReportedPassages::mark(Detection& detection, const hal::LocalizationFix& fix,
                            const AgentConfig& cfg) const {
  for (std::uint8_t i = 0; i < count; ++i) mark_reported_passage(detection, centres[i], fix, cfg);
}

void GapPassage::track_exit(const ReshapeDecision& decision, const Detection& detection,
                            const hal::LocalizationFix& fix) {
  if (exit_.known) return;
  const bool through = decision.reshape_case == can::ReshapeCase::Gap ? gap_.latched && gap_.passed
                                                                      : !detection.obs_flag;
  if (!through) return;
  exit_.known = true;
  exit_.point = {fix.x_m, fix.y_m};
  exit_.axis = gap_.latched ? gap_.axis : Point{fm::cos(fix.heading_rad), fm::sin(fix.heading_rad)};
}

Point GapPassage::velocity(const hal::LocalizationFix& fix, const AgentConfig& cfg,
                           Point& target) const {
  const Point here{fix.x_m, fix.y_m};
  const float along = dot({here.x - gap_.centre.x, here.y - gap_.centre.y}, gap_.axis);
  const float ahead = along + fm::max(cfg.gap_lookahead_m, 3.0f * cfg.cruise_speed_mps);
  target = {gap_.centre.x + gap_.axis.x * ahead, gap_.centre.y + gap_.axis.y * ahead};
  const Point dir = unit({target.x - here.x, target.y - here.y});
  return {dir.x * cfg.cruise_speed_mps, dir.y * cfg.cruise_speed_mps};
}

}  // namespace swarm::fw
