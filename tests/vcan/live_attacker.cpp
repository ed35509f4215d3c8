// live_attacker: issue 12's attacks on a swarm bus interface during a hosted run
// (vcan.secured_attacks), as a node on the bus that hears every frame and knows the message
// set but not the key. One process that reacts at once (cansend per frame costs about 0.2 s
// inside user-mode Linux, too slow to pre-empt anything). It follows the run's clock by the
// SYNC frames it hears and, at fixed ticks:
//
//   100..     records the leader's first AgentPose (to replay later, tag and all)
//   200       sends the forged ReshapeCommands (attack_set.hpp)
//   250       the forged SlotAssignment tables
//   300..400  a forged leader claim (AgentMotion + AgentPose) every 10 ticks
//   450..650  pre-empts every AgentPose of the leader it hears: the next counter and
//             freshness value, the pose 30 m to the left, sent before the genuine next one
//   700..800  replays the recorded frame every 20 ticks
//
//   live_attacker IFACE classic|secured SENT_JSON [--until-tick T]
//
// Writes the frames it sent, per kind, to SENT_JSON ({"reshape": 3, ...}) when the run's SYNC
// passes the last tick (850 by default), or after 10 s without a SYNC. Exit status 0, 1 when it
// could not open the interface, send a frame or write the file, 2 usage.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <string>

#include "attack_set.hpp"
#include "can_protocol/identifier.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/messages.hpp"
#include "hal/linux/linux_can_port.hpp"

namespace {

namespace sc = swarm::hal::socketcan;
using swarm::can::WireFrame;

bool decode(const WireFrame& w, swarm::can::Message& m) {
  swarm::can::Frame block = w.classic();
  if (w.len < swarm::can::kMaxDlc) return false;
  block.dlc = swarm::can::kMaxDlc;
  return swarm::can::decode(block, m) == swarm::can::Status::Ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4 || (std::strcmp(argv[2], "classic") != 0 && std::strcmp(argv[2], "secured") != 0)) {
    std::fprintf(stderr, "usage: live_attacker IFACE classic|secured SENT_JSON [--until-tick T]\n");
    return 2;
  }
  const bool secured = std::strcmp(argv[2], "secured") == 0;
  std::uint32_t until = 850;
  if (argc == 6 && std::strcmp(argv[4], "--until-tick") == 0) until = std::stoul(argv[5]);
  swarm::attack::Named blind;
  if (!swarm::attack::forgeries(secured, blind)) return 1;

  sc::LinuxCanPort port;
  sc::PortOptions o;
  o.filter = sc::Filter::All;
  o.fd = secured ? sc::FdMode::Required : sc::FdMode::IfAvailable;
  o.error_frames = false;
  o.rcvbuf_bytes = 1 << 20;
  std::string error;
  if (!port.open(argv[1], o, error)) {
    std::fprintf(stderr, "live_attacker: %s\n", error.c_str());
    return 1;
  }
  std::map<std::string, int> sent = {
      {"reshape", 0}, {"slots", 0}, {"claim", 0}, {"preempt", 0}, {"replay", 0}};
  const auto send = [&](const WireFrame& w, const std::string& kind) {
    if (!port.send(w)) {
      std::fprintf(stderr, "live_attacker: %s: cannot send a frame\n", argv[1]);
      return false;
    }
    ++sent[kind];
    return true;
  };
  const auto send_kind = [&](const std::string& kind) {
    for (const auto& [name, w] : blind) {
      if (name.rfind(kind + "_", 0) == 0 && !send(w, kind)) return false;
    }
    return true;
  };

  std::uint32_t tick = 0, last_claim = 0, last_replay = 0;
  bool have_tick = false, reshaped = false, slotted = false, have_replay = false;
  WireFrame replay{};
  int quiet_ms = 0;
  while (!have_tick || tick < until) {
    if (!port.wait_readable(50)) {
      quiet_ms += 50;
      if (quiet_ms > 10000) break;  // the run is over (or never started)
      continue;
    }
    quiet_ms = 0;
    WireFrame w;
    while (port.receive(w)) {
      swarm::can::Message m;
      if (!w.extended || !decode(w, m)) continue;
      if (m.type == swarm::can::MessageType::Sync) {
        tick = m.sync.tick;
        have_tick = true;
        if (tick >= 200 && !reshaped) {
          if (!send_kind("reshape")) return 1;
          reshaped = true;
        }
        if (tick >= 250 && !slotted) {
          if (!send_kind("slots")) return 1;
          slotted = true;
        }
        if (tick >= 300 && tick <= 400 && tick >= last_claim + 10) {
          const std::string k = std::to_string((tick - 300) / 10 % 10 + 1);
          for (const auto& [name, f] : blind) {
            if ((name == "claim_" + k || name == "claim_pose_" + k) && !send(f, "claim")) return 1;
          }
          last_claim = tick;
        }
        if (have_replay && tick >= 700 && tick <= 800 && tick >= last_replay + 20) {
          if (!send(replay, "replay")) return 1;
          last_replay = tick;
        }
        continue;
      }
      if (m.type != swarm::can::MessageType::AgentPose || m.sender != 1) continue;
      if (!have_replay && have_tick && tick >= 100) {
        replay = w;
        have_replay = true;
      }
      WireFrame forged;
      if (have_tick && tick >= 450 && tick <= 650 && swarm::attack::preempt(w, forged) &&
          !send(forged, "preempt"))
        return 1;
    }
  }
  std::ofstream out(argv[3]);
  out << "{";
  bool first = true;
  for (const auto& [k, v] : sent) {
    out << (first ? "" : ", ") << '"' << k << "\": " << v;
    first = false;
  }
  out << "}\n";
  std::fprintf(
      stderr,
      "live_attacker: last tick %u, sent %d reshape, %d slots, %d claim, %d preempt, %d replay\n",
      tick, sent["reshape"], sent["slots"], sent["claim"], sent["preempt"], sent["replay"]);
  return out ? 0 : 1;
}
