#include "pil/agent_config_codec.hpp"

namespace swarm::pil {
namespace {

// Counts the bytes a writer produces (the block's length) or hashes them (its digest).
class MeasureSink final : public ByteSink {
 public:
  bool write(const std::uint8_t* src, std::size_t n) override {
    count += n;
    digest = fnv1a64(src, n, digest);
    return true;
  }
  std::size_t count = 0;
  std::uint64_t digest = kFnv1a64Seed;
};

// Every field, in declaration order. A field added to AgentConfig must be added here and in
// read_fields() (tests/mcu/pil_replay_test.cpp guards the struct's size), and
// kAgentConfigVersion raised.
void write_fields(Writer& w, const fw::AgentConfig& c) {
  w.u8(c.id);
  w.u8(c.agent_count);
  w.u8(static_cast<std::uint8_t>(c.algorithm));
  w.f32(c.v.spacing_m);
  w.f32(c.v.v_angle_rad);
  w.u8(static_cast<std::uint8_t>(c.v.reference));
  w.f32(c.cruise_speed_mps);
  w.f32(c.max_speed_mps);
  w.f32(c.max_accel_mps2);
  w.u8(c.route_length);
  for (std::size_t i = 0; i < c.route_length && i < c.route.size(); ++i) {
    w.f32(c.route[i].x);
    w.f32(c.route[i].y);
  }
  w.f32(c.waypoint_radius_m);
  w.f32(c.fix_sigma_m);
  w.f32(c.fix_velocity_sigma_mps);
  w.f32(c.slot_gain_per_s);
  w.f32(c.separation_m);
  w.f32(c.separation_gain_per_s);
  w.f32(c.avoid_half_width_m);
  w.f32(c.gap_lookahead_m);
  w.f32(c.exit_margin_m);
  w.f32(c.safe_dist_m);
  w.f32(c.queue_spacing_m);
  w.f32(c.slot_tolerance_m);
  w.f32(c.detection_range_m);
  w.f32(c.obstacle_split_m);
  w.f32(c.same_gap_lateral_m);
  w.f32(c.same_gap_along_m);
  w.f32(c.neighbour_reach_m);
  w.f32(c.queue_arrived_m);
  w.f32(c.link_loss_hold_s);
  w.u16(c.state_period_ticks);
  w.u16(c.heartbeat_period_ticks);
  w.u16(c.offline_after_ticks);
  w.u16(c.state_stale_after_ticks);
  w.u32(c.registration_work_per_step);
  w.u8(c.slot_frames_per_tick);
  w.u8(c.slot_repeats);
}

bool read_fields(Reader& r, fw::AgentConfig& c) {
  c = fw::AgentConfig{};
  c.id = r.u8();
  c.agent_count = r.u8();
  const std::uint8_t algorithm = r.u8();
  if (algorithm > static_cast<std::uint8_t>(fw::Algorithm::SenseAvoid)) return false;
  c.algorithm = static_cast<fw::Algorithm>(algorithm);
  c.v.spacing_m = r.f32();
  c.v.v_angle_rad = r.f32();
  const std::uint8_t reference = r.u8();
  if (reference > static_cast<std::uint8_t>(fw::SlotReference::Chained)) return false;
  c.v.reference = static_cast<fw::SlotReference>(reference);
  c.cruise_speed_mps = r.f32();
  c.max_speed_mps = r.f32();
  c.max_accel_mps2 = r.f32();
  c.route_length = r.u8();
  if (c.route_length > c.route.size()) return false;
  for (std::size_t i = 0; i < c.route_length; ++i) {
    c.route[i].x = r.f32();
    c.route[i].y = r.f32();
  }
  c.waypoint_radius_m = r.f32();
  c.fix_sigma_m = r.f32();
  c.fix_velocity_sigma_mps = r.f32();
  c.slot_gain_per_s = r.f32();
  c.separation_m = r.f32();
  c.separation_gain_per_s = r.f32();
  c.avoid_half_width_m = r.f32();
  c.gap_lookahead_m = r.f32();
  c.exit_margin_m = r.f32();
  c.safe_dist_m = r.f32();
  c.queue_spacing_m = r.f32();
  c.slot_tolerance_m = r.f32();
  c.detection_range_m = r.f32();
  c.obstacle_split_m = r.f32();
  c.same_gap_lateral_m = r.f32();
  c.same_gap_along_m = r.f32();
  c.neighbour_reach_m = r.f32();
  c.queue_arrived_m = r.f32();
  c.link_loss_hold_s = r.f32();
  c.state_period_ticks = r.u16();
  c.heartbeat_period_ticks = r.u16();
  c.offline_after_ticks = r.u16();
  c.state_stale_after_ticks = r.u16();
  c.registration_work_per_step = r.u32();
  c.slot_frames_per_tick = r.u8();
  c.slot_repeats = r.u8();
  return r.ok() && c.id >= 1 && c.id <= c.agent_count;
}

std::uint16_t field_bytes(const fw::AgentConfig& c) {
  MeasureSink sink;
  Writer w(sink, nullptr, 0);
  write_fields(w, c);
  return static_cast<std::uint16_t>(sink.count);
}

}  // namespace

std::uint64_t fnv1a64(const std::uint8_t* bytes, std::size_t n, std::uint64_t seed) {
  std::uint64_t h = seed;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= bytes[i];
    h *= 0x100000001b3u;
  }
  return h;
}

void write_agent_config(Writer& w, const fw::AgentConfig& c) {
  w.u16(kAgentConfigVersion);
  w.u16(field_bytes(c));
  write_fields(w, c);
}

bool read_agent_config(Reader& r, fw::AgentConfig& c) {
  if (r.u16() != kAgentConfigVersion) return false;
  const std::uint16_t n = r.u16();
  const std::size_t start = r.offset();
  return read_fields(r, c) && r.offset() - start == n;
}

std::size_t agent_config_bytes(const fw::AgentConfig& c) {
  MeasureSink sink;
  Writer w(sink, nullptr, 0);
  write_agent_config(w, c);
  return sink.count;
}

std::uint64_t agent_config_digest(const fw::AgentConfig& c) {
  MeasureSink sink;
  Writer w(sink, nullptr, 0);
  write_agent_config(w, c);
  return sink.digest;
}

}  // namespace swarm::pil
