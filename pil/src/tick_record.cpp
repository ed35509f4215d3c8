#include "pil/tick_record.hpp"

#include <bit>

namespace swarm::pil {
namespace {

constexpr std::uint32_t kExtendedBit = 0x80000000u;
constexpr std::uint32_t kFdBit = 0x40000000u;
constexpr std::uint32_t kIdMask = 0x1FFFFFFFu;
constexpr std::uint16_t kRunBit = 0x8000u;
constexpr std::size_t kMaxToken = 0x7FFFu;

bool same_bits(float a, float b) {
  return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b);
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

void write_frame(Writer& w, const can::WireFrame& f) {
  w.u32((f.id & kIdMask) | (f.extended ? kExtendedBit : 0u) | (f.fd ? kFdBit : 0u));
  w.u8(f.len);
  // Classic: all 8 data bytes, as before CAN FD; CAN FD: its length.
  w.bytes(f.data.data(),
          f.fd ? (f.len > can::kMaxFdBytes ? can::kMaxFdBytes : f.len) : can::kMaxDlc);
}

bool read_frame(Reader& r, can::WireFrame& f) {
  const std::uint32_t id = r.u32();
  f = can::WireFrame{};
  f.extended = (id & kExtendedBit) != 0;
  f.fd = (id & kFdBit) != 0;
  f.id = id & kIdMask;
  f.len = r.u8();
  if (id & ~(kIdMask | kExtendedBit | kFdBit) || f.len > (f.fd ? can::kMaxFdBytes : can::kMaxDlc)) {
    r.fail();
    return false;
  }
  r.bytes(f.data.data(), f.fd ? f.len : can::kMaxDlc);
  return r.ok();
}

void write_beams(Writer& w, std::span<const float> beams) {
  const auto same = [&](std::size_t a, std::size_t b) { return same_bits(beams[a], beams[b]); };
  std::size_t i = 0;
  const std::size_t n = beams.size();
  while (i < n) {
    std::size_t run = 1;
    while (i + run < n && run < kMaxToken && same(i, i + run)) ++run;
    if (run >= 3) {
      w.u16(static_cast<std::uint16_t>(kRunBit | run));
      w.f32(beams[i]);
      i += run;
      continue;
    }
    // Literal: up to the next run of three.
    std::size_t lit = 0;
    while (i + lit < n && lit < kMaxToken) {
      const std::size_t j = i + lit;
      if (j + 2 < n && same(j, j + 1) && same(j, j + 2)) break;
      ++lit;
    }
    w.u16(static_cast<std::uint16_t>(lit));
    for (std::size_t k = 0; k < lit; ++k) w.f32(beams[i + k]);
    i += lit;
  }
}

bool read_beams(Reader& r, std::span<float> beams) {
  std::size_t i = 0;
  while (i < beams.size()) {
    const std::uint16_t token = r.u16();
    if (!r.ok()) return false;
    const std::size_t count = token & kMaxToken;
    if (count == 0 || count > beams.size() - i) {
      r.fail();
      return false;
    }
    if ((token & kRunBit) != 0) {
      const float v = r.f32();
      for (std::size_t k = 0; k < count; ++k) beams[i + k] = v;
    } else {
      for (std::size_t k = 0; k < count; ++k) beams[i + k] = r.f32();
    }
    if (!r.ok()) return false;
    i += count;
  }
  return true;
}

void write_inputs(Writer& w, const TickInputs& in) {
  w.u32(in.tick);
  w.f32(in.fix.x_m);
  w.f32(in.fix.y_m);
  w.f32(in.fix.vx_mps);
  w.f32(in.fix.vy_mps);
  w.f32(in.fix.heading_rad);
  w.flag(in.fix.valid);
  w.f32(in.scan.max_range_m);
  w.flag(in.scan.valid);
  w.u16(static_cast<std::uint16_t>(in.scan.range_m.size()));
  write_beams(w, in.scan.range_m);
  write_counters(w, in.counters);
  w.u8(in.tx_free);
  w.u16(in.rx_count);
  for (std::size_t i = 0; i < in.rx_count && i < in.rx.size(); ++i) write_frame(w, in.rx[i]);
}

bool read_inputs(Reader& r, TickInputs& in) {
  in.tick = r.u32();
  in.fix.x_m = r.f32();
  in.fix.y_m = r.f32();
  in.fix.vx_mps = r.f32();
  in.fix.vy_mps = r.f32();
  in.fix.heading_rad = r.f32();
  in.fix.valid = r.flag();
  in.scan.max_range_m = r.f32();
  in.scan.valid = r.flag();
  if (r.u16() != in.scan.range_m.size() || !r.ok()) return false;
  if (!read_beams(r, in.scan.range_m)) return false;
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
  w.u16(out.rx_taken);
  w.u8(out.motion_commands);
  w.f32(out.setpoint.vx_mps);
  w.f32(out.setpoint.vy_mps);
  w.f32(out.setpoint.heading_rad);
  w.u16(out.tx_count);
  for (std::size_t i = 0; i < out.tx_count && i < out.tx.size(); ++i) write_frame(w, out.tx[i]);
  w.u16(out.tx_refused);
}

bool read_outputs(Reader& r, TickOutputs& out) {
  out.rx_taken = r.u16();
  out.motion_commands = r.u8();
  out.setpoint.vx_mps = r.f32();
  out.setpoint.vy_mps = r.f32();
  out.setpoint.heading_rad = r.f32();
  out.tx_count = r.u16();
  if (out.tx_count > out.tx.size() || out.rx_taken > kMaxRxFramesPerTick) return false;
  for (std::size_t i = 0; i < out.tx_count; ++i) {
    if (!read_frame(r, out.tx[i])) return false;
  }
  out.tx_refused = r.u16();
  return r.ok();
}

bool same_outputs(const TickOutputs& a, const TickOutputs& b) {
  if (a.rx_taken != b.rx_taken || a.motion_commands != b.motion_commands ||
      a.tx_count != b.tx_count || a.tx_refused != b.tx_refused ||
      !same_bits(a.setpoint.vx_mps, b.setpoint.vx_mps) ||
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
