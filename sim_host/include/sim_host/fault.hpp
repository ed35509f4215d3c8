#pragma once
// A fault injected into a run: one [[fault]] entry of the scenario (scenarios/README.md,
// "Faults"). sim_host/fault_injector.hpp applies them.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "can_protocol/frame.hpp"
#include "sim_host/geometry.hpp"

namespace swarm::sim {

enum class FaultKind {
  FrameLoss,     // receivers miss frames: random or in bursts (Gilbert-Elliott)
  TxSilent,      // a node's transmitter is silent (it still receives)
  Crash,         // a node's controller stops for good; its vehicle loses its setpoints
  Babble,        // a node floods the bus with a high-priority identifier
  BusErrors,     // a node's transmissions are destroyed by bus errors (error counters, bus-off)
  BusOff,        // a node is off the bus (neither sends nor receives) over the window
  RangeDropout,  // the range sensor's scan is invalid
  FixDropout,    // the localization fix is invalid
  FixBias,       // the localization fix is offset by a constant vector
};

enum class LossModel { Random, Burst };

// What a crashed node's vehicle does. Hover: its autopilot holds the last setpoint for hold_s
// (an offboard-loss timeout, PX4's COM_OF_LOSS_T) and then brakes to a hover where it is
// (the offboard-loss action "hold"). LastSetpoint: it keeps flying the last setpoint.
enum class CrashedVehicle { Hover, LastSetpoint };

inline constexpr double kUntilEnd = std::numeric_limits<double>::infinity();

struct Fault {
  FaultKind kind = FaultKind::FrameLoss;
  std::uint32_t line = 0;            // line of its [[fault]] header in the scenario file
  std::vector<std::uint32_t> nodes;  // agent IDs (1-based), ascending, without repeats
  double from_s = 0.0;
  double until_s = kUntilEnd;

  // frame_loss
  LossModel model = LossModel::Random;
  double loss = 0.0;           // random: probability that a receiver misses a frame
  double p_enter_burst = 0.0;  // burst: good -> bad state, per frame offered to the receiver
  double p_leave_burst = 0.0;  // burst: bad -> good
  double loss_in_burst = 1.0;  // burst: loss probability in the bad state
  double loss_outside = 0.0;   // burst: loss probability in the good state
  // The senders whose frames are lost (agent IDs, ascending; empty = every sender): a receiver
  // deaf to one node only, as behind a connector or a filter that drops that node's IDs.
  std::vector<std::uint32_t> senders;

  // babble
  can::Frame babble_frame{};
  double interval_ms = 0.0;  // between the starts of two babble frames; 0 = back to back

  // bus_errors
  double error_rate = 0.0;    // probability that a transmission attempt is destroyed
  double restart_ms = 100.0;  // bus-off to restart (SocketCAN restart-ms), 0 = never
  // crash
  CrashedVehicle vehicle = CrashedVehicle::Hover;
  double hold_s = 0.5;

  // fix_bias
  Vec2 bias{0.0, 0.0};

  bool applies_to(std::size_t agent_index) const;
  // frame_loss: whether frames sent by the node at `sender_index` are subject to it.
  bool loses_from(std::size_t sender_index) const;
  bool active_at(double t_s) const { return t_s >= from_s && t_s < until_s; }
};

const char* to_string(FaultKind k);

// Whether hosted-nodes mode (swarm_sim --hosted, docs/HOSTED_NODES.md) can apply the fault:
// there the bus model, the sensors and every node's CAN port stay in the simulator (each
// tick's record carries the port to the node's firmware), so every fault applies as
// in-process but crash (the node's process would have to stop: kill it instead).
bool supported_in_hosted_mode(FaultKind k);
// "" or the error for the first fault hosted mode cannot apply:
// "x.toml:41: fault[0].kind: \"crash\" is not supported with --hosted (...)".
std::string hosted_mode_problem(const std::vector<Fault>& faults, const std::string& path);

// The Gilbert-Elliott chain's analytic figures (a fault with model Burst): the stationary
// probability of the bad state p / (p + r), the mean loss pi_G h_G + pi_B h_B, and the mean
// length of a bad-state sojourn in frames 1 / r.
double burst_state_probability(const Fault& f);
double mean_loss(const Fault& f);
double mean_burst_frames(const Fault& f);

}  // namespace swarm::sim
