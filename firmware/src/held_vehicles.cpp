#include "firmware/held_vehicles.hpp"

#include "beam_geometry.hpp"
#include "firmware/fmath.hpp"

namespace swarm::fw {

float held_vehicle_radius_m(const AgentConfig& cfg) {
  return fm::max(cfg.separation_m + 1.0f - cfg.avoid_half_width_m, 0.5f);
}

namespace {

// One disc of radius r centred at `centre` (world) into the scan: each beam keeps the nearer
// of its return and the disc. A disc this agent is inside is left to the separation layer.
void draw_disc(hal::RangeScan& scan, const hal::LocalizationFix& fix, float ch, float sh,
               Point centre, float r) {
  const auto beams = static_cast<std::int32_t>(beams::kBeams);
  const float wx = centre.x - fix.x_m;
  const float wy = centre.y - fix.y_m;
  const Point c{ch * wx + sh * wy, -sh * wx + ch * wy};  // body frame
  const float d = fm::hypot(c.x, c.y);
  if (d <= r + 0.1f || d - r >= scan.max_range_m) return;
  // asin(r / d) <= (pi / 2) (r / d): the beams within that of the centre's bearing.
  const float half_deg = 90.0f * r / d + 1.0f;
  const float centre_deg = fm::atan2(c.y, c.x) * fm::kDegPerRad;
  const std::int32_t mid = fm::round_to_int((centre_deg - hal::kFirstBeamDeg) / hal::kBeamStepDeg);
  const std::int32_t span = fm::round_to_int(half_deg / hal::kBeamStepDeg) + 1;
  for (std::int32_t k = -span; k <= span; ++k) {
    const auto i = static_cast<std::size_t>(((mid + k) % beams + beams) % beams);
    const float b = beams::beam_bearing(i);
    const Point u{fm::cos(b), fm::sin(b)};
    const float t = u.x * c.x + u.y * c.y;
    const float p2 = d * d - t * t;
    if (t <= 0.0f || p2 >= r * r) continue;
    const float hit = t - fm::sqrt(r * r - p2);
    if (hit > 0.0f && hit < scan.range_m[i]) scan.range_m[i] = hit;
  }
}

}  // namespace

std::uint8_t draw_held_vehicles(hal::RangeScan& scan, const hal::LocalizationFix& fix,
                                const NeighbourTable& table, const Membership& members,
                                can::NodeId self, const AgentConfig& cfg) {
  if (members.left() == 0 || !scan.valid || !fix.valid) return 0;
  const float r = held_vehicle_radius_m(cfg);
  const float ch = fm::cos(fix.heading_rad);
  const float sh = fm::sin(fix.heading_rad);
  std::uint8_t drawn = 0;
  for (std::uint8_t id = 1; id <= cfg.agent_count && id <= kMaxAgents; ++id) {
    Point a;
    Point b;
    if (id == self || members.member(id) ||
        !table.held_segment(id, cfg.link_loss_hold_s, cfg.max_accel_mps2, a, b)) {
      continue;
    }
    // Discs at most r apart along the segment (its length is bounded by the speed limit:
    // v (hold + v / 2a), about 6.3 m at 3 m/s and 1.5 m/s^2: 5 discs).
    const float len = fm::hypot(b.x - a.x, b.y - a.y);
    const std::int32_t gaps = fm::round_to_int(fm::min(len / r + 0.5f, 16.0f));
    for (std::int32_t j = 0; j <= gaps; ++j) {
      const float f = gaps > 0 ? static_cast<float>(j) / static_cast<float>(gaps) : 0.0f;
      draw_disc(scan, fix, ch, sh, {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)}, r);
    }
    ++drawn;
  }
  return drawn;
}

}  // namespace swarm::fw
