#pragma once
// swarm_decode --key: checks the MAC and freshness of the secured frames of a candump log as a
// receiver on the bus would (can_protocol/secured_frame.hpp), with one freshness receiver per
// sender and message. The receiver's own tick, in ticks of the fixed step, comes from the log
// itself, never from the wall clock:
//
//   - a log with Sync frames (a candump capture of hosted nodes): the tick of the latest Sync.
//     The lockstep master sends SYNC(k), then the frames its bus model completed in tick k, so
//     every frame between SYNC(k) and SYNC(k+1) was sent in tick k or before; the capture's
//     timestamps (wall-clock time, which under load runs many ticks ahead of the lockstep, or
//     behind it at full speed) are not used, and a line without one is judged too;
//   - a log without Sync frames (the simulator's frames.log, whose timestamps are simulated
//     time): tick = (t - origin) / step, rounded to the nearest tick.
#include <cstdint>
#include <map>
#include <string>

#include "can_protocol/cmac.hpp"
#include "can_protocol/freshness.hpp"
#include "candump_format.hpp"

namespace swarm::tools {

class MacVerifier {
 public:
  MacVerifier(const swarm::can::AesKey& key, std::uint32_t step_ms, std::uint64_t origin_us)
      : mac_(key), step_us_(step_ms * 1000ull), origin_us_(origin_us) {}

  // A Sync frame's tick: the clock of every later frame.
  void on_sync(std::uint32_t tick);

  // The verdict on a secured CAN FD frame (12 bytes, its block decoded): "authentic",
  // "stale", "out_of_window", "bad_mac", or "no_time" when the record has no timestamp and no
  // Sync came before it.
  std::string check(const CandumpRecord& rec);

 private:
  bool own_tick(const CandumpRecord& rec, std::uint32_t& tick) const;

  swarm::can::Cmac mac_;
  std::uint64_t step_us_;
  std::uint64_t origin_us_;
  bool synced_ = false;
  std::uint32_t sync_tick_ = 0;
  std::map<std::uint32_t, swarm::can::FreshnessReceiver> fresh_;  // by identifier
};

}  // namespace swarm::tools
