// Prints the bad frames the vcan suite sends with cansend, one per line: NAME ID#DATA.
// Built from the message set, so the "valid but wrong" ones carry correct CRCs.
//
//   attack_frames                          the bad classic frames below (vcan.bad_input)
//   attack_frames attacks classic|secured  issue 12's blind forgeries (attack_set.hpp), one
//                                          per line as NAME and cansend's form (CAN FD:
//                                          ID##<flags><data>)
//   attack_frames attacks classic|secured --candump-log IFACE
//                                          the same frames as a timed `candump -L` log on
//                                          IFACE, for `canplayer -I FILE` (vcan.secured_attacks):
//                                          the ReshapeCommands at 0 s, the SlotAssignment
//                                          tables from 1 s, a leader claim (AgentMotion, then
//                                          AgentPose 5 ms later) every 0.2 s from 2 s to 3.8 s
//
//   unknown_id     our identifier space, a message type that does not exist
//   not_extended   an 11-bit frame
//   reserved_bits  an AgentPose of node 2 with a reserved identifier bit set
//   short_dlc      an AgentPose identifier of node 2 with 2 data bytes
//   bad_crc        an AgentPose of node 2 with its CRC byte altered
//   replay_a/b     the same SlotAssignment "from node 2" twice: the second repeats the counter
//   stale          the same stream with the counter before it: a jump back (resync)
//   own_id_3       a well-formed Heartbeat claiming node 3 (node 3 sees its own ID)
//   error_frame    an error frame (bus-off), which cansend sends for an identifier with
//                  CAN_ERR_FLAG: every node's port counts a bus error
#include <cstdio>
#include <cstring>

#include "attack_set.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/messages.hpp"
#include "candump_format.hpp"

namespace {

void print_wire(const std::string& name, const swarm::can::WireFrame& w) {
  std::printf("%s %08X#%s", name.c_str(), static_cast<unsigned>(w.id), w.fd ? "#1" : "");
  for (std::uint8_t i = 0; i < w.len; ++i) std::printf("%02X", w.data[i]);
  std::printf("\n");
}

void print(const char* name, const swarm::can::Frame& f) {
  std::printf("%s ", name);
  if (f.extended) {
    std::printf("%08X#", static_cast<unsigned>(f.id));
  } else {
    std::printf("%03X#", static_cast<unsigned>(f.id));
  }
  for (std::uint8_t i = 0; i < f.dlc && i < 8; ++i) std::printf("%02X", f.data[i]);
  std::printf("\n");
}

// When canplayer sends each forgery, in microseconds from the start of the log.
std::uint64_t send_time_us(const std::string& name) {
  unsigned e = 0, a = 0, k = 0;
  if (std::sscanf(name.c_str(), "reshape_e%u", &e) == 1) return 10000ull * e;
  if (std::sscanf(name.c_str(), "slots_e%u_%u", &e, &a) == 2)
    return 1000000ull + 10000ull * (e * 5 + a - 1);
  if (std::sscanf(name.c_str(), "claim_pose_%u", &k) == 1)
    return 2000000ull + 200000ull * (k - 1) + 5000;
  if (std::sscanf(name.c_str(), "claim_%u", &k) == 1) return 2000000ull + 200000ull * (k - 1);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace swarm::can;
  if (argc == 3 && std::strcmp(argv[1], "attacks") == 0 &&
      (std::strcmp(argv[2], "classic") == 0 || std::strcmp(argv[2], "secured") == 0)) {
    swarm::attack::Named frames;
    if (!swarm::attack::forgeries(std::strcmp(argv[2], "secured") == 0, frames)) return 1;
    for (const auto& [name, w] : frames) print_wire(name, w);
    return 0;
  }
  if (argc == 5 && std::strcmp(argv[1], "attacks") == 0 &&
      (std::strcmp(argv[2], "classic") == 0 || std::strcmp(argv[2], "secured") == 0) &&
      std::strcmp(argv[3], "--candump-log") == 0) {
    swarm::attack::Named frames;
    if (!swarm::attack::forgeries(std::strcmp(argv[2], "secured") == 0, frames)) return 1;
    for (const auto& [name, w] : frames) {
      const std::uint8_t flags = w.fd ? swarm::tools::kFdFlagBrs : 0;
      std::printf("%s\n",
                  swarm::tools::format_candump_line(send_time_us(name), argv[4], w, flags).c_str());
    }
    return 0;
  }
  if (argc != 1) {
    std::fprintf(stderr, "usage: attack_frames [attacks classic|secured [--candump-log IFACE]]\n");
    return 2;
  }
  Frame pose;
  if (encode(AgentPose{10.0f, -5.0f, 0.0f}, 2, 7, pose) != Status::Ok) return 1;

  Frame f = pose;
  f.id = make_id(3, static_cast<MessageType>(0x3F), 2);
  print("unknown_id", f);

  f = {};
  f.id = 0x123;
  f.extended = false;
  f.dlc = 4;
  f.data = {0xDE, 0xAD, 0xBE, 0xEF};
  print("not_extended", f);

  f = pose;
  f.id |= 1u << kReservedShift;
  print("reserved_bits", f);

  f = pose;
  f.dlc = 2;
  print("short_dlc", f);

  f = pose;
  f.data[0] ^= 0x5A;
  print("bad_crc", f);

  Frame slot;
  if (encode(SlotAssignment{200, 2, 2, 5}, 2, 9, slot) != Status::Ok) return 1;
  print("replay_a", slot);
  print("replay_b", slot);
  if (encode(SlotAssignment{200, 2, 2, 5}, 2, 8, slot) != Status::Ok) return 1;
  print("stale", slot);

  Frame hb;
  if (encode(Heartbeat{1, kHealthLocalization | kHealthRangeSensor, Mode::Formation, 0}, 3, 0,
             hb) != Status::Ok)
    return 1;
  print("own_id_3", hb);
  std::printf("error_frame 20000040#0000000000000000\n");
  return 0;
}
