#include "sim_host/lockstep.hpp"

#include <algorithm>
#include <thread>

#include "can_protocol/messages.hpp"
#include "pil/agent_config_codec.hpp"
#include "pil/sim_hal_record.hpp"
#include "sim_host/agent_setup.hpp"
#include "sim_host/interrupt.hpp"

namespace swarm::sim {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

}  // namespace

// --- Pacer -----------------------------------------------------------------------------------

Pacer::Pacer(double factor, std::uint32_t step_ms)
    : factor_(factor), step_ms_(step_ms), start_(Clock::now()) {}

void Pacer::wait_for_tick(std::uint64_t tick) {
  if (factor_ <= 0.0) return;
  const double ms = static_cast<double>(tick) * static_cast<double>(step_ms_) / factor_;
  std::this_thread::sleep_until(start_ +
                                std::chrono::microseconds(static_cast<std::int64_t>(ms * 1000.0)));
}

// --- gateway ---------------------------------------------------------------------------------

nlohmann::json GatewayStats::json() const {
  return {{"mirrored_frames", mirrored},
          {"sync_frames", sync_frames},
          {"external_frames", external_frames},
          {"external_refused", external_refused},
          {"error_frames", error_frames},
          {"kernel_drops", kernel_drops},
          {"echoed_frames", echoed},
          {"write_retries", write_retries}};
}

std::string GatewayStats::summary(const std::string& iface) const {
  std::string s = iface + ": " + std::to_string(written()) + " frames written (" +
                  std::to_string(write_retries) + " waits for buffer space, none dropped), " +
                  std::to_string(echoed) + " looped back by the kernel";
  if (echoed >= written()) {
    return s +
           ": every frame reached the interface's readers (a reader that misses some "
           "drops them in its receive buffer: candump -d counts them; docs/HOSTED_NODES.md)";
  }
  const std::uint64_t missing = written() - echoed;
  if (kernel_drops > 0) {
    return s + "; " + std::to_string(missing) + " not heard back, " + std::to_string(kernel_drops) +
           " of the simulator's own received frames dropped by its receive buffer";
  }
  return s + "; " + std::to_string(missing) +
         " frames LOST IN THE KERNEL before reaching any reader (see OUT/live.json \"kernel\")";
}

bool GatewayPump::pump(Simulation& sim, const std::vector<DeliveredFrame>& delivered,
                       std::string& error) {
  out_.clear();
  for (const DeliveredFrame& d : delivered) {
    if (d.sender != kExternalSender) out_.push_back(d.frame);  // else it came from there
  }
  if (!out_.empty() && !gateway_.send(out_)) {
    error = gateway_.error();
    return false;
  }
  stats_.mirrored += out_.size();
  in_.clear();
  gateway_.receive(in_, max_in_);
  for (const can::WireFrame& f : in_) {
    if (sim.bus().inject(f)) {
      ++stats_.external_frames;
    } else {
      ++stats_.external_refused;
    }
  }
  // An error frame is seen by every controller on the bus.
  const hal::CanCounters c = gateway_.counters();
  for (; bus_errors_seen_ < c.bus_errors; ++bus_errors_seen_) {
    for (std::size_t i = 0; i < sim.agents(); ++i) sim.node_hal(i).can.count_bus_error();
    ++stats_.error_frames;
  }
  stats_.kernel_drops = c.rx_dropped;
  stats_.echoed = gateway_.echoed();
  stats_.write_retries = gateway_.write_retries();
  return true;
}

void GatewayPump::settle(int timeout_ms) {
  gateway_.settle(timeout_ms);
  stats_.kernel_drops = gateway_.counters().rx_dropped;
  stats_.echoed = gateway_.echoed();
  stats_.write_retries = gateway_.write_retries();
}

bool GatewayPump::sync(const can::Frame& frame, std::string& error) {
  const can::WireFrame wire = frame;
  if (!gateway_.send(std::span<const can::WireFrame>(&wire, 1))) {
    error = gateway_.error();
    return false;
  }
  ++stats_.sync_frames;
  stats_.write_retries = gateway_.write_retries();
  return true;
}

bool MirrorHooks::after_tick(Simulation& sim, const std::vector<DeliveredFrame>& delivered) {
  if (!pump_.pump(sim, delivered, error_)) return false;
  pacer_.wait_for_tick(sim.tick());
  return true;
}

// --- LockstepMaster --------------------------------------------------------------------------

LockstepMaster::LockstepMaster(const Scenario& scenario, NodeLink& link, BusGateway* gateway,
                               LockstepOptions options)
    : scenario_(scenario),
      link_(link),
      gateway_(gateway),
      options_(options),
      pacer_(options.realtime, scenario.step_ms),
      nodes_(scenario.agents),
      fates_(scenario.agents) {
  if (gateway_ != nullptr) pump_ = std::make_unique<GatewayPump>(*gateway_);
  if (scenario_.has_swarm_key) {
    can::AesKey key{};
    std::copy(scenario_.swarm_key.begin(), scenario_.swarm_key.end(), key.begin());
    key_check_ = hosted::key_check_value(&key);
    key.fill(0);
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    nodes_[i].config_digest = ::swarm::pil::agent_config_digest(agent_config(scenario_, i));
  }
}

bool LockstepMaster::fail(std::string message) {
  if (error_.empty()) error_ = std::move(message);
  return false;
}

std::size_t LockstepMaster::lost_nodes() const {
  return static_cast<std::size_t>(
      std::count_if(fates_.begin(), fates_.end(), [](const NodeFate& f) { return f.lost; }));
}

bool LockstepMaster::lose(std::size_t i, std::uint64_t tick, const std::string& why) {
  const std::string what = "node " + std::to_string(i + 1) + " " + why;
  if (!options_.allow_node_loss) return fail(what);
  NodeFate& f = fates_[i];
  f.lost = true;
  f.tick = tick;
  f.why = why;
  if (options_.log) options_.log(what + "; continuing without it (node loss allowed)");
  // Tell it to stop in case it is only slow.
  frames_.clear();
  plant::encode(static_cast<can::NodeId>(i + 1),
                plant::End{static_cast<hal::Tick>(tick), plant::EndReason::Lost}, frames_);
  link_.send(frames_);
  return true;
}

bool LockstepMaster::handshake() {
  const auto start = Clock::now();
  std::size_t seen = 0;
  std::vector<plant::PlantFrame> in;
  while (seen < nodes_.size()) {
    if (interrupt_requested()) return fail("interrupted while waiting for the nodes' Hello");
    const double left = options_.start_timeout_ms - ms_since(start);
    if (left <= 0) {
      std::string missing;
      for (std::size_t i = 0; i < nodes_.size(); ++i) {
        if (!nodes_[i].hello_seen) missing += (missing.empty() ? "" : ", ") + std::to_string(i + 1);
      }
      return fail("no Hello from node(s) " + missing + " within " +
                  std::to_string(options_.start_timeout_ms) +
                  " ms (are they running, on the same plant interface?)");
    }
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      std::string how;
      if (!nodes_[i].hello_seen && link_.exited(static_cast<can::NodeId>(i + 1), how)) {
        return fail("node " + std::to_string(i + 1) + " " + how + " before it said Hello");
      }
    }
    in.clear();
    link_.receive(in, static_cast<int>(std::min(left, 50.0)) + 1);
    for (const plant::PlantFrame& f : in) {
      const can::NodeId id = plant::node_of(f.id);
      if ((f.id & plant::kBaseMask) != plant::kHelloBase || id < 1 || id > nodes_.size()) {
        ++unexpected_frames_;
        continue;
      }
      NodeState& n = nodes_[id - 1u];
      if (n.hello.add(f) != plant::Reassembler::Result::Complete) continue;
      const plant::Hello& h = n.hello.message().hello;
      const std::string who = "node " + std::to_string(id) + " (pid " + std::to_string(h.pid) + ")";
      if (h.node != id) return fail(who + ": Hello names node " + std::to_string(h.node));
      if (n.hello_seen && h.pid != n.hello_msg.pid) {
        return fail("two processes claim node " + std::to_string(id) + " (pids " +
                    std::to_string(n.hello_msg.pid) + " and " + std::to_string(h.pid) + ")");
      }
      if (h.agent_count != scenario_.agents || h.step_ms != scenario_.step_ms) {
        return fail(who + " runs " + std::to_string(h.agent_count) + " agents at " +
                    std::to_string(h.step_ms) + " ms, the simulator " +
                    std::to_string(scenario_.agents) + " at " + std::to_string(scenario_.step_ms) +
                    " ms");
      }
      if (!(h.layout == plant::this_build_layout())) {
        return fail(who + " is another build (firmware structure sizes differ)");
      }
      if (h.config_version != ::swarm::pil::kAgentConfigVersion) {
        return fail(who + " is another build (AgentConfig block version " +
                    std::to_string(h.config_version) + ", the simulator's " +
                    std::to_string(::swarm::pil::kAgentConfigVersion) + ")");
      }
      if (h.config_digest != n.config_digest) {
        return fail(who +
                    " has another configuration (its AgentConfig differs from the simulator's "
                    "for this agent: scenario file, overrides or defaults differ)");
      }
      // Compared by check value: a node with another key would seal frames its peers reject,
      // and a classic node in a keyed swarm would be refused by all of them.
      if (h.keyed != scenario_.has_swarm_key) {
        return fail(who + (h.keyed ? " secures its frames with a swarm key; the scenario has none"
                                   : " has no swarm key; the scenario secures its frames "
                                     "([security] key_file): start it with --key-file or the "
                                     "scenario's key"));
      }
      if (h.keyed && h.key_check != key_check_) {
        return fail(who + " holds another swarm key than the scenario (their check values differ)");
      }
      if (!n.hello_seen) ++seen;
      n.hello_seen = true;
      n.hello_msg = h;
    }
  }
  return true;
}

bool LockstepMaster::send_inputs(Simulation& sim) {
  const std::uint64_t k = sim.tick();
  frames_.clear();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    NodeState& n = nodes_[i];
    n.answered = false;
    hal::sim::SimHal& hal = sim.node_hal(i);
    if (fates_[i].lost) {
      // A lost node's vehicle hovers where it is, facing as it last did; its port is drained
      // so that it does not count drops for a receiver that no longer exists.
      hal.motion.command({0.0f, 0.0f, n.hover_heading});
      can::WireFrame f;
      while (hal.can.receive(f)) {
      }
      continue;
    }
    ::swarm::pil::inputs_from(hal, *inputs_);
    plant::encode(static_cast<can::NodeId>(i + 1), *inputs_, frames_);
  }
  // Every node's inputs in one go, then SYNC: a node that wakes on SYNC finds them waiting.
  if (!frames_.empty() && !link_.send(frames_)) return fail("plant link: " + link_.error());
  can::Frame sync;
  can::encode(
      can::Sync{static_cast<std::uint32_t>(k), static_cast<std::uint8_t>(scenario_.step_ms)},
      can::kMasterNodeId, sync_counter_, sync);
  sync_counter_ = static_cast<std::uint8_t>((sync_counter_ + 1u) & 0x0Fu);
  if (pump_) {
    std::string e;
    if (!pump_->sync(sync, e)) return fail("swarm bus: " + e);
  }
  if (!link_.send_sync(sync)) return fail("SYNC: " + link_.error());
  return true;
}

void LockstepMaster::take(const plant::PlantFrame& f, std::uint64_t tick) {
  const can::NodeId id = plant::node_of(f.id);
  const std::uint32_t base = f.id & plant::kBaseMask;
  if (id < 1 || id > nodes_.size() || (base != plant::kDoneBase && base != plant::kHelloBase)) {
    ++unexpected_frames_;
    return;
  }
  NodeState& n = nodes_[id - 1u];
  ++n.plant_frames_in;
  if (base == plant::kHelloBase) {
    n.hello.add(f);  // repeated Hellos while it started: harmless
    return;
  }
  const plant::Reassembler::Result r = n.done.add(f);
  if (r == plant::Reassembler::Result::Rejected) {
    ++protocol_rejects_;
    return;
  }
  if (r != plant::Reassembler::Result::Complete) return;
  const plant::Message& m = n.done.message();
  if (m.kind != plant::Kind::Done) {
    ++unexpected_frames_;
    return;
  }
  if (fates_[id - 1u].lost || m.tick < tick) {
    ++n.late_answers;
    return;
  }
  if (m.tick > tick) {
    fail("node " + std::to_string(id) + " answered tick " + std::to_string(m.tick) +
         " while the simulator is at tick " + std::to_string(tick) +
         " (two simulators on one plant interface?)");
    return;
  }
  if (n.answered) {
    fail("node " + std::to_string(id) + " answered tick " + std::to_string(tick) +
         " twice (two processes with one node ID?)");
    return;
  }
  // Blocks the node left out are those of its previous answer.
  const AgentReport previous = n.answer.report;
  n.answered = true;
  n.answer = m.done;
  if ((m.done.unchanged & plant::kSameStatus) != 0) n.answer.report.status = previous.status;
  if ((m.done.unchanged & plant::kSameDiagnostics) != 0)
    n.answer.report.diagnostics = previous.diagnostics;
  if ((m.done.unchanged & plant::kSameSlots) != 0) n.answer.report.slots = previous.slots;
  if ((m.done.unchanged & plant::kSameSecurity) != 0) n.answer.report.security = previous.security;
}

bool LockstepMaster::collect(std::uint64_t tick) {
  const auto start = Clock::now();
  std::vector<plant::PlantFrame> in;
  bool quiet = false;  // the last wait brought nothing: time to look for dead or silent nodes
  for (;;) {
    if (!error_.empty()) return false;
    std::size_t waiting = 0;
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      if (!fates_[i].lost && !nodes_[i].answered) ++waiting;
    }
    if (waiting == 0) break;
    const double waited = ms_since(start);
    for (std::size_t i = 0; quiet && i < nodes_.size(); ++i) {
      if (fates_[i].lost || nodes_[i].answered) continue;
      std::string how;
      if (link_.exited(static_cast<can::NodeId>(i + 1), how)) {
        if (!lose(i, tick, how + " at tick " + std::to_string(tick))) return false;
      } else if (waited >= options_.node_timeout_ms) {
        if (!lose(i, tick,
                  "did not answer tick " + std::to_string(tick) + " within " +
                      std::to_string(options_.node_timeout_ms) + " ms")) {
          return false;
        }
      }
    }
    in.clear();
    const double left = options_.node_timeout_ms - waited;
    link_.receive(in, static_cast<int>(std::clamp(left, 0.0, 50.0)) + 1);
    quiet = in.empty();
    for (const plant::PlantFrame& f : in) take(f, tick);
  }
  const double waited = ms_since(start);
  max_wait_ms_ = std::max(max_wait_ms_, waited);
  total_wait_ms_ += waited;
  return true;
}

bool LockstepMaster::apply(Simulation& sim, std::size_t i) {
  NodeState& n = nodes_[i];
  hal::sim::SimHal& hal = sim.node_hal(i);
  const plant::Done& d = n.answer;
  const ::swarm::pil::TickOutputs& o = d.outputs;
  if (!::swarm::pil::apply_outputs(o, hal)) {
    return fail("node " + std::to_string(i + 1) + " tick " + std::to_string(d.tick) +
                ": its step does not fit the simulator's port (it took " +
                std::to_string(o.rx_taken) + " frames, sent " + std::to_string(o.tx_count) +
                ", had " + std::to_string(o.tx_refused) + " refused): node and simulator disagree");
  }
  n.hover_heading = o.setpoint.heading_rad;
  sim.set_report(i, d.report);
  return true;
}

bool LockstepMaster::step_controllers(Simulation& sim) {
  if (!send_inputs(sim)) return false;
  if (!collect(sim.tick())) return false;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (!fates_[i].lost && !apply(sim, i)) return false;
  }
  ++ticks_;
  return true;
}

bool LockstepMaster::after_tick(Simulation& sim, const std::vector<DeliveredFrame>& delivered) {
  if (pump_) {
    std::string e;
    if (!pump_->pump(sim, delivered, e)) return fail("swarm bus: " + e);
  }
  pacer_.wait_for_tick(sim.tick());
  return true;
}

const GatewayStats* LockstepMaster::settle_gateway(int timeout_ms) {
  if (!pump_) return nullptr;
  pump_->settle(timeout_ms);
  return &pump_->stats();
}

void LockstepMaster::finish(plant::EndReason reason) {
  frames_.clear();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    plant::encode(static_cast<can::NodeId>(i + 1),
                  plant::End{static_cast<hal::Tick>(ticks_),
                             fates_[i].lost ? plant::EndReason::Lost : reason},
                  frames_);
  }
  link_.send(frames_);
}

nlohmann::json LockstepMaster::json() const {
  nlohmann::json nodes = nlohmann::json::array();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const NodeState& n = nodes_[i];
    nodes.push_back({{"node", i + 1},
                     {"pid", n.hello_msg.pid},
                     {"lost", fates_[i].lost},
                     {"lost_at_tick", fates_[i].lost ? nlohmann::json(fates_[i].tick) : nullptr},
                     {"why", fates_[i].why},
                     {"late_answers", n.late_answers},
                     {"plant_frames_in", n.plant_frames_in},
                     {"plant_rejected", n.done.rejected()}});
  }
  nlohmann::json j = {
      {"mode", "hosted"},
      {"completed", error_.empty()},
      {"error", error_},
      {"ticks", ticks_},
      {"node_timeout_ms", options_.node_timeout_ms},
      {"allow_node_loss", options_.allow_node_loss},
      {"max_tick_wait_ms", max_wait_ms_},
      {"mean_tick_wait_ms", ticks_ == 0 ? 0.0 : total_wait_ms_ / static_cast<double>(ticks_)},
      {"unexpected_plant_frames", unexpected_frames_},
      {"nodes", nodes}};
  if (pump_) j["swarm_bus"] = pump_->stats().json();
  return j;
}

// --- LoopbackLink ----------------------------------------------------------------------------

LoopbackLink::LoopbackLink(const Scenario& scenario)
    : down_(scenario.agents),
      have_input_(scenario.agents, false),
      input_(scenario.agents),
      silent_from_(scenario.agents, UINT64_MAX),
      exit_from_(scenario.agents, UINT64_MAX) {
  std::vector<plant::PlantFrame> frames;
  can::AesKey key{};
  std::copy(scenario.swarm_key.begin(), scenario.swarm_key.end(), key.begin());
  const can::AesKey* k = scenario.has_swarm_key ? &key : nullptr;
  for (std::size_t i = 0; i < scenario.agents; ++i) {
    const fw::AgentConfig config = agent_config(scenario, i);
    nodes_.push_back(std::make_unique<hosted::NodeRuntime>(
        config, static_cast<std::uint8_t>(scenario.step_ms), k));
    frames.clear();
    plant::encode(hosted::hello_of(config, static_cast<std::uint16_t>(scenario.step_ms),
                                   static_cast<std::uint32_t>(1000 + i), k),
                  frames);
    up_.insert(up_.end(), frames.begin(), frames.end());
  }
  key.fill(0);
}

bool LoopbackLink::send(std::span<const plant::PlantFrame> frames) {
  for (const plant::PlantFrame& frame : frames) {
    const can::NodeId id = plant::node_of(frame.id);
    if ((frame.id & plant::kBaseMask) != plant::kDownBase || id < 1 || id > nodes_.size()) {
      error_ = "frame not for a node";
      return false;
    }
    plant::Reassembler& r = down_[id - 1u];
    const plant::Reassembler::Result res = r.add(frame);
    if (res == plant::Reassembler::Result::Rejected) {
      error_ = "node " + std::to_string(id) + ": " + r.last_error();
      return false;
    }
    if (res == plant::Reassembler::Result::Complete && r.message().kind == plant::Kind::Tick) {
      input_[id - 1u] = r.message().input;
      have_input_[id - 1u] = true;
    }
  }
  return true;
}

bool LoopbackLink::send_sync(const can::Frame& frame) {
  for (auto& n : nodes_) n->on_sync(frame);
  can::Message m;
  if (can::decode(frame, m) == can::Status::Ok) tick_ = m.sync.tick;
  run_ready();
  return error_.empty();
}

void LoopbackLink::run_ready() {
  std::vector<plant::PlantFrame> frames;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (!have_input_[i] || !nodes_[i]->synced_to(input_[i].tick)) continue;
    if (tick_ >= exit_from_[i] || tick_ >= silent_from_[i]) continue;
    have_input_[i] = false;
    plant::Done d;
    if (!nodes_[i]->step(input_[i], d, error_)) return;
    frames.clear();
    plant::encode(static_cast<can::NodeId>(i + 1), d, frames);
    up_.insert(up_.end(), frames.begin(), frames.end());
  }
}

void LoopbackLink::receive(std::vector<plant::PlantFrame>& out, int timeout_ms) {
  if (up_.empty() && timeout_ms > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(std::min(timeout_ms, 5)));
  }
  out.insert(out.end(), up_.begin(), up_.end());
  up_.clear();
}

void LoopbackLink::drop_hello(can::NodeId id) {
  std::erase_if(up_, [id](const plant::PlantFrame& f) { return f.id == plant::hello_id(id); });
}

bool LoopbackLink::exited(can::NodeId id, std::string& how) {
  if (id < 1 || id > exit_from_.size() || tick_ < exit_from_[id - 1u]) return false;
  how = "exited (status 1)";
  return true;
}

}  // namespace swarm::sim
