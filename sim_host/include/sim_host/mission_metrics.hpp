#pragma once
// The mission's figures of merit, from ground truth, as the DFRPSR paper reports them:
// when the swarm entered and left the obstacles, when it was back in formation, how far each
// agent kept from the agent it followed (Figures 2b, 2c, 3), path lengths, time to destination.
//
// Back in formation (docs/ALGORITHM.md, "Formation regained"): the first time, once every agent
// is past the obstacles, from which every follower's slot error stays within the slot
// tolerance for kFormationHold_s. Slot errors are true positions against the slots around the
// true leader pose, so sensor noise counts only through what the vehicles really did; the
// hold keeps a swarm that merely sweeps through the tolerance from counting as re-formed, and
// an event long after (the approach to the destination, a second obstacle) no longer moves
// the reformation time, as "within tolerance to the end of the run" did. That older reading
// is kept as formation_held_to_end, with the largest slot error after the reformation.
//
// Around the real leader (issue 11): every figure is measured around the agent acting as the
// swarm's leader at that step (acting_leader()), not agent 1: after a leader loss the V, the
// slot errors and the destination are the successor's. Crashed agents are out of the mission:
// entry and exit of the obstacles are the survivors'.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <utility>
#include <vector>

#include "sim_host/streaming_stats.hpp"

namespace swarm::sim {

class Simulation;

// The index of the agent acting as the swarm's leader this step, from what every controller
// reports (its status: the trace's role column and the agent it follows): among the agents
// that are not crashed and report Role::Leader, the one the most others follow (ties: the
// lowest index). Two report it only while a partition lasts or for the state period after it
// heals (docs/ALGORITHM.md "Leader loss"): the one leading nobody is not the swarm's. When
// none reports it (every survivor in failsafe before an election), `previous` stays.
std::size_t acting_leader(const Simulation& sim, std::size_t previous);

class MissionMetrics {
 public:
  static constexpr double kFormationHold_s = 5.0;

  // Once per tick before sample(sim, errors): the acting leader of this step (acting_leader).
  void follow_leader(const Simulation& sim);
  std::size_t leader() const { return leader_; }

  void sample(const Simulation& sim);  // follow_leader(), the slot errors, and sample() below
  // The same with every agent's slot_error_m(sim, i, leader()) already worked out (the
  // recorder has it): sample_agent() for every agent, then sample_swarm().
  void sample(const Simulation& sim, std::span<const double> slot_errors_m);
  // The two halves of that, for a caller that spreads the agents over threads: what concerns
  // agent i alone (its path, its largest slot error, the distance to the agent it follows),
  // safe for distinct agents at once after follow_leader(); then, on one thread, what
  // concerns the whole swarm at this step.
  void sample_agent(const Simulation& sim, std::size_t i, double slot_error_m);
  void sample_swarm(const Simulation& sim, std::span<const double> slot_errors_m);
  nlohmann::json json(const Simulation& sim) const;

 private:
  void init(const Simulation& sim);

  std::vector<double> errors_;  // sample(sim)'s slot errors

  std::size_t leader_ = 0;  // index of the acting leader (agent 1 until another acts)
  bool initialised_ = false;
  bool has_obstacles_ = false;
  double route_ux_ = 1.0, route_uy_ = 0.0, start_x_ = 0.0, start_y_ = 0.0;
  double zone_begin_ = 0.0, zone_end_ = 0.0;  // obstacles' extent along the route, from the start
  double entry_t_ = -1.0, exit_t_ = -1.0;
  double last_bad_t_ = -1.0;   // last time, after the exit, some agent was out of its slot
  double in_since_ = -1.0;     // since when, after the exit, every agent is in its slot
  double in_max_error_ = 0.0;  // the largest slot error since in_since_
  double reform_t_ = -1.0;     // the first in_since_ that lasted kFormationHold_s
  double after_reform_max_error_ = 0.0;
  double destination_t_ = -1.0;
  double last_t_ = 0.0, dt_ = 0.0;
  // follow_[i]: agent i + 1's distances to each agent it has followed, by that agent's id
  // (ascending). A flat list per agent (mostly one entry), so agent i's sample touches agent
  // i's memory only.
  std::vector<std::vector<std::pair<int, StreamingStats>>> follow_;
  std::vector<double> max_slot_error_;
  std::vector<double> path_;
  std::vector<double> last_x_, last_y_;
};

}  // namespace swarm::sim
