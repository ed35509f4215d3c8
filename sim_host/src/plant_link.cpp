#include "sim_host/plant_link.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "pil/byte_stream.hpp"

namespace swarm::sim::plant {
namespace {

namespace codec = ::swarm::pil;  // the byte codec and the tick record (pil/)

static_assert(std::is_trivially_copyable_v<fw::ControllerStatus>);
static_assert(std::is_trivially_copyable_v<fw::Diagnostics>);
static_assert(std::is_trivially_copyable_v<fw::SlotTable>);
static_assert(sizeof(float) == 4);

constexpr std::size_t kWireFrameBytes = codec::kFrameBytes;

// --- the byte codec: pil/byte_stream.hpp, straight into a growing body, in place from a span ---

class BodySink final : public codec::ByteSink {
 public:
  explicit BodySink(std::vector<std::uint8_t>& out) : out_(out) {}
  bool write(const std::uint8_t* src, std::size_t n) override {
    out_.insert(out_.end(), src, src + n);
    return true;
  }

 private:
  std::vector<std::uint8_t>& out_;
};

// A writer appending to `out` (capacity 0: no buffer, nothing to flush).
struct BodyWriter {
  explicit BodyWriter(std::vector<std::uint8_t>& out) : sink(out), w(sink, nullptr, 0) {}
  BodySink sink;
  codec::Writer w;
};

codec::Reader reader(std::span<const std::uint8_t> in) {
  return codec::Reader(in.data(), in.size());
}

// A structure as it is in memory (both ends are the same build: Hello checks the sizes);
// length 0 when omitted.
template <typename T>
void write_image(codec::Writer& w, const T& v, bool omit) {
  if (omit) {
    w.u16(0);
    return;
  }
  w.u16(static_cast<std::uint16_t>(sizeof(T)));
  w.bytes(reinterpret_cast<const std::uint8_t*>(&v), sizeof(T));
}

// Reads a block into v; `omitted` tells a zero-length block (v untouched).
template <typename T>
bool read_image(codec::Reader& r, T& v, bool& omitted) {
  const std::uint16_t len = r.u16();
  omitted = r.ok() && len == 0;
  if (omitted) return true;
  std::array<std::uint8_t, sizeof(T)> bytes{};
  if (len == sizeof(T)) r.bytes(bytes.data(), bytes.size());
  if (len != sizeof(T) || !r.ok()) {
    r.fail();
    return false;
  }
  std::memcpy(&v, bytes.data(), sizeof(T));
  return true;
}

void fragment(std::uint32_t can_id, Kind kind, hal::Tick tick, std::vector<std::uint8_t>& body,
              std::vector<PlantFrame>& out) {
  const std::uint32_t crc = crc32(body);
  BodyWriter(body).w.u32(crc);
  const std::size_t total = body.size();
  std::size_t offset = 0;
  std::uint16_t index = 0;
  do {
    const std::size_t n = std::min(kFragmentPayload, total - offset);
    PlantFrame f;
    f.id = can_id;
    std::vector<std::uint8_t> header;
    header.reserve(kHeaderBytes);
    BodyWriter hw(header);
    codec::Writer& w = hw.w;
    w.u32(tick);
    w.u8(static_cast<std::uint8_t>(kind));
    w.u8(kFormatVersion);
    w.u16(index);
    w.u32(static_cast<std::uint32_t>(total));
    std::memcpy(f.data.data(), header.data(), kHeaderBytes);
    std::memcpy(f.data.data() + kHeaderBytes, body.data() + offset, n);
    const std::size_t used = kHeaderBytes + n;
    // Valid CAN FD lengths above 8: 12, 16, 20, 24, 32, 48, 64.
    static constexpr std::uint8_t kLens[] = {12, 16, 20, 24, 32, 48, 64};
    f.len = 64;
    for (const std::uint8_t l : kLens) {
      if (used <= l) {
        f.len = l;
        break;
      }
    }
    out.push_back(f);
    offset += n;
    ++index;
  } while (offset < total);
}

}  // namespace

const char* to_string(EndReason r) {
  switch (r) {
    case EndReason::Complete:
      return "complete";
    case EndReason::Aborted:
      return "aborted";
    case EndReason::Lost:
      return "lost";
  }
  return "?";
}

Layout this_build_layout() {
  return {static_cast<std::uint16_t>(sizeof(fw::ControllerStatus)),
          static_cast<std::uint16_t>(sizeof(fw::Diagnostics)),
          static_cast<std::uint16_t>(sizeof(fw::SlotTable)),
          static_cast<std::uint16_t>(sizeof(fw::FrameSecurityReport))};
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::uint8_t b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void encode(const Hello& m, std::vector<PlantFrame>& out) {
  std::vector<std::uint8_t> body;
  BodyWriter bw(body);
  codec::Writer& w = bw.w;
  w.u8(m.node);
  w.u8(m.agent_count);
  w.u16(m.step_ms);
  w.u32(m.pid);
  w.u16(m.config_version);
  w.u64(m.config_digest);
  w.u16(m.layout.status);
  w.u16(m.layout.diagnostics);
  w.u16(m.layout.slots);
  w.u16(m.layout.security);
  w.u8(m.keyed ? 1 : 0);
  w.u32(m.key_check);
  fragment(hello_id(m.node), Kind::Hello, 0, body, out);
}

void encode(can::NodeId node, const pil::TickInputs& m, std::vector<PlantFrame>& out) {
  std::vector<std::uint8_t> body;
  body.reserve(128 + m.rx_count * kWireFrameBytes);
  BodyWriter bw(body);
  codec::write_inputs(bw.w, m);
  fragment(down_id(node), Kind::Tick, m.tick, body, out);
}

void encode(can::NodeId node, const End& m, std::vector<PlantFrame>& out) {
  std::vector<std::uint8_t> body;
  BodyWriter(body).w.u8(static_cast<std::uint8_t>(m.reason));
  fragment(down_id(node), Kind::End, m.tick, body, out);
}

void encode(can::NodeId node, const Done& m, std::vector<PlantFrame>& out) {
  std::vector<std::uint8_t> body;
  body.reserve(256 + m.outputs.tx_count * kWireFrameBytes);
  BodyWriter bw(body);
  codec::Writer& w = bw.w;
  codec::write_outputs(w, m.outputs);
  write_image(w, m.report.status, (m.unchanged & kSameStatus) != 0);
  write_image(w, m.report.diagnostics, (m.unchanged & kSameDiagnostics) != 0);
  write_image(w, m.report.slots, (m.unchanged & kSameSlots) != 0);
  write_image(w, m.report.security, (m.unchanged & kSameSecurity) != 0);
  fragment(done_id(node), Kind::Done, m.tick, body, out);
}

bool decode_body(Kind kind, hal::Tick tick, std::span<const std::uint8_t> body, Message& out,
                 std::string& error) {
  out.kind = kind;
  out.tick = tick;
  codec::Reader r = reader(body);
  switch (kind) {
    case Kind::Hello: {
      Hello& h = out.hello;
      h.node = r.u8();
      h.agent_count = r.u8();
      h.step_ms = r.u16();
      h.pid = r.u32();
      h.config_version = r.u16();
      h.config_digest = r.u64();
      h.layout.status = r.u16();
      h.layout.diagnostics = r.u16();
      h.layout.slots = r.u16();
      h.layout.security = r.u16();
      const std::uint8_t keyed = r.u8();
      if (keyed > 1) r.fail();
      h.keyed = keyed == 1;
      h.key_check = r.u32();
      break;
    }
    case Kind::Tick: {
      if (!codec::read_inputs(r, out.input)) {
        error = "tick input: malformed record";
        return false;
      }
      if (out.input.tick != tick) {
        error = "tick input: the record is of tick " + std::to_string(out.input.tick);
        return false;
      }
      break;
    }
    case Kind::End: {
      const std::uint8_t reason = r.u8();
      if (reason > static_cast<std::uint8_t>(EndReason::Lost)) r.fail();
      out.end = {tick, static_cast<EndReason>(reason)};
      break;
    }
    case Kind::Done: {
      Done& d = out.done;
      d.tick = tick;
      if (!codec::read_outputs(r, d.outputs)) {
        error = "done: malformed record";
        return false;
      }
      bool same_status = false, same_diag = false, same_slots = false, same_security = false;
      if (!read_image(r, d.report.status, same_status) ||
          !read_image(r, d.report.diagnostics, same_diag) ||
          !read_image(r, d.report.slots, same_slots) ||
          !read_image(r, d.report.security, same_security)) {
        error = "done: report blocks do not match this build (sizes differ)";
        return false;
      }
      d.unchanged = static_cast<std::uint8_t>(
          (same_status ? kSameStatus : 0) | (same_diag ? kSameDiagnostics : 0) |
          (same_slots ? kSameSlots : 0) | (same_security ? kSameSecurity : 0));
      break;
    }
    default:
      error = "unknown message kind " + std::to_string(static_cast<unsigned>(kind));
      return false;
  }
  if (!r.ok()) {
    error = "message too short or malformed";
    return false;
  }
  if (!r.at_end()) {
    error = "message longer than its fields";
    return false;
  }
  return true;
}

Reassembler::Result Reassembler::reject(const char* why) {
  active_ = false;
  bytes_.clear();
  ++rejected_;
  last_error_ = why;
  return Result::Rejected;
}

Reassembler::Result Reassembler::add(const PlantFrame& frame) {
  if (frame.len < kHeaderBytes || frame.len > kFrameBytes) return reject("fragment too short");
  codec::Reader h(frame.data.data(), kHeaderBytes);
  const hal::Tick tick = h.u32();
  const std::uint8_t kind = h.u8();
  const std::uint8_t version = h.u8();
  const std::uint16_t index = h.u16();
  const std::uint32_t total = h.u32();
  if (version != kFormatVersion) return reject("unknown format version");
  if (kind < static_cast<std::uint8_t>(Kind::Hello) || kind > static_cast<std::uint8_t>(Kind::Done))
    return reject("unknown message kind");
  if (total < 4 || total > kMaxMessageBytes) return reject("bad message length");
  if (index == 0) {
    if (active_) {
      ++rejected_;  // the previous message never completed
      last_error_ = "message cut short by the next one";
    }
    active_ = true;
    bytes_.clear();
    expected_len_ = total;
    next_index_ = 0;
    tick_ = tick;
    kind_ = static_cast<Kind>(kind);
  } else if (!active_ || index != next_index_ || tick != tick_ || total != expected_len_ ||
             static_cast<Kind>(kind) != kind_) {
    return reject("fragment out of sequence");
  }
  const std::size_t n = std::min<std::size_t>(kFragmentPayload, expected_len_ - bytes_.size());
  if (kHeaderBytes + n > frame.len) return reject("fragment shorter than its share");
  bytes_.insert(bytes_.end(), frame.data.begin() + kHeaderBytes,
                frame.data.begin() + static_cast<std::ptrdiff_t>(kHeaderBytes + n));
  ++next_index_;
  if (bytes_.size() < expected_len_) return Result::Incomplete;

  active_ = false;
  const std::span<const std::uint8_t> all(bytes_);
  const std::span<const std::uint8_t> body = all.first(all.size() - 4);
  codec::Reader c = reader(all.last(4));
  if (c.u32() != crc32(body)) return reject("CRC mismatch");
  std::string error;
  if (!decode_body(kind_, tick_, body, message_, error)) {
    reject("malformed body");
    last_error_ += ": " + error;
    return Result::Rejected;
  }
  ++completed_;
  return Result::Complete;
}

}  // namespace swarm::sim::plant
