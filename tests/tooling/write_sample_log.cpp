// Writes a candump -L log exercising the whole message set through our encoder: every
// message type from several senders, every field at its limits, wrapping headings, random
// in-range values, frames the decoder must reject (one of each status), and CAN FD /
// remote / error frames. Used by the independent python-can + canmatrix decoder check.
//
//   write_sample_log OUT.log
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include "can_protocol/messages.hpp"
#include "can_protocol/secured_frame.hpp"
#include "can_protocol/signal_codec.hpp"
#include "candump_format.hpp"

namespace {

using namespace swarm::can;

class Log {
 public:
  explicit Log(std::ostream& os) : os_(os) {}
  void frame(const Frame& f) { line(swarm::tools::format_candump_line(t_us_, "vcan0", f)); }
  template <typename T>
  void msg(const T& m, NodeId sender) {
    Frame f;
    const Status st = encode(m, sender, counter_++, f);
    if (st != Status::Ok) {
      std::cerr << "write_sample_log: encoding failed: " << to_string(st) << "\n";
      ok_ = false;
      return;
    }
    frame(f);
  }
  void raw_line(const std::string& token) {
    char ts[40];
    std::snprintf(ts, sizeof ts, "(%010llu.%06llu) ",
                  static_cast<unsigned long long>(t_us_ / 1000000u),
                  static_cast<unsigned long long>(t_us_ % 1000000u));
    line(ts + std::string("vcan0 ") + token);
  }
  std::uint8_t next_counter() { return counter_++; }
  bool ok() const { return ok_; }

 private:
  void line(const std::string& s) {
    os_ << s << "\n";
    t_us_ += 1250;  // 1.25 ms apart
  }
  std::ostream& os_;
  std::uint64_t t_us_ = 1000000;
  std::uint8_t counter_ = 0;
  bool ok_ = true;
};

const SignalSpec& sig(MessageType t, std::uint8_t payload_index) {
  return find_spec(t)->signals[2 + payload_index];
}
float lo(MessageType t, std::uint8_t i) {
  return sig(t, i).min_f();
}
float hi(MessageType t, std::uint8_t i) {
  return sig(t, i).max_f();
}

// A frame of message `m` from `sender` with the given raw payload and a valid CRC, without
// the range checks of pack().
Frame forged(const MessageSpec& m, NodeId sender, std::uint8_t counter, const RawSignals& raw) {
  Frame f;
  f.id = m.id_for(sender);
  f.extended = true;
  f.dlc = kDlc;
  std::uint64_t w = 0;
  for (std::uint8_t i = 1; i < m.signal_count; ++i) {
    const SignalSpec& s = m.signals[i];
    const std::uint64_t mask = (std::uint64_t{1} << s.length) - 1u;
    const std::int64_t v = i == kCounterSignal ? counter : raw[i];
    w |= (static_cast<std::uint64_t>(v) & mask) << s.start_bit;
  }
  for (std::size_t b = 0; b < 8; ++b) f.data[b] = static_cast<std::uint8_t>(w >> (8 * b));
  f.data[0] = frame_crc(f.id, f.data);
  return f;
}

void write(Log& log) {
  using T = MessageType;
  // Nominal traffic, several senders.
  for (NodeId n : {NodeId{1}, NodeId{2}, NodeId{127}}) {
    log.msg(AgentPose{12.34f, -56.78f, 90.0f}, n);
    log.msg(AgentMotion{1.5f, -0.25f, Mode::Formation, n == 1 ? Role::Leader : Role::Follower,
                        n == 1 ? NodeId{0} : NodeId{1}, static_cast<std::uint8_t>(n)},
            n);
    log.msg(Heartbeat{3600, kHealthLocalization | kHealthRangeSensor, Mode::Formation, 0}, n);
  }
  log.msg(Sync{0, 20}, kMasterNodeId);
  log.msg(Sync{1, 20}, kMasterNodeId);
  log.msg(ReshapeCommand{1, ReshapeCase::Gap, Merge::LeftIntoRight, Phase::Reshape, 2.5f, -30.0f},
          1);
  log.msg(ObstacleReport{2, 35.5f, -22.3f, 18.7f, -1.8f}, 1);
  log.msg(GapReport{150.25f, -75.5f, 6.125f}, 1);
  for (NodeId a = 1; a <= 5; ++a) {
    log.msg(SlotAssignment{7, a, static_cast<std::uint8_t>(6 - a), 5}, 1);
  }

  // Every field at its minimum, then at its maximum.
  log.msg(Sync{0, 1}, 0);
  log.msg(Sync{4294967295u, 255}, 0);
  log.msg(ReshapeCommand{0, ReshapeCase::None, Merge::None, Phase::Formation,
                         lo(T::ReshapeCommand, 4), lo(T::ReshapeCommand, 5)},
          1);
  log.msg(ReshapeCommand{255, ReshapeCase::Gap, Merge::RightIntoLeft, Phase::TurnBack,
                         hi(T::ReshapeCommand, 4), hi(T::ReshapeCommand, 5)},
          1);
  log.msg(ObstacleReport{0, lo(T::ObstacleReport, 1), lo(T::ObstacleReport, 2),
                         lo(T::ObstacleReport, 3), lo(T::ObstacleReport, 4)},
          1);
  log.msg(ObstacleReport{15, hi(T::ObstacleReport, 1), hi(T::ObstacleReport, 2),
                         hi(T::ObstacleReport, 3), hi(T::ObstacleReport, 4)},
          1);
  log.msg(GapReport{lo(T::GapReport, 0), lo(T::GapReport, 1), lo(T::GapReport, 2)}, 1);
  log.msg(GapReport{hi(T::GapReport, 0), hi(T::GapReport, 1), hi(T::GapReport, 2)}, 1);
  log.msg(SlotAssignment{0, 1, 1, 1}, 1);
  log.msg(SlotAssignment{255, 127, 127, 127}, 1);
  log.msg(AgentPose{lo(T::AgentPose, 0), lo(T::AgentPose, 1), lo(T::AgentPose, 2)}, 1);
  log.msg(AgentPose{hi(T::AgentPose, 0), hi(T::AgentPose, 1), hi(T::AgentPose, 2)}, 127);
  log.msg(AgentMotion{lo(T::AgentMotion, 0), lo(T::AgentMotion, 1), Mode::Standby, Role::Follower,
                      0, 0},
          1);
  log.msg(AgentMotion{hi(T::AgentMotion, 0), hi(T::AgentMotion, 1), Mode::Failsafe,
                      Role::TemporaryLeader, 127, 127},
          127);
  log.msg(Heartbeat{0, 0, Mode::Standby, 0}, 1);
  log.msg(Heartbeat{1048575, 255, Mode::Failsafe, 255}, 127);

  // Wrapping headings.
  for (float h : {179.99f, 180.0f, -180.0f, 540.0f, -190.0f, 359.9f, -0.04f}) {
    log.msg(AgentPose{0.0f, 0.0f, h}, 3);
    log.msg(ReshapeCommand{2, ReshapeCase::SingleObstacle, Merge::None, Phase::Reshape, 1.0f, h},
            1);
  }

  // Random in-range raw values of every message (exact raw -> physical checks).
  std::mt19937_64 rng(42);
  for (const MessageSpec& m : kMessages) {
    for (int k = 0; k < 12; ++k) {
      RawSignals raw{};
      for (std::uint8_t i = 2; i < m.signal_count; ++i) {
        std::uniform_int_distribution<std::int64_t> d(m.signals[i].raw_min(),
                                                      m.signals[i].raw_max());
        raw[i] = d(rng);
      }
      Frame f;
      if (pack(m, static_cast<NodeId>(rng() % 128), log.next_counter(), raw, f) == Status::Ok) {
        log.frame(f);
      }
    }
  }

  // Frames the decoder must reject, one of each kind.
  Frame good;
  encode(AgentPose{1.0f, 2.0f, 3.0f}, 4, 9, good);
  Frame f = good;
  f.data[5] ^= 0x10;  // bad_crc: payload bit
  log.frame(f);
  f = good;
  f.id ^= 0x01;  // bad_crc: sender node ID bit (the CRC covers the identifier)
  log.frame(f);
  f = good;
  f.id = find_spec(T::AgentMotion)->id_for(4);  // bad_crc: sibling type, same priority
  log.frame(f);
  f = good;
  f.id |= 1u << 12;  // reserved_bits (CRC recomputed: the identifier check comes first)
  f.data[0] = frame_crc(f.id, f.data);
  log.frame(f);
  f = good;
  f.id = make_id(3, static_cast<MessageType>(0x7E), 4);  // unknown_id: type
  f.data[0] = frame_crc(f.id, f.data);
  log.frame(f);
  f = good;
  f.id = make_id(5, T::AgentPose, 4);  // unknown_id: priority
  f.data[0] = frame_crc(f.id, f.data);
  log.frame(f);
  f = good;
  f.dlc = 4;  // wrong_dlc
  log.frame(f);
  f = good;
  f.dlc = 0;
  log.frame(f);
  f = good;
  f.extended = false;  // not_extended
  f.id = 0x123;
  log.frame(f);
  {
    const MessageSpec& motion = *find_spec(T::AgentMotion);
    RawSignals raw{};
    raw[2 + 2] = 9;  // Mode = 9, valid CRC: out_of_range
    log.frame(forged(motion, 6, 1, raw));
    raw[2 + 2] = 0;
    raw[2 + 3] = 3;  // Role = 3
    log.frame(forged(motion, 6, 2, raw));
    const MessageSpec& obs = *find_spec(T::ObstacleReport);
    RawSignals o{};
    o[2 + 2] = 1801;  // LeftEdge 180.1 deg
    log.frame(forged(obs, 1, 3, o));
    const MessageSpec& sync = *find_spec(T::Sync);
    log.frame(forged(sync, 0, 4, RawSignals{}));  // StepMs = 0
  }
  // CAN FD: a secured message with 8 bytes (wrong_dlc), Sync (never FD: can_fd), and a
  // secured frame of 12 bytes (decoded; its MAC is checked only with a key).
  log.raw_line("0C800004##1" + swarm::tools::hex_bytes(good.data.data(), 8));
  log.raw_line("00040000##0" + swarm::tools::hex_bytes(good.data.data(), 8));
  {
    const Cmac mac(AesKey{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16});
    const SecuredFrame s = secure(mac, good, freshness_value(50, 0));
    char id[16];
    std::snprintf(id, sizeof id, "%08X##0", static_cast<unsigned>(s.id));
    log.raw_line(id + swarm::tools::hex_bytes(s.data.data(), s.data.size()));
  }
  log.raw_line("0C800004#R");                 // remote
  log.raw_line("20000080#0000000000000000");  // error frame
  // And traffic goes on.
  log.msg(AgentPose{-1.0f, -2.0f, -3.0f}, 4);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: write_sample_log OUT.log\n";
    return 2;
  }
  std::ofstream out(argv[1]);
  Log log(out);
  write(log);
  out.close();
  if (!out || !log.ok()) {
    std::cerr << "write_sample_log: failed\n";
    return 1;
  }
  return 0;
}
