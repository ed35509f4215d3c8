// Writes a candump -L log of secured traffic and, beside it, what a receiver holding the key
// must say of each frame (one verdict per line: authentic, stale, out_of_window, bad_mac,
// none for a classic frame of a secured message, - for Sync). Used by the swarm_decode --key
// test and the python-can + canmatrix cross-check (tests/security/CMakeLists.txt).
//
//   write_secured_log KEY_HEX OUT.log OUT.expected
//   write_secured_log --lockstep KEY_HEX OUT.log OUT.expected
//
// Frames are sealed by fw::FrameSecurity at tick = t / 20 ms from t = 0, as the simulator's
// clock runs; the attacks are the issue's: a forgery with another key, a replay at once, a
// replay after the window, a replay 16 ticks later (its 8 freshness bits alias), a bit flip.
//
// --lockstep writes what `candump -L` records of hosted nodes instead: SYNC(k) from the master,
// then the frames sent in tick k, with wall-clock timestamps that do not follow the ticks (a
// loaded machine: ticks 20..29 take 0.5 s each, and some frames are recorded 0.3 to 0.4 s
// after their tick's Sync; full speed: ticks 40..59 take 1 ms each). Genuine frames are
// authentic whatever the timestamps say; the replays are judged by the ticks of the Sync
// frames (stale 2 ticks later, also when recorded 0.3 s after the Sync; out of the window 10
// ticks later, although the wall clock then says 0.2 s), and a forgery fails its MAC.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "can_protocol/messages.hpp"
#include "candump_format.hpp"
#include "firmware/frame_security.hpp"

namespace {

using namespace swarm;

constexpr std::uint64_t kStepUs = 20000;

class Log {
 public:
  Log(std::ostream& log, std::ostream& expected) : log_(log), expected_(expected) {}
  void fd(std::uint64_t t_us, const can::WireFrame& w, const char* verdict) {
    char ts[64];  // 20-digit seconds at most: never truncated
    std::snprintf(ts, sizeof ts, "(%010llu.%06llu) vcan0 %08X##0",
                  static_cast<unsigned long long>(t_us / 1000000u),
                  static_cast<unsigned long long>(t_us % 1000000u), static_cast<unsigned>(w.id));
    log_ << ts << tools::hex_bytes(w.data.data(), w.len) << "\n";
    expected_ << verdict << "\n";
  }
  void classic(std::uint64_t t_us, const can::Frame& f, const char* verdict) {
    log_ << tools::format_candump_line(t_us, "vcan0", f) << "\n";
    expected_ << verdict << "\n";
  }

 private:
  std::ostream& log_;
  std::ostream& expected_;
};

bool parse_key(const std::string& hex, can::AesKey& key) {
  if (hex.size() != 32) return false;
  for (std::size_t i = 0; i < 16; ++i) {
    unsigned v = 0;
    if (std::sscanf(hex.c_str() + 2 * i, "%2x", &v) != 1) return false;
    key[i] = static_cast<std::uint8_t>(v);
  }
  return true;
}

// Wall-clock time of SYNC(tick) in the --lockstep capture, in microseconds.
std::uint64_t lockstep_time_us(std::uint32_t tick) {
  constexpr std::uint64_t kEpoch = 1797500000ull * 1000000ull;  // 2026-12
  std::uint64_t t = kEpoch;
  for (std::uint32_t k = 0; k < tick; ++k) {
    t += k >= 20 && k < 30 ? 500000u : k >= 40 && k < 60 ? 1000u : kStepUs;
  }
  return t;
}

// Nodes 1 and 2 with the swarm's key, and a forger in node 1's name with another key.
can::AesKey other_key(const can::AesKey& key) {
  can::AesKey other = key;
  other[0] ^= 0x5A;
  return other;
}
struct Senders {
  explicit Senders(const can::AesKey& key)
      : a1(key, 1, 8), a2(key, 2, 8), forger(other_key(key), 1, 8) {}
  fw::FrameSecurity a1, a2, forger;
};

// Closes both outputs: 0, or 1 with a message when either could not be written whole.
int finish(std::ofstream& log, std::ofstream& expected) {
  log.close();
  expected.close();
  if (!log || !expected) {
    std::cerr << "write_secured_log: cannot write the output\n";
    return 1;
  }
  return 0;
}

int write_lockstep(const can::AesKey& key, std::ofstream& log, std::ofstream& expected) {
  Log out(log, expected);
  Senders senders(key);
  fw::FrameSecurity &a1 = senders.a1, &a2 = senders.a2, &forger = senders.forger;
  can::WireFrame w, recorded, recorded_in_stall;
  std::uint8_t counter = 0;
  for (std::uint32_t tick = 0; tick < 70; ++tick) {
    const std::uint64_t t = lockstep_time_us(tick);
    can::Frame f;
    can::encode(can::Sync{tick, 20}, can::kMasterNodeId, static_cast<std::uint8_t>(tick), f);
    out.classic(t, f, "-");
    if (tick % 3 == 0) {
      can::encode(can::AgentPose{1.5f * static_cast<float>(tick), -2.0f, 10.0f}, 1, counter, f);
      a1.seal(f, tick, w);
      out.fd(t + 150, w, "authentic");
      if (tick == 9) recorded = w;
      if (tick == 27) recorded_in_stall = w;
      can::encode(can::AgentPose{0.5f * static_cast<float>(tick), 3.0f, 12.0f}, 2, counter, f);
      a2.seal(f, tick, w);
      out.fd(t + 300, w, "authentic");
      ++counter;
    }
    // The stall: this tick's frames are recorded 0.4 s after its Sync.
    if (tick == 25) {
      can::encode(can::Heartbeat{3, 1, can::Mode::Formation, 0}, 2, 0, f);
      a2.seal(f, tick, w);
      out.fd(t + 400000, w, "authentic");
    }
    if (tick == 11) out.fd(t + 400, recorded, "stale");  // 2 ticks later: inside the window
    if (tick == 19) out.fd(t + 400, recorded, "out_of_window");
    if (tick == 29) out.fd(t + 300000, recorded_in_stall, "stale");
    if (tick == 45) {
      can::encode(can::ReshapeCommand{3, can::ReshapeCase::Gap, can::Merge::LeftIntoRight,
                                      can::Phase::Queue, 4.0f, 0.0f},
                  1, 0, f);
      forger.seal(f, tick, w);
      out.fd(t + 500, w, "bad_mac");
    }
  }
  return finish(log, expected);
}

}  // namespace

int main(int argc, char** argv) {
  can::AesKey key{};
  const bool lockstep = argc == 5 && std::string(argv[1]) == "--lockstep";
  if (lockstep) {
    ++argv;
    --argc;
  }
  if (argc != 4 || !parse_key(argv[1], key)) {
    std::cerr << "usage: write_secured_log [--lockstep] KEY_HEX OUT.log OUT.expected\n";
    return 2;
  }
  std::ofstream log(argv[2]), expected(argv[3]);
  if (lockstep) return write_lockstep(key, log, expected);
  Log out(log, expected);
  Senders senders(key);
  fw::FrameSecurity &a1 = senders.a1, &a2 = senders.a2, &forger = senders.forger;
  can::WireFrame w, recorded;
  std::uint8_t counter = 0;
  for (std::uint32_t tick = 0; tick < 60; ++tick) {
    const std::uint64_t t = tick * kStepUs + 1000;
    can::Frame f;
    if (tick % 5 == 0) {
      can::encode(can::AgentPose{1.5f * static_cast<float>(tick), -2.0f, 10.0f}, 1, counter, f);
      a1.seal(f, tick, w);
      out.fd(t, w, "authentic");
      if (tick == 10) recorded = w;
      can::encode(can::AgentPose{0.5f * static_cast<float>(tick), 3.0f, 12.0f}, 2, counter, f);
      a2.seal(f, tick, w);
      out.fd(t + 200, w, "authentic");
      ++counter;
    }
    if (tick == 12) {
      can::encode(can::ReshapeCommand{3, can::ReshapeCase::Gap, can::Merge::LeftIntoRight,
                                      can::Phase::Queue, 4.0f, 0.0f},
                  1, 0, f);
      forger.seal(f, tick, w);
      out.fd(t + 400, w, "bad_mac");       // forged without the key
      out.classic(t + 500, f, "none");     // the same command as a classic frame: no MAC at all
      out.fd(t + 600, recorded, "stale");  // replay at once (tick 10, within the window)
    }
    if (tick == 20) out.fd(t + 400, recorded, "out_of_window");
    if (tick == 26) out.fd(t + 400, recorded, "bad_mac");  // 16 ticks later: aliases, MAC fails
    if (tick == 30) {
      can::encode(can::Heartbeat{3, 1, can::Mode::Formation, 0}, 2, 0, f);
      a2.seal(f, tick, w);
      can::WireFrame flipped = w;
      flipped.data[10] ^= 0x04;  // a MAC bit (a block bit fails the CRC-8 first)
      out.fd(t + 600, flipped, "bad_mac");
      out.fd(t + 700, w, "authentic");
    }
    // A Sync frame, last: from a Sync on, a receiver's tick is the latest Sync's (--lockstep).
    if (tick == 59) {
      can::Frame sync;
      can::encode(can::Sync{tick, 20}, can::kMasterNodeId, 0, sync);
      out.classic(t + 800, sync, "-");
    }
  }
  return finish(log, expected);
}
