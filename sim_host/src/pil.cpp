#include "sim_host/pil.hpp"

#include <bit>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "can_protocol/messages.hpp"
#include "hal/sim/sim_can_port.hpp"
#include "pil/pil_runner.hpp"
#include "pil/sim_hal_record.hpp"

namespace swarm::sim::pil {

namespace replay = ::swarm::pil;

// --- byte streams ----------------------------------------------------------------------------

std::size_t MemorySource::read_some(std::uint8_t* dst, std::size_t max) {
  const std::size_t n = std::min(max, bytes_.size() - pos_);
  std::memcpy(dst, bytes_.data() + pos_, n);
  pos_ += n;
  return n;
}

FileSink::FileSink(const std::string& path) : f_(std::fopen(path.c_str(), "wb")) {
  if (f_ == nullptr)
    throw std::runtime_error(path + ": cannot create (" + std::strerror(errno) + ")");
}
FileSink::~FileSink() {
  if (f_ != nullptr) std::fclose(f_);
}
bool FileSink::write(const std::uint8_t* src, std::size_t n) {
  ok_ = ok_ && f_ != nullptr && std::fwrite(src, 1, n, f_) == n;
  return ok_;
}
bool FileSink::close() {
  if (f_ != nullptr) {
    ok_ = std::fclose(f_) == 0 && ok_;
    f_ = nullptr;
  }
  return ok_;
}

FileSource::FileSource(const std::string& path) : f_(std::fopen(path.c_str(), "rb")) {
  if (f_ == nullptr)
    throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
}
FileSource::~FileSource() {
  if (f_ != nullptr) std::fclose(f_);
}
std::size_t FileSource::read_some(std::uint8_t* dst, std::size_t max) {
  return std::fread(dst, 1, max, f_);
}

// --- recording -------------------------------------------------------------------------------

TraceRecorder::TraceRecorder(const Simulation& sim, std::size_t agent_index, replay::ByteSink& sink)
    : index_(agent_index),
      writer_(sink, buf_, sizeof buf_),
      in_(std::make_unique<replay::TickInputs>()),
      out_(std::make_unique<replay::TickOutputs>()) {
  if (agent_index >= sim.agents()) {
    throw std::runtime_error("pil: agent " + std::to_string(agent_index + 1) +
                             " not in a swarm of " + std::to_string(sim.agents()));
  }
  const std::uint64_t remaining = sim.total_ticks() - sim.tick();
  if (remaining > 0xFFFFFFFFu) throw std::runtime_error("pil: run too long for a trace");
  announced_ = static_cast<std::uint32_t>(remaining);
  replay::TraceHeader h;
  h.tick_period_us = sim.node_hal(agent_index).clock.tick_period_us();
  h.tick_count = announced_;
  h.host_max_agents = static_cast<std::uint8_t>(fw::kMaxAgents);
  write_trace_header(writer_, h, sim.controller(agent_index).config());
}

void TraceRecorder::before_step(const Simulation& sim) {
  const hal::sim::SimHal& h = sim.node_hal(index_);
  replay::inputs_from(h, *in_);  // rx trimmed to what was taken, after the step
  tx_before_.clear();
  for (std::size_t k = 0; k < h.can.tx_depth(); ++k) tx_before_.push_back(h.can.tx_frame(k));
  commands_before_ = h.motion.commands();
}

void TraceRecorder::after_step(const Simulation& sim) {
  const hal::sim::SimHal& h = sim.node_hal(index_);
  replay::TickInputs& in = *in_;
  replay::TickOutputs& out = *out_;
  const hal::CanCounters c = h.can.counters();
  const std::uint32_t taken = c.rx_frames - in.counters.rx_frames;
  if (taken > in.rx_count) throw std::runtime_error("pil: controller took more frames than queued");
  in.rx_count = static_cast<std::uint16_t>(taken);

  out = replay::TickOutputs{};
  out.rx_taken = in.rx_count;
  const std::uint32_t commands = h.motion.commands() - commands_before_;
  out.motion_commands = static_cast<std::uint8_t>(std::min<std::uint32_t>(commands, 255u));
  out.setpoint = h.motion.setpoint();
  std::size_t old = 0;
  for (std::size_t k = 0; k < h.can.tx_depth(); ++k) {
    const can::WireFrame& f = h.can.tx_frame(k);
    if (old < tx_before_.size() && f == tx_before_[old]) {
      ++old;
      continue;
    }
    out.tx[out.tx_count++] = f;
  }
  const std::uint32_t accepted = c.tx_frames - in.counters.tx_frames;
  if (old != tx_before_.size() || accepted != out.tx_count) {
    throw std::runtime_error("pil: transmit queue of agent " + std::to_string(index_ + 1) +
                             " changed other than by the step's sends at tick " +
                             std::to_string(in.tick));
  }
  out.tx_refused = static_cast<std::uint16_t>(c.tx_dropped - in.counters.tx_dropped);

  write_inputs(writer_, in);
  write_outputs(writer_, out);
  ++ticks_;
  rx_total_ += in.rx_count;
  tx_total_ += out.tx_count;
}

bool TraceRecorder::finish() {
  if (ticks_ != announced_) {
    throw std::runtime_error("pil: trace announced " + std::to_string(announced_) +
                             " ticks, recorded " + std::to_string(ticks_));
  }
  return writer_.flush();
}

std::uint64_t record_scenario(const Scenario& scenario, const std::vector<std::uint8_t>& agent_ids,
                              const std::vector<replay::ByteSink*>& sinks) {
  if (agent_ids.size() != sinks.size()) throw std::invalid_argument("pil: one sink per agent");
  Simulation sim(scenario, {});
  std::vector<std::unique_ptr<TraceRecorder>> recorders;
  for (std::size_t k = 0; k < agent_ids.size(); ++k) {
    if (agent_ids[k] < 1) throw std::runtime_error("pil: agent IDs start at 1");
    recorders.push_back(std::make_unique<TraceRecorder>(sim, agent_ids[k] - 1u, *sinks[k]));
  }
  std::vector<DeliveredFrame> delivered;
  while (!sim.finished()) {
    delivered.clear();
    sim.prepare_tick();
    for (auto& r : recorders) r->before_step(sim);
    sim.step_controllers();
    for (auto& r : recorders) r->after_step(sim);
    sim.finish_tick(delivered);
  }
  for (auto& r : recorders) {
    if (!r->finish()) throw std::runtime_error("pil: trace could not be written");
  }
  return sim.tick();
}

// --- reading ---------------------------------------------------------------------------------

namespace {

[[noreturn]] void bad(const std::string& name, const replay::Reader& r, const std::string& what) {
  throw std::runtime_error(name + ": " + what + " (at byte " + std::to_string(r.offset()) + ")");
}

}  // namespace

TraceFile read_trace(replay::ByteSource& source, const std::string& name) {
  std::vector<std::uint8_t> buf(1 << 16);
  replay::Reader r(source, buf.data(), buf.size());
  TraceFile t;
  if (!read_trace_header(r, t.header, t.config))
    bad(name, r, "not a PIL trace of format version " + std::to_string(replay::kFormatVersion));
  auto in = std::make_unique<replay::TickInputs>();
  t.ticks.reserve(t.header.tick_count);
  t.outputs.reserve(t.header.tick_count);
  for (std::uint32_t k = 0; k < t.header.tick_count; ++k) {
    replay::TickOutputs out;
    if (!read_inputs(r, *in) || !read_outputs(r, out)) {
      bad(name, r,
          "tick record " + std::to_string(k) + " of " + std::to_string(t.header.tick_count) +
              " is truncated or malformed");
    }
    t.ticks.push_back(in->tick);
    t.outputs.push_back(out);
    t.rx_frames += in->rx_count;
  }
  if (!r.at_end()) bad(name, r, "bytes after the last tick record");
  return t;
}

TraceFile read_trace_file(const std::string& path) {
  FileSource f(path);
  return read_trace(f, path);
}

ResultFile read_result(replay::ByteSource& source, const std::string& name) {
  // The trailer (fixed size, last) says how many records precede it.
  std::vector<std::uint8_t> all;
  {
    std::vector<std::uint8_t> chunk(1 << 16);
    while (const std::size_t n = source.read_some(chunk.data(), chunk.size())) {
      all.insert(all.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
    }
  }
  constexpr std::size_t kTrailerBytes = 4 * 5 + 1;
  ResultFile res;
  std::vector<std::uint8_t> buf(1 << 16);
  MemorySource whole(all);
  replay::Reader r(whole, buf.data(), buf.size());
  if (!read_result_header(r, res.header)) {
    bad(name, r, "not a PIL result of format version " + std::to_string(replay::kFormatVersion));
  }
  if (all.size() < r.offset() + kTrailerBytes) bad(name, r, "no trailer: the image did not finish");
  const std::vector<std::uint8_t> tail(all.end() - kTrailerBytes, all.end());
  MemorySource ts(tail);
  std::uint8_t tb[64];
  replay::Reader tr(ts, tb, sizeof tb);
  if (!read_result_trailer(tr, res.trailer)) bad(name, r, "malformed trailer");
  for (std::uint32_t k = 0; k < res.trailer.ticks; ++k) {
    hal::Tick tick = 0;
    replay::TickOutputs out;
    std::uint32_t counts = 0;
    if (!read_result_record(r, tick, out, counts)) {
      bad(name, r, "result record " + std::to_string(k) + " is malformed");
    }
    res.ticks.push_back(tick);
    res.outputs.push_back(out);
    res.step_counts.push_back(counts);
  }
  if (r.offset() + kTrailerBytes != all.size()) bad(name, r, "records and trailer do not add up");
  return res;
}

ResultFile read_result_file(const std::string& path) {
  FileSource f(path);
  return read_result(f, path);
}

// --- comparing -------------------------------------------------------------------------------

namespace {

std::string hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

std::string float_text(float v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g (%s)", static_cast<double>(v),
                hex32(std::bit_cast<std::uint32_t>(v)).c_str());
  return b;
}

}  // namespace

std::optional<Difference> first_difference(const replay::TickOutputs& e,
                                           const replay::TickOutputs& a) {
  auto num = [](std::uint64_t v) { return std::to_string(v); };
  if (e.rx_taken != a.rx_taken) return Difference{"rx_taken", num(e.rx_taken), num(a.rx_taken)};
  if (e.motion_commands != a.motion_commands) {
    return Difference{"motion_commands", num(e.motion_commands), num(a.motion_commands)};
  }
  const std::pair<const char*, float> fe[] = {{"setpoint.vx_mps", e.setpoint.vx_mps},
                                              {"setpoint.vy_mps", e.setpoint.vy_mps},
                                              {"setpoint.heading_rad", e.setpoint.heading_rad}};
  const float fa[] = {a.setpoint.vx_mps, a.setpoint.vy_mps, a.setpoint.heading_rad};
  for (std::size_t i = 0; i < 3; ++i) {
    if (std::bit_cast<std::uint32_t>(fe[i].second) != std::bit_cast<std::uint32_t>(fa[i])) {
      return Difference{fe[i].first, float_text(fe[i].second), float_text(fa[i])};
    }
  }
  const std::size_t n = std::min(e.tx_count, a.tx_count);
  for (std::size_t i = 0; i < n; ++i) {
    const can::WireFrame& x = e.tx[i];
    const can::WireFrame& y = a.tx[i];
    const std::string at = "tx[" + std::to_string(i) + "]";
    if (x.id != y.id) return Difference{at + ".id", hex32(x.id), hex32(y.id)};
    if (x.fd != y.fd) return Difference{at + ".fd", num(x.fd), num(y.fd)};
    if (x.len != y.len) return Difference{at + ".dlc", num(x.len), num(y.len)};
    if (x.extended != y.extended) {
      return Difference{at + ".extended", num(x.extended), num(y.extended)};
    }
    for (std::size_t b = 0; b < x.data.size(); ++b) {
      if (x.data[b] != y.data[b]) {
        return Difference{at + ".data[" + std::to_string(b) + "]", num(x.data[b]), num(y.data[b])};
      }
    }
  }
  if (e.tx_count != a.tx_count) return Difference{"tx_count", num(e.tx_count), num(a.tx_count)};
  if (e.tx_refused != a.tx_refused) {
    return Difference{"tx_refused", num(e.tx_refused), num(a.tx_refused)};
  }
  return std::nullopt;
}

Comparison compare(const TraceFile& trace, const ResultFile& result) {
  Comparison c;
  if (result.header.agent_id != trace.config.id) {
    c.problem = "result is of agent " + std::to_string(result.header.agent_id) +
                ", trace of agent " + std::to_string(trace.config.id);
    return c;
  }
  if (result.header.config_digest != replay::agent_config_digest(trace.config)) {
    c.problem =
        "the result's controller was built from another configuration than the trace's "
        "(AgentConfig digests differ)";
    return c;
  }
  if (result.trailer.status != replay::RunStatus::Ok) {
    c.problem = "the replay stopped with status " +
                std::to_string(static_cast<int>(result.trailer.status)) + " after " +
                std::to_string(result.trailer.ticks) + " ticks";
  } else if (result.outputs.size() != trace.outputs.size()) {
    c.problem = "result has " + std::to_string(result.outputs.size()) + " ticks, trace " +
                std::to_string(trace.outputs.size());
  }
  const std::size_t n = std::min(result.outputs.size(), trace.outputs.size());
  for (std::size_t k = 0; k < n; ++k) {
    if (result.ticks[k] != trace.ticks[k]) {
      c.problem = "record " + std::to_string(k) + " is tick " + std::to_string(result.ticks[k]) +
                  " in the result, " + std::to_string(trace.ticks[k]) + " in the trace";
      return c;
    }
    ++c.compared;
    const auto d = first_difference(trace.outputs[k], result.outputs[k]);
    if (!d) continue;
    if (c.differing++ == 0) {
      c.first_index = k;
      c.first_tick = trace.ticks[k];
      c.first = *d;
    }
  }
  return c;
}

std::string describe(const Comparison& c) {
  std::string s;
  if (!c.problem.empty()) s += c.problem + "\n";
  s += std::to_string(c.compared) + " ticks compared, " + std::to_string(c.differing) + " differ";
  if (c.first_index) {
    s += "\nfirst difference at tick " + std::to_string(c.first_tick) + " (record " +
         std::to_string(*c.first_index) + "): " + c.first.field + ": expected " + c.first.expected +
         ", image " + c.first.actual;
  }
  return s;
}

std::vector<ModeSpan> mode_spans(const TraceFile& trace) {
  std::vector<ModeSpan> spans;
  for (std::size_t k = 0; k < trace.outputs.size(); ++k) {
    const replay::TickOutputs& o = trace.outputs[k];
    for (std::size_t i = 0; i < o.tx_count; ++i) {
      can::Message m;
      can::Frame block = o.tx[i].classic();  // a secured frame's first 8 bytes are the block
      block.dlc = o.tx[i].fd ? can::kMaxDlc : block.dlc;
      if (can::decode(block, m) != can::Status::Ok || m.type != can::MessageType::AgentMotion) {
        continue;
      }
      if (spans.empty() || spans.back().mode != m.motion.mode) {
        spans.push_back({m.motion.mode, trace.ticks[k], trace.ticks[k]});
      } else {
        spans.back().last = trace.ticks[k];
      }
    }
  }
  return spans;
}

namespace {
const char* mode_name(can::Mode m) {
  for (const auto& v : can::kModeNames) {
    if (v.value == static_cast<std::int64_t>(m)) return v.name;
  }
  return "?";
}
}  // namespace

std::string describe(const std::vector<ModeSpan>& spans) {
  std::string s;
  for (const ModeSpan& m : spans) {
    if (!s.empty()) s += ", ";
    s += std::string(mode_name(m.mode)) + " " + std::to_string(m.first) + ".." +
         std::to_string(m.last);
  }
  return s.empty() ? "(no AgentMotion sent)" : s;
}

bool has_sequence(const std::vector<ModeSpan>& spans, const std::vector<std::string>& names) {
  std::size_t k = 0;
  for (const ModeSpan& m : spans) {
    if (k < names.size() && names[k] == mode_name(m.mode)) ++k;
  }
  return k == names.size();
}

// --- replay on the host ----------------------------------------------------------------------

namespace {

class HostPlatform final : public replay::Platform {
 public:
  void begin_step() override {}
  std::uint32_t end_step() override { return 0; }
  std::uint32_t meter_hz() const override { return 0; }
  std::uint32_t stack_used_bytes() const override { return 0; }
};

}  // namespace

ResultFile replay_on_host(const std::vector<std::uint8_t>& trace_bytes) {
  MemorySource source(trace_bytes);
  MemorySink sink;
  HostPlatform platform;
  auto runner = std::make_unique<replay::PilRunner>();
  auto storage = std::make_unique<replay::ControllerStorage>();
  runner->run(source, sink, platform, *storage);
  MemorySource result(sink.bytes);
  return read_result(result, "host replay");
}

}  // namespace swarm::sim::pil
