#pragma once
// Applies the scenario's faults (sim_host/fault.hpp) as the run goes: the bus model asks it
// through BusFaults, the simulation per tick for the controllers, sensors and vehicles.
//
// Determinism: every random draw comes from the run seed through a stream of its own per
// (fault, node), drawn only while that fault is active for that node, in bus order. So the
// faults of a run are a function of the scenario file and the seed, and a scenario without
// faults draws nothing: the bus and the simulation take the path they took before faults
// existed (the injector is not even installed).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "sim_host/can_bus.hpp"
#include "sim_host/fault.hpp"
#include "sim_host/rng.hpp"

namespace swarm::sim {

// What one fault did to one node over a run.
struct FaultCounts {
  std::uint64_t offered = 0;    // frame_loss: frames the node would have received
  std::uint64_t lost = 0;       // frame_loss: frames it missed
  std::uint64_t bursts = 0;     // frame_loss burst: entries into the bad state
  std::uint64_t babbled = 0;    // babble: frames it put on the bus
  std::uint64_t corrupted = 0;  // bus_errors: its transmissions destroyed
  std::uint64_t ticks = 0;      // silent, bus_off, dropouts, bias: ticks it was applied
};

// The run's faults, asked by the bus (BusFaults) and by the simulation (the controllers, the
// sensors, the vehicles).
class FaultInjector final : public BusFaults {
 public:
  FaultInjector(const std::vector<Fault>& faults, std::uint64_t seed, std::size_t agents);

  const std::vector<Fault>& faults() const { return faults_; }
  // What fault k (index into faults()) did to agent index i so far.
  const FaultCounts& counts(std::size_t fault, std::size_t agent) const {
    return channels_.at(fault * agents_ + agent).counts;
  }

  // --- BusFaults -----------------------------------------------------------------------------
  bool may_transmit(std::size_t node, std::uint64_t t_ns) override;
  bool babble(std::size_t node, std::uint64_t t_ns, can::Frame& frame) override;
  void babbled(std::size_t node, std::uint64_t t_ns) override;
  bool corrupted(std::size_t sender, std::uint64_t t_ns) override;
  bool lost(std::size_t receiver, std::size_t sender, std::uint64_t t_ns) override;
  bool forced_bus_off(std::size_t node, std::uint64_t t_ns) override;
  std::uint64_t restart_ns(std::size_t node, std::uint64_t t_ns) override;
  std::uint64_t next_babble_ns(std::size_t node, std::uint64_t t_ns) override;

  // --- the simulation, at the start of a tick (t_ns = tick * step) ------------------------------
  // Counts the ticks each tick-based fault is applied (metrics.json); once per tick.
  void begin_tick(std::uint64_t t_ns);
  // The crash fault that has stopped agent i's controller by t_ns, or nullptr.
  const Fault* crash(std::size_t agent, std::uint64_t t_ns) const;
  bool fix_dropped(std::size_t agent, std::uint64_t t_ns) const;
  Vec2 fix_bias(std::size_t agent, std::uint64_t t_ns) const;  // sum of the active biases
  bool range_dropped(std::size_t agent, std::uint64_t t_ns) const;

  // metrics.json "faults": each fault as the scenario gave it, with what it did to each node
  // up to end_s; "events" (docs/REPLAY.md): each fault over its window, and each stay of a
  // node in bus-off.
  nlohmann::json json(double end_s) const;
  nlohmann::json events(double end_s, const std::vector<BusOffEpisode>& bus_off) const;

 private:
  struct Channel {  // one (fault, node)
    Rng rng;
    bool bad = false;  // Gilbert-Elliott state
    std::uint64_t next_babble_ns = 0;
    FaultCounts counts;
  };
  bool active(std::size_t fault, std::size_t node, std::uint64_t t_ns) const;
  Channel& channel(std::size_t fault, std::size_t node) {
    return channels_[fault * agents_ + node];
  }

  std::vector<Fault> faults_;
  std::vector<std::uint64_t> from_ns_, until_ns_;
  std::size_t agents_;
  std::vector<Channel> channels_;
};

}  // namespace swarm::sim
