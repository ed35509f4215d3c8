// preempt_filter: issue 12's counter pre-emption as a filter between can-utils, for
// vcan.secured_attacks:
//
//   stdbuf -oL candump -L vcan2 | preempt_filter FROM TO | tee preempt.log | canplayer -t
//
// Reads a live `candump -L` capture on stdin, follows the run's tick by the SYNC frames in it
// and, for every AgentPose of the leader (node 1) heard while FROM <= tick <= TO, writes its
// pre-emption (attack_set.hpp: the sender's next counter and freshness value, the pose 30 m to
// the left, the heard frame's tag) on stdout as a `candump -L` line, flushed, for canplayer to
// send at once. It is the one attack that cannot be built offline: the forgery copies a frame
// it has just heard and must be on the bus before the leader's next one (5 ticks, 100 ms at
// --realtime 1), and one cansend costs 0.2 to 1 s inside user-mode Linux.
//
// Frames it wrote come back through candump; it skips them (it must not pre-empt its own
// forgeries). Exits 0 at the first SYNC after TO, at the end of its input, or after 10 s without
// input (the run is over or never started); 1 when stdout fails; 2 usage.
#include <poll.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <deque>
#include <iostream>
#include <string>

#include "attack_set.hpp"
#include "can_protocol/identifier.hpp"
#include "can_protocol/message_set.hpp"
#include "can_protocol/messages.hpp"
#include "candump_format.hpp"

namespace {

bool read_number(const char* s, std::uint32_t& out) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(s, &end, 10);
  if (end == s || *end != '\0' || v > 0xFFFFFFFFul) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}

// One line from stdin, waiting at most 10 s for it; false at the end or on silence.
bool next_line(std::string& line) {
  pollfd p{STDIN_FILENO, POLLIN, 0};
  if (std::cin.rdbuf()->in_avail() <= 0 && ::poll(&p, 1, 10000) <= 0) return false;
  return static_cast<bool>(std::getline(std::cin, line));
}

}  // namespace

int main(int argc, char** argv) {
  std::uint32_t from = 0, to = 0;
  if (argc != 3 || !read_number(argv[1], from) || !read_number(argv[2], to) || from > to) {
    std::fprintf(stderr,
                 "usage: stdbuf -oL candump -L IFACE | preempt_filter FROM_TICK TO_TICK"
                 " | canplayer -t\n");
    return 2;
  }
  std::ios::sync_with_stdio(false);
  std::deque<std::string> written;  // the tokens of the last forgeries, to skip their echo
  std::uint32_t tick = 0;
  bool have_tick = false;
  unsigned heard = 0, forged = 0;
  std::string line, error;
  while (next_line(line)) {
    swarm::tools::CandumpRecord rec;
    if (!swarm::tools::parse_candump_line(line, rec, error) || !rec.extended) continue;
    const swarm::can::WireFrame w = rec.wire();
    swarm::can::Frame block = w.classic();
    if (w.len < swarm::can::kMaxDlc) continue;
    block.dlc = swarm::can::kMaxDlc;
    swarm::can::Message m;
    if (swarm::can::decode(block, m) != swarm::can::Status::Ok) continue;
    if (m.type == swarm::can::MessageType::Sync) {
      tick = m.sync.tick;
      have_tick = true;
      if (tick > to) break;
      continue;
    }
    if (!have_tick || tick < from || m.type != swarm::can::MessageType::AgentPose || m.sender != 1)
      continue;
    const std::string token = swarm::tools::format_candump_frame(w);
    bool ours = false;
    for (const auto& t : written) ours = ours || t == token;
    if (ours) continue;
    ++heard;
    swarm::can::WireFrame out;
    if (!swarm::attack::preempt(w, out)) continue;
    const std::uint8_t flags = out.fd ? swarm::tools::kFdFlagBrs : 0;
    // canplayer -t ignores the timestamp; the heard frame's keeps the log readable.
    std::cout << swarm::tools::format_candump_line(rec.t_us, rec.iface, out, flags) << std::endl;
    if (!std::cout) return 1;
    written.push_back(swarm::tools::format_candump_frame(out));  // echoes carry other flags
    if (written.size() > 8) written.pop_front();
    ++forged;
  }
  std::fprintf(stderr, "preempt_filter: last tick %u, heard %u leader poses, wrote %u forgeries\n",
               tick, heard, forged);
  return 0;
}
