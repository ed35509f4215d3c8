#include "pil/trace_format.hpp"

#include <bit>

#include "firmware/capacities.hpp"

namespace swarm::pil {
namespace {

void write_magic(Writer& w, const std::array<std::uint8_t, 8>& magic) {
  w.bytes(magic.data(), magic.size());
}

bool read_magic(Reader& r, const std::array<std::uint8_t, 8>& magic) {
  std::array<std::uint8_t, 8> got{};
  r.bytes(got.data(), got.size());
  return r.ok() && got == magic;
}

bool same_bits(float a, float b) {
  return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b);
}

void write_fix(Writer& w, const hal::LocalizationFix& f) {
  w.f32(f.x_m);
  w.f32(f.y_m);
  w.f32(f.vx_mps);
  w.f32(f.vy_mps);
  w.f32(f.heading_rad);
  w.flag(f.valid);
}

void read_fix(Reader& r, hal::LocalizationFix& f) {
  f.x_m = r.f32();
  f.y_m = r.f32();
  f.vx_mps = r.f32();
  f.vy_mps = r.f32();
  f.heading_rad = r.f32();
  f.valid = r.flag();
}

void write_counters(Writer& w, const hal::CanCounters& c) {
  w.u32(c.tx_frames);
  w.u32(c.rx_frames);
  w.u32(c.tx_dropped);
  w.u32(c.rx_dropped);
  w.u32(c.bus_errors);
}

void read_counters(Reader& r, hal::CanCounters& c) {
  c.tx_frames = r.u32();
  c.rx_frames = r.u32();
  c.tx_dropped = r.u32();
  c.rx_dropped = r.u32();
  c.bus_errors = r.u32();
}

}  // namespace

// --- trace ------------------------------------------------------------------------------------

void write_trace_header(Writer& w, const TraceHeader& h, const fw::AgentConfig& c) {
  write_magic(w, kTraceMagic);
  w.u16(kFormatVersion);
  w.u32(h.tick_period_us);
  w.u32(h.tick_count);
  w.u16(h.range_beams);
  w.u8(h.host_max_agents);
  write_agent_config(w, c);
}

bool read_trace_header(Reader& r, TraceHeader& h, fw::AgentConfig& c) {
  if (!read_magic(r, kTraceMagic)) return false;
  if (r.u16() != kFormatVersion) return false;
  h.tick_period_us = r.u32();
  h.tick_count = r.u32();
  h.range_beams = r.u16();
  h.host_max_agents = r.u8();
  if (!read_agent_config(r, c)) return false;
  return r.ok() && h.tick_period_us > 0;
}

bool supported(const TraceHeader& h, const fw::AgentConfig& c) {
  return h.range_beams == hal::kRangeBeams && c.agent_count <= fw::kMaxAgents &&
         c.route_length <= fw::kMaxWaypoints;
}

void write_frame(Writer& w, const can::Frame& f) {
  w.u32(f.id);
  w.u8(f.dlc);
  w.flag(f.extended);
  w.bytes(f.data.data(), f.data.size());
}

bool read_frame(Reader& r, can::Frame& f) {
  f.id = r.u32();
  f.dlc = r.u8();
  f.extended = r.flag();
  r.bytes(f.data.data(), f.data.size());
  return r.ok() && f.dlc <= can::kMaxDlc;
}

void write_inputs(Writer& w, const TickInputs& in) {
  w.u32(in.tick);
  write_fix(w, in.fix);
  w.f32(in.scan.max_range_m);
  w.flag(in.scan.valid);
  for (float b : in.scan.range_m) w.f32(b);
  write_counters(w, in.counters);
  w.u8(in.tx_free);
  w.u16(in.rx_count);
  for (std::size_t i = 0; i < in.rx_count && i < in.rx.size(); ++i) write_frame(w, in.rx[i]);
}

bool read_inputs(Reader& r, TickInputs& in) {
  in.tick = r.u32();
  read_fix(r, in.fix);
  in.scan.max_range_m = r.f32();
  in.scan.valid = r.flag();
  for (float& b : in.scan.range_m) b = r.f32();
  read_counters(r, in.counters);
  in.tx_free = r.u8();
  in.rx_count = r.u16();
  if (in.rx_count > in.rx.size() || in.tx_free > kMaxTxFramesPerTick) return false;
  for (std::size_t i = 0; i < in.rx_count; ++i) {
    if (!read_frame(r, in.rx[i])) return false;
  }
  return r.ok();
}

void write_outputs(Writer& w, const TickOutputs& out) {
  w.u8(out.motion_commands);
  w.f32(out.setpoint.vx_mps);
  w.f32(out.setpoint.vy_mps);
  w.f32(out.setpoint.heading_rad);
  w.u16(out.tx_count);
  for (std::size_t i = 0; i < out.tx_count && i < out.tx.size(); ++i) write_frame(w, out.tx[i]);
  w.u16(out.tx_refused);
}

bool read_outputs(Reader& r, TickOutputs& out) {
  out.motion_commands = r.u8();
  out.setpoint.vx_mps = r.f32();
  out.setpoint.vy_mps = r.f32();
  out.setpoint.heading_rad = r.f32();
  out.tx_count = r.u16();
  if (out.tx_count > out.tx.size()) return false;
  for (std::size_t i = 0; i < out.tx_count; ++i) {
    if (!read_frame(r, out.tx[i])) return false;
  }
  out.tx_refused = r.u16();
  return r.ok();
}

// --- result -----------------------------------------------------------------------------------

void write_result_header(Writer& w, const ResultHeader& h) {
  write_magic(w, kResultMagic);
  w.u16(kFormatVersion);
  w.u8(h.agent_id);
  w.u64(h.config_digest);
  w.u32(h.tick_count);
  w.u32(h.tick_period_us);
  w.u32(h.meter_hz);
}

bool read_result_header(Reader& r, ResultHeader& h) {
  if (!read_magic(r, kResultMagic)) return false;
  if (r.u16() != kFormatVersion) return false;
  h.agent_id = r.u8();
  h.config_digest = r.u64();
  h.tick_count = r.u32();
  h.tick_period_us = r.u32();
  h.meter_hz = r.u32();
  return r.ok();
}

void write_result_record(Writer& w, hal::Tick tick, const TickOutputs& out,
                         std::uint32_t step_counts) {
  w.u32(tick);
  write_outputs(w, out);
  w.u32(step_counts);
}

bool read_result_record(Reader& r, hal::Tick& tick, TickOutputs& out, std::uint32_t& step_counts) {
  tick = r.u32();
  if (!read_outputs(r, out)) return false;
  step_counts = r.u32();
  return r.ok();
}

void write_result_trailer(Writer& w, const ResultTrailer& t) {
  w.u32(t.ticks);
  w.u32(t.max_step_counts);
  w.u32(t.stack_used_bytes);
  w.u32(t.mismatched_ticks);
  w.u32(t.first_mismatch_tick);
  w.u8(static_cast<std::uint8_t>(t.status));
}

bool read_result_trailer(Reader& r, ResultTrailer& t) {
  t.ticks = r.u32();
  t.max_step_counts = r.u32();
  t.stack_used_bytes = r.u32();
  t.mismatched_ticks = r.u32();
  t.first_mismatch_tick = r.u32();
  const std::uint8_t status = r.u8();
  if (status > static_cast<std::uint8_t>(RunStatus::WriteFailed)) return false;
  t.status = static_cast<RunStatus>(status);
  return r.ok();
}

bool same_outputs(const TickOutputs& a, const TickOutputs& b) {
  if (a.motion_commands != b.motion_commands || a.tx_count != b.tx_count ||
      a.tx_refused != b.tx_refused || !same_bits(a.setpoint.vx_mps, b.setpoint.vx_mps) ||
      !same_bits(a.setpoint.vy_mps, b.setpoint.vy_mps) ||
      !same_bits(a.setpoint.heading_rad, b.setpoint.heading_rad)) {
    return false;
  }
  for (std::size_t i = 0; i < a.tx_count && i < a.tx.size(); ++i) {
    if (!(a.tx[i] == b.tx[i])) return false;
  }
  return true;
}

}  // namespace swarm::pil
