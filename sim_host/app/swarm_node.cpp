// swarm_node: one agent's firmware as its own Linux process, stepped in lockstep by
// `swarm_sim --hosted` over SocketCAN (docs/HOSTED_NODES.md).
//
//   swarm_node --scenario scenarios/v_flight_5.toml --id 3 --can vcan0 --plant vcan1
//   swarm_node --scenario scenarios/secured_v_flight_5.toml --id 3 --can vcan2
//              --key-file scenarios/keys/test_swarm.key   (a keyed swarm: CAN FD bus)
//
// It hears SYNC frames on the swarm bus interface and its inputs (position, range beams, what
// the simulated bus delivered) on the plant interface, steps the firmware once per tick and
// answers with its motion setpoint and the frames it sent. At exit it writes its diagnostics.
#include <poll.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "can_protocol/message_set.hpp"
#include "cli_flags.hpp"
#include "firmware/capacities.hpp"
#include "hal/linux/clocks.hpp"
#include "hal/linux/linux_can_port.hpp"
#include "key_file.hpp"
#include "sim_flags.hpp"
#include "sim_host/agent_setup.hpp"
#include "sim_host/diagnostics_json.hpp"
#include "sim_host/hosted_node.hpp"
#include "sim_host/plant_link.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/socketcan_link.hpp"

namespace {

namespace sc = swarm::hal::socketcan;
namespace plant = swarm::sim::plant;
using swarm::sim::hosted::NodeRuntime;

constexpr int kExitOk = 0;
constexpr int kExitUsage = 2;
constexpr int kExitOutput = 3;
constexpr int kExitInterface = 5;
constexpr int kExitLockstep = 6;
constexpr int kExitInterrupted = 130;
constexpr int kHelloEveryMs = 200;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) {
  g_stop = 1;
}

struct Outcome {
  int code = kExitOk;
  std::string how = "end_of_run";
  std::string message;
};

bool write_diagnostics(const std::string& path, const NodeRuntime& rt, const Outcome& o,
                       const sc::LinuxCanPort& bus, const sc::LinuxCanPort& plant_port,
                       const plant::Reassembler& down, std::uint64_t plant_frames_out) {
  using nlohmann::json;
  const swarm::fw::AgentController& c = rt.controller();
  const swarm::fw::AgentConfig& cfg = c.config();
  const swarm::hal::Tick now = rt.clock().now();
  json online = json::array(), offline = json::array();
  for (unsigned id = 1; id <= cfg.agent_count; ++id) {
    if (id == cfg.id) continue;
    const bool up =
        c.neighbours().online(static_cast<swarm::can::NodeId>(id), now, cfg.offline_after_ticks);
    (up ? online : offline).push_back(id);
  }
  json sync = json::object();
  for (std::uint8_t v = 0; v < sc::kSyncVerdictCount; ++v) {
    sync[sc::to_string(static_cast<sc::SyncVerdict>(v))] =
        rt.clock().count(static_cast<sc::SyncVerdict>(v));
  }
  const swarm::fw::ControllerStatus& st = c.status();
  json j = {{"node", cfg.id},
            {"pid", static_cast<long>(getpid())},
            {"exit", o.how},
            {"exit_code", o.code},
            {"message", o.message},
            {"steps", rt.steps()},
            {"last_tick", rt.clock().started() ? json(now) : json(nullptr)},
            {"status",
             {{"mode", static_cast<unsigned>(st.mode)},
              {"role", static_cast<unsigned>(st.role)},
              {"slot", st.slot},
              {"leader", st.leader}}},
            {"neighbours_online", online},
            {"neighbours_offline", offline},
            {"firmware", swarm::sim::diagnostics_json(c.diagnostics())},
            {"port", swarm::sim::hosted::counters_json(rt.port_counters())},
            {"sync", sync},
            {"sync_socket", swarm::sim::hosted::counters_json(bus.counters())},
            {"plant",
             {{"frames_in", plant_port.counters().rx_frames},
              {"frames_out", plant_frames_out},
              {"kernel_drops", plant_port.counters().rx_dropped},
              {"messages", down.completed()},
              {"rejected", down.rejected()},
              {"last_error", down.last_error()}}}};
  if (const swarm::fw::FrameSecurity* s = rt.security()) {
    j["security"] = swarm::sim::security_json(s->report(), c.diagnostics());
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::out | std::ios::trunc);
    out << j.dump(2) << '\n';
    if (!out) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Runs one agent's firmware as its own process, stepped in lockstep by `swarm_sim --hosted` "
      "over SocketCAN: SYNC frames on the swarm bus interface, inputs and answers on the plant "
      "interface (CAN FD). See docs/HOSTED_NODES.md."};
  app.footer(
      "Exit status: 0 the simulator ended the run, 2 usage or scenario error, 3 diagnostics "
      "file not written, 5 interface error, 6 lockstep broken (simulator silent, protocol "
      "error, or the simulator gave this node up), 130 interrupted.");
  std::string scenario_path, can_iface = "vcan0", plant_iface = "vcan1", diagnostics, algorithm,
                             key_path;
  unsigned id = 0;
  int timeout_ms = 10000, start_timeout_ms = 60000;
  bool quiet = false;
  app.add_option("-s,--scenario", scenario_path, "scenario file (TOML), as given to swarm_sim")
      ->required()
      ->check(swarm::cli::non_empty());
  app.add_option("--id", id, "node ID = agent ID (1 is the leader)")
      ->required()
      ->check(CLI::Range(1u, static_cast<unsigned>(swarm::fw::kMaxAgents)));
  app.add_option("--can", can_iface, "swarm bus interface (SYNC frames)")
      ->check(swarm::sim::interface_name())
      ->capture_default_str();
  app.add_option("--plant", plant_iface, "plant link interface (CAN FD, MTU 72)")
      ->check(swarm::sim::interface_name())
      ->capture_default_str();
  auto* alg_opt = app.add_option("--algorithm", algorithm,
                                 "override the scenario's run.algorithm (dfrpsr or sense_avoid), "
                                 "as swarm_sim");
  app.add_option("--key-file", key_path,
                 "the swarm key (32 hexadecimal digits, docs/PROTOCOL.md \"Keys\"): seal and open "
                 "the swarm's frames with it; overrides the scenario's [security] key_file. "
                 "Without either the node flies classic frames. The key is never printed")
      ->check(swarm::cli::non_empty());
  app.add_option("--diagnostics", diagnostics, "write the node's diagnostics (JSON) here at exit")
      ->check(swarm::cli::non_empty());
  app.add_option("--timeout-ms", timeout_ms, "give up when the next tick takes longer than this")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  app.add_option("--start-timeout-ms", start_timeout_ms,
                 "give up when the simulator has not started the run after this long")
      ->check(CLI::Range(1, 3600000))
      ->capture_default_str();
  app.add_flag("-q,--quiet", quiet, "no start and end lines");
  try {
    swarm::cli::parse(app, argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  swarm::sim::Scenario scenario;
  swarm::fw::AgentConfig config;
  try {
    std::vector<swarm::sim::ScenarioOverride> overrides;
    if (alg_opt->count() > 0) overrides.push_back({"--algorithm", "run.algorithm", algorithm});
    scenario = swarm::sim::load_scenario(
        scenario_path, static_cast<std::uint32_t>(swarm::fw::kMaxAgents), overrides);
    if (id > scenario.agents) {
      std::fprintf(stderr, "swarm_node: --id %u: the scenario has %u agents\n", id,
                   scenario.agents);
      return kExitUsage;
    }
    config = swarm::sim::agent_config(scenario, id - 1u);
  } catch (const swarm::sim::ScenarioError& e) {
    std::fprintf(stderr, "swarm_node: %s\n", e.what());
    return kExitUsage;
  }
  const auto node = static_cast<swarm::can::NodeId>(id);
  // The one key-file reader (tools/key_file.hpp), as the scenario's [security] key_file.
  swarm::can::AesKey key{};
  bool keyed = false;
  if (!key_path.empty()) {
    swarm::keys::SwarmKey k{};
    std::string problem;
    if (!swarm::keys::read_key_file(key_path, k, problem)) {
      std::fprintf(stderr, "swarm_node: --key-file: %s\n", problem.c_str());
      return kExitUsage;
    }
    std::copy(k.begin(), k.end(), key.begin());
    k.fill(0);
    keyed = true;
  } else if (scenario.has_swarm_key) {
    std::copy(scenario.swarm_key.begin(), scenario.swarm_key.end(), key.begin());
    keyed = true;
  }
  scenario.swarm_key.fill(0);  // from here on only the node's key schedule holds it

  sc::LinuxCanPort bus, plant_port;
  std::string error;
  const std::uint32_t sync_id =
      swarm::can::find_spec(swarm::can::MessageType::Sync)->id_for(swarm::can::kMasterNodeId);
  const std::uint32_t down = plant::down_id(node);
  sc::PortOptions bo;
  bo.filter = sc::Filter::Exact;
  bo.ids = {&sync_id, 1};
  bo.error_frames = false;
  bo.edge_triggered = true;  // read after poll() only
  sc::PortOptions po;
  po.filter = sc::Filter::Exact;
  po.ids = {&down, 1};
  po.fd = sc::FdMode::Required;
  po.error_frames = false;
  po.rcvbuf_bytes = 4 << 20;
  po.edge_triggered = true;
  if (!bus.open(can_iface, bo, error) || !plant_port.open(plant_iface, po, error)) {
    std::fprintf(stderr, "swarm_node %u: %s\n", id, error.c_str());
    return kExitInterface;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  NodeRuntime rt(config, static_cast<std::uint8_t>(scenario.step_ms), keyed ? &key : nullptr);
  const plant::Hello hello =
      swarm::sim::hosted::hello_of(config, static_cast<std::uint16_t>(scenario.step_ms),
                                   static_cast<std::uint32_t>(getpid()), keyed ? &key : nullptr);
  key.fill(0);
  std::vector<plant::PlantFrame> hello_frames, out_frames;
  std::vector<sc::FdFrame> fd_out;
  plant::encode(hello, hello_frames);
  if (!quiet) {
    std::fprintf(stderr, "swarm_node %u: pid %d, %s, waiting for the simulator on %s / %s\n", id,
                 static_cast<int>(getpid()), keyed ? "frames secured" : "classic frames",
                 can_iface.c_str(), plant_iface.c_str());
  }

  const sc::LinuxMonotonicClock ms(1000);  // 1 ms ticks for the timeouts
  plant::Reassembler reassembler;
  swarm::pil::TickInputs input;
  bool have_input = false, started = false;
  std::int64_t last_stepped = -1;
  std::uint64_t plant_frames_out = 0;
  std::uint32_t last_progress = ms.now();
  std::uint32_t last_hello = 0;
  bool hello_sent = false;
  Outcome outcome;
  const auto send_all = [&](const std::vector<plant::PlantFrame>& frames) {
    fd_out.clear();
    for (const plant::PlantFrame& f : frames) fd_out.push_back(swarm::sim::to_fd(f));
    const std::size_t n = plant_port.send_fd_batch(fd_out, swarm::sim::kLinkSendTimeoutMs);
    plant_frames_out += n;
    return n == fd_out.size();
  };

  for (;;) {
    if (g_stop != 0) {
      outcome = {kExitInterrupted, "interrupted", "stopped by a signal"};
      break;
    }
    const std::uint32_t now = ms.now();
    if (!started && (!hello_sent || now - last_hello >= kHelloEveryMs)) {
      if (!send_all(hello_frames)) {
        outcome = {kExitInterface, "interface_error",
                   plant_iface + ": cannot send: " + std::strerror(plant_port.stats().last_errno)};
        break;
      }
      hello_sent = true;
      last_hello = now;
    }
    const int limit = started ? timeout_ms : start_timeout_ms;
    if (static_cast<int>(now - last_progress) > limit) {
      outcome = {kExitLockstep, "timeout",
                 started ? "no tick from the simulator for " + std::to_string(timeout_ms) +
                               " ms after tick " + std::to_string(rt.clock().now())
                         : "the simulator did not start the run within " +
                               std::to_string(start_timeout_ms) + " ms"};
      break;
    }
    // Once the run is going, only SYNC wakes the node (the simulator sends a tick's inputs
    // before its SYNC, so they are waiting); the plant socket is watched too before the start
    // and when a SYNC came without its inputs. End is seen within one poll slice.
    const bool sync_without_input =
        rt.clock().started() && !have_input &&
        (last_stepped < 0 || rt.clock().now() != static_cast<swarm::hal::Tick>(last_stepped));
    pollfd fds[2] = {{bus.native_handle(), POLLIN, 0}, {plant_port.native_handle(), POLLIN, 0}};
    const nfds_t watched = (!started || sync_without_input) ? 2 : 1;
    if (poll(fds, watched, started ? 50 : 20) > 0) {
      if ((fds[0].revents & POLLIN) != 0) bus.readable();
      if (watched == 2 && (fds[1].revents & POLLIN) != 0) plant_port.readable();
    } else {
      plant_port.readable();  // a quiet slice: look for End (sent without a SYNC)
    }

    swarm::can::Frame f;
    while (bus.receive_classic(f)) rt.on_sync(f);
    sc::FdFrame fd;
    bool ended = false;
    while (!ended && plant_port.receive_fd(fd)) {
      plant::PlantFrame pf;
      if (!swarm::sim::from_fd(fd, pf)) continue;
      if (reassembler.add(pf) != plant::Reassembler::Result::Complete) continue;
      const plant::Message& m = reassembler.message();
      if (m.kind == plant::Kind::End) {
        const plant::EndReason r = m.end.reason;
        outcome = {r == plant::EndReason::Complete ? kExitOk : kExitLockstep,
                   std::string("end_") + plant::to_string(r),
                   r == plant::EndReason::Lost
                       ? "the simulator gave this node up at tick " + std::to_string(m.end.tick)
                       : std::string()};
        ended = true;
      } else if (m.kind == plant::Kind::Tick) {
        if (have_input) {
          outcome = {kExitLockstep, "protocol_error",
                     "inputs of tick " + std::to_string(m.tick) + " before tick " +
                         std::to_string(input.tick) + " was stepped"};
          ended = true;
        }
        input = m.input;
        have_input = true;
        started = true;
      }
    }
    if (ended) break;
    if (have_input && rt.synced_to(input.tick)) {
      plant::Done done;
      if (!rt.step(input, done, error)) {
        outcome = {kExitLockstep, "protocol_error", error};
        break;
      }
      have_input = false;
      last_stepped = input.tick;
      out_frames.clear();
      plant::encode(node, done, out_frames);
      if (!send_all(out_frames)) {
        outcome = {kExitInterface, "interface_error",
                   plant_iface + ": cannot send: " + std::strerror(plant_port.stats().last_errno)};
        break;
      }
      last_progress = ms.now();
    } else if (have_input && rt.clock().started() && rt.clock().now() > input.tick) {
      outcome = {kExitLockstep, "protocol_error",
                 "SYNC of tick " + std::to_string(rt.clock().now()) + " before tick " +
                     std::to_string(input.tick) + " was stepped"};
      break;
    }
  }

  if (!quiet || outcome.code != kExitOk) {
    std::fprintf(stderr, "swarm_node %u: %s after %llu steps%s%s\n", id, outcome.how.c_str(),
                 static_cast<unsigned long long>(rt.steps()), outcome.message.empty() ? "" : ": ",
                 outcome.message.c_str());
  }
  if (!diagnostics.empty() && !write_diagnostics(diagnostics, rt, outcome, bus, plant_port,
                                                 reassembler, plant_frames_out)) {
    std::fprintf(stderr, "swarm_node %u: %s: cannot write the diagnostics\n", id,
                 diagnostics.c_str());
    if (outcome.code == kExitOk) return kExitOutput;
  }
  return outcome.code;
}
