#include "pil/trace_format.hpp"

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

}  // namespace swarm::pil
