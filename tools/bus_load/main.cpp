// swarm_bus_load: the bus cost of the secured frames (issue 12), from the message table and
// its rates, with exact stuffed bit counts: the traffic of N agents flying a V for 10 s
// (every message of the table at its rate, the leader reporting an obstacle and a gap for the
// peak), each frame encoded by the codec, sealed by fw::FrameSecurity, and counted bit by bit:
// classic frames by the simulator's bus model (sim_host frame_bits), CAN FD frames by
// fd_bits.cpp. Prints the Markdown section of docs/PROTOCOL.md "Bus cost of the MAC";
// --check FILE / --update FILE compare or rewrite that section of FILE.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "can_protocol/bus_timing.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/messages.hpp"
#include "firmware/frame_security.hpp"
#include "sim_host/can_bus.hpp"
#include "sim_host/fd_frame_bits.hpp"

namespace {

using namespace swarm;

constexpr std::uint32_t kStepMs = 20;
constexpr std::uint32_t kTicks = 500;  // 10 s
const can::AesKey kDemoKey = {0x8f, 0x3a, 0x61, 0xc0, 0xd2, 0x4e, 0x97, 0xb5,
                              0xa1, 0xc3, 0xe5, 0xf7, 0x08, 0x19, 0xba, 0xdc};
const char* const kBegin = "<!-- BEGIN GENERATED: swarm_bus_load -->";
const char* const kEnd = "<!-- END GENERATED: swarm_bus_load -->";

struct Totals {
  double frames = 0;
  double classic_bits = 0;  // before: every message a classic frame
  double fd_bits = 0;       // after, no bit-rate switch: every bit at the nominal rate
  double fd_nominal = 0;    // after, BRS: the bits at the nominal rate ...
  double fd_data = 0;       // ... and at the data rate
};

// One agent's frames of one tick of a V flight at 5 m/s along +x.
void agent_frames(std::uint32_t n, can::NodeId id, std::uint32_t tick, bool peak,
                  std::vector<can::Frame>& out, std::vector<std::uint8_t>& counters) {
  const float t = static_cast<float>(tick * kStepMs) / 1000.0f;
  const float leg = static_cast<float>(id / 2) * 10.0f;
  const float side = id == 1 ? 0.0f : (id % 2 == 0 ? 1.0f : -1.0f);
  const float x = 100.0f + 5.0f * t - leg * std::cos(0.61f);
  const float y = -40.0f + side * leg * std::sin(0.61f);
  const auto next = [&](can::MessageType m) {
    return static_cast<std::uint8_t>(counters[static_cast<std::size_t>(m)]++ & 0x0F);
  };
  can::Frame f;
  const std::uint32_t phase = tick + id;  // agents spread over the period
  if (phase % 5 == 0) {
    can::encode(can::AgentPose{x, y, 0.4f}, id, next(can::MessageType::AgentPose), f);
    out.push_back(f);
    can::encode(
        can::AgentMotion{5.0f, 0.02f, can::Mode::Formation,
                         id == 1 ? can::Role::Leader : can::Role::Follower,
                         static_cast<can::NodeId>(id == 1 ? 0 : 1), static_cast<std::uint8_t>(id)},
        id, next(can::MessageType::AgentMotion), f);
    out.push_back(f);
  }
  if (phase % 50 == 0) {
    can::encode(can::Heartbeat{static_cast<std::uint32_t>(t) + 30, 3, can::Mode::Formation, 0}, id,
                next(can::MessageType::Heartbeat), f);
    out.push_back(f);
  }
  if (peak && id == 1 && phase % 5 == 0) {
    can::encode(can::ReshapeCommand{2, can::ReshapeCase::Gap, can::Merge::LeftIntoRight,
                                    can::Phase::Reshape, 4.0f, 1.5f},
                id, next(can::MessageType::ReshapeCommand), f);
    out.push_back(f);
    can::encode(can::ObstacleReport{2, 35.0f - 0.1f * t, -21.5f, 24.0f, 2.5f}, id,
                next(can::MessageType::ObstacleReport), f);
    out.push_back(f);
    can::encode(can::GapReport{x + 40.0f, -38.0f, 8.0f + 0.01f * static_cast<float>(n)}, id,
                next(can::MessageType::GapReport), f);
    out.push_back(f);
  }
}

Totals run(std::uint32_t n, bool peak) {
  std::vector<fw::FrameSecurity> nodes;
  nodes.reserve(n);
  for (std::uint32_t i = 1; i <= n; ++i) {
    nodes.emplace_back(kDemoKey, static_cast<can::NodeId>(i), static_cast<std::uint8_t>(n));
  }
  std::vector<std::vector<std::uint8_t>> counters(n, std::vector<std::uint8_t>(256, 0));
  Totals tot;
  std::vector<can::Frame> frames;
  for (std::uint32_t tick = 0; tick < kTicks; ++tick) {
    for (std::uint32_t i = 1; i <= n; ++i) {
      frames.clear();
      agent_frames(n, static_cast<can::NodeId>(i), tick, peak, frames, counters[i - 1]);
      for (const can::Frame& f : frames) {
        can::WireFrame w;
        if (nodes[i - 1].seal(f, tick, w) != fw::SealResult::Secured) {
          std::cerr << "swarm_bus_load: a frame was not sealed\n";
          std::exit(1);
        }
        tot.frames += 1;
        tot.classic_bits += sim::frame_bits(f);
        const sim::FdBits nb =
            sim::fd_frame_bits(w.id, true, std::span(w.data.data(), w.len), false);
        const sim::FdBits bb =
            sim::fd_frame_bits(w.id, true, std::span(w.data.data(), w.len), true);
        tot.fd_bits += nb.total;
        tot.fd_nominal += bb.arbitration + bb.after_data;
        tot.fd_data += bb.data_phase;
      }
    }
  }
  const double seconds = kTicks * kStepMs / 1000.0;
  tot.frames /= seconds;
  tot.classic_bits /= seconds;
  tot.fd_bits /= seconds;
  tot.fd_nominal /= seconds;
  tot.fd_data /= seconds;
  return tot;
}

std::string pct(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %%", 100.0 * v);
  return b;
}
std::string num(double v, int decimals) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string section() {
  std::ostringstream os;
  os << kBegin << "\n";
  os << "<!-- Generated by `swarm_bus_load --update docs/PROTOCOL.md` (tools/bus_load) from "
        "message_set.hpp and its rates; edit the table or the tool, not this text. -->\n\n";
  os << "Traffic of N agents flying a V for " << kTicks * kStepMs / 1000
     << " s: every agent "
        "sends AgentPose and AgentMotion at 10 Hz and Heartbeat at 1 Hz; in the peak the "
        "leader also sends ReshapeCommand, ObstacleReport and GapReport at 10 Hz. Each frame "
        "is encoded by the codec and sealed by `fw::FrameSecurity`, and its bits counted one "
        "by one with its own stuff bits: the classic frame by the simulator's bus model "
        "(`sim_host/src/can_bus.cpp`, `frame_bits`), the CAN FD frame by "
        "`sim_host/src/fd_frame_bits.cpp` (ISO 11898-1:2015: dynamic stuffing to the end of the "
        "data field, fixed stuff bits in the CRC field). Before: every message a classic "
        "8-byte frame; after: as the table says (secured: CAN FD, 12 bytes). \"BRS 2M\": "
        "the bit-rate switch on, the data phase (ESI to the CRC delimiter) at 2 Mbit/s. Sync "
        "(hosted-nodes mode only, classic in both) is not included: + "
     << sim::frame_bits([] {
          can::Frame s;
          can::encode(can::Sync{1000, 20}, 0, 0, s);
          return s;
        }()) *
            50
     << " bit/s.\n\n";
  os << "| Agents | Traffic | Frames/s | Bits/frame before | after | Load at 1 Mbit/s before "
        "| after | after, BRS 2M | Load at 500 kbit/s before | after | after, BRS 2M |\n";
  os << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::uint32_t n : {5u, 16u, 64u}) {
    for (const bool peak : {false, true}) {
      const Totals t = run(n, peak);
      // With BRS the data phase runs at 2 Mbit/s: load = time on the bus per second.
      const auto brs2 = [&](double nominal_rate) {
        return t.fd_nominal / nominal_rate + t.fd_data / 2e6;
      };
      os << "| " << n << " | " << (peak ? "peak" : "steady") << " | " << num(t.frames, 0) << " | "
         << num(t.classic_bits / t.frames, 1) << " | " << num(t.fd_bits / t.frames, 1) << " | "
         << pct(t.classic_bits / 1e6) << " | " << pct(t.fd_bits / 1e6) << " | " << pct(brs2(1e6))
         << " | " << pct(t.classic_bits / 5e5) << " | " << pct(t.fd_bits / 5e5) << " | "
         << pct(brs2(5e5)) << " |\n";
    }
  }
  os << "\nWorst case (every frame with the most stuff bits): "
     << can::worst_case_frame_bits(true, can::kDlc) << " bits classic, "
     << can::fd_worst_case_frame_bits(true, can::kSecuredFrameBytes)
     << " bits CAN FD (the table \"Bus load, worst case\" above).\n";
  os << kEnd << "\n";
  return os.str();
}

bool replace_section(const std::string& path, bool update) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::cerr << "swarm_bus_load: cannot read " << path << "\n";
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::size_t b = doc.find(kBegin);
  const std::size_t e = doc.find(kEnd);
  if (b == std::string::npos || e == std::string::npos || e < b) {
    std::cerr << "swarm_bus_load: " << path << " has no '" << kBegin << "' ... '" << kEnd
              << "' section\n";
    return false;
  }
  const std::size_t end = doc.find('\n', e);
  const std::string current = doc.substr(b, (end == std::string::npos ? doc.size() : end + 1) - b);
  const std::string fresh = section();
  if (current == fresh) return true;
  if (!update) {
    std::cerr << "swarm_bus_load: the bus-cost section of " << path
              << " is out of date; regenerate with: swarm_bus_load --update " << path << "\n";
    return false;
  }
  std::ofstream out(path, std::ios::binary);
  out << doc.substr(0, b) << fresh << (end == std::string::npos ? "" : doc.substr(end + 1));
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Bus load of the swarm before and after the secured frames (issue 12), with exact stuffed "
      "bit counts; prints the Markdown section of docs/PROTOCOL.md."};
  std::string check, update;
  app.add_option("--check", check, "Exit 1 unless FILE's generated section is up to date")
      ->option_text("FILE");
  app.add_option("--update", update, "Rewrite FILE's generated section")->option_text("FILE");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (!check.empty()) return replace_section(check, false) ? 0 : 1;
  if (!update.empty()) return replace_section(update, true) ? 0 : 1;
  std::cout << section();
  return std::cout ? 0 : 1;
}
