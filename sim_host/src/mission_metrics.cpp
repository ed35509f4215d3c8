#include "sim_host/mission_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "can_protocol/message_set.hpp"
#include "sim_host/run_recorder.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim {
namespace {

double round6(double v) {
  return std::round(v * 1e6) / 1e6;
}

nlohmann::json time_or_null(double t) {
  return t < 0 ? nlohmann::json(nullptr) : nlohmann::json(round6(t));
}

}  // namespace

std::size_t acting_leader(const Simulation& sim, std::size_t previous) {
  std::size_t best = previous;
  int best_votes = -1;
  for (std::size_t i = 0; i < sim.agents(); ++i) {
    if (sim.crashed(i) || sim.agent(i).status().role != can::Role::Leader) continue;
    int votes = 0;
    for (std::size_t j = 0; j < sim.agents(); ++j) {
      if (j != i && !sim.crashed(j) && sim.agent(j).status().leader == i + 1) ++votes;
    }
    if (votes > best_votes) {
      best = i;
      best_votes = votes;
    }
  }
  return best;
}

void MissionMetrics::follow_leader(const Simulation& sim) {
  if (!initialised_) init(sim);
  leader_ = acting_leader(sim, leader_);
}

void MissionMetrics::init(const Simulation& sim) {
  const Scenario& s = sim.scenario();
  initialised_ = true;
  dt_ = sim.dt_s();
  start_x_ = s.start.x;
  start_y_ = s.start.y;
  const Vec2 first = s.route.empty() ? Vec2{s.start.x + 1.0, s.start.y} : s.route.front();
  const double len = std::hypot(first.x - s.start.x, first.y - s.start.y);
  if (len > 1e-9) {
    route_ux_ = (first.x - s.start.x) / len;
    route_uy_ = (first.y - s.start.y) / len;
  }
  has_obstacles_ = !s.obstacles.empty();
  zone_begin_ = 1e300;
  zone_end_ = -1e300;
  for (const Obstacle& o : s.obstacles) {
    for (const Vec2& v : o.vertices) {
      const double a = (v.x - start_x_) * route_ux_ + (v.y - start_y_) * route_uy_;
      zone_begin_ = std::min(zone_begin_, a);
      zone_end_ = std::max(zone_end_, a);
    }
  }
  max_slot_error_.assign(sim.agents(), 0.0);
  path_.assign(sim.agents(), 0.0);
  follow_.assign(sim.agents(), {});
  for (std::size_t i = 0; i < sim.agents(); ++i) {
    last_x_.push_back(sim.world().vehicle(i).position.x);
    last_y_.push_back(sim.world().vehicle(i).position.y);
  }
}

void MissionMetrics::sample(const Simulation& sim) {
  follow_leader(sim);
  errors_.resize(sim.agents());  // kept: no allocation per tick
  for (std::size_t i = 0; i < errors_.size(); ++i) errors_[i] = slot_error_m(sim, i, leader_);
  sample(sim, errors_);
}

void MissionMetrics::sample(const Simulation& sim, std::span<const double> slot_errors_m) {
  if (!initialised_) init(sim);
  for (std::size_t i = 0; i < sim.agents(); ++i) sample_agent(sim, i, slot_errors_m[i]);
  sample_swarm(sim, slot_errors_m);
}

void MissionMetrics::sample_agent(const Simulation& sim, std::size_t i, double slot_error_m) {
  const World& w = sim.world();
  const Vec2 p = w.vehicle(i).position;
  path_[i] += std::hypot(p.x - last_x_[i], p.y - last_y_[i]);
  last_x_[i] = p.x;
  last_y_[i] = p.y;
  // A crashed agent (a fault) is out of the mission: the survivors' figures are measured
  // (a wreck left before or inside the obstacles must not keep the swarm from leaving them).
  if (sim.crashed(i)) return;
  max_slot_error_[i] = std::max(max_slot_error_[i], slot_error_m);
  const fw::ControllerStatus& st = sim.agent(i).status();
  if (st.leader != 0 && st.leader <= sim.agents()) {
    const int followed = static_cast<int>(st.leader);
    std::vector<std::pair<int, StreamingStats>>& series = follow_[i];
    auto it = std::lower_bound(series.begin(), series.end(), followed,
                               [](const auto& e, int id) { return e.first < id; });
    if (it == series.end() || it->first != followed) it = series.insert(it, {followed, {}});
    it->second.add(distance(p, w.vehicle(st.leader - 1u).position));
  }
}

void MissionMetrics::sample_swarm(const Simulation& sim, std::span<const double> slot_errors_m) {
  const double t = sim.time_s();
  last_t_ = t;
  const World& w = sim.world();
  const double tolerance = sim.scenario().slot_tolerance_m;
  bool all_past = true, any_in = false, all_in_slot = true;
  double worst = 0.0;
  for (std::size_t i = 0; i < sim.agents(); ++i) {
    if (sim.crashed(i)) continue;
    const Vec2 p = w.vehicle(i).position;
    const double along = (p.x - start_x_) * route_ux_ + (p.y - start_y_) * route_uy_;
    if (along < zone_end_) all_past = false;
    if (along >= zone_begin_) any_in = true;
    const double err = slot_errors_m[i];
    worst = std::max(worst, err);
    if (err > tolerance) all_in_slot = false;
  }
  if (has_obstacles_) {
    if (entry_t_ < 0 && any_in) entry_t_ = t;
    if (exit_t_ < 0 && all_past) exit_t_ = t;
  }
  const bool after_exit = !has_obstacles_ || exit_t_ >= 0;
  if (!all_in_slot || !after_exit) last_bad_t_ = t;
  if (all_in_slot && after_exit) {
    if (in_since_ < 0) {
      in_since_ = t;
      in_max_error_ = 0.0;
    }
    in_max_error_ = std::max(in_max_error_, worst);
    // Half a tick of slack: t - in_since_ is a multiple of the step, in floating point.
    if (reform_t_ < 0 && t - in_since_ >= kFormationHold_s - 0.5 * dt_) {
      reform_t_ = in_since_;
      after_reform_max_error_ = in_max_error_;
    }
  } else {
    in_since_ = -1.0;
  }
  if (reform_t_ >= 0) after_reform_max_error_ = std::max(after_reform_max_error_, worst);
  if (destination_t_ < 0 && sim.agent(leader_).status().route_done) destination_t_ = t;
}

nlohmann::json MissionMetrics::json(const Simulation& sim) const {
  nlohmann::json m;
  m["gap_entry_t_s"] = time_or_null(entry_t_);
  m["gap_exit_t_s"] = time_or_null(exit_t_);
  m["time_through_gap_s"] = entry_t_ >= 0 && exit_t_ >= 0
                                ? nlohmann::json(round6(exit_t_ - entry_t_))
                                : nlohmann::json(nullptr);
  // Back in formation (mission_metrics.hpp): from the first time after the exit at which
  // every follower's true slot error stayed within the tolerance for the hold time.
  const bool regained = reform_t_ >= 0;
  m["formation_regained"] = regained;
  m["slot_tolerance_m"] = sim.scenario().slot_tolerance_m;
  m["formation_hold_s"] = kFormationHold_s;
  m["formation_regained_definition"] =
      "first time after gap_exit_t_s from which every follower's true slot error (true "
      "position vs its slot around the true leader pose) stays within slot_tolerance_m for "
      "formation_hold_s";
  m["reformation_t_s"] = regained ? nlohmann::json(round6(reform_t_)) : nlohmann::json(nullptr);
  m["reformation_after_exit_s"] = regained && exit_t_ >= 0
                                      ? nlohmann::json(round6(reform_t_ - exit_t_))
                                      : nlohmann::json(nullptr);
  // Whether it then held to the end of the run (the reformation time's former definition),
  // and the largest slot error of any follower from the reformation on.
  m["formation_held_to_end"] = regained && last_bad_t_ < reform_t_;
  m["max_slot_error_after_reformation_m"] =
      regained ? nlohmann::json(round6(after_reform_max_error_)) : nlohmann::json(nullptr);
  m["destination_t_s"] = time_or_null(destination_t_);
  nlohmann::json pairs = nlohmann::json::array();
  for (std::size_t i = 0; i < follow_.size(); ++i) {
    for (const auto& [followed, d] : follow_[i]) {
      pairs.push_back({{"agent", static_cast<int>(i + 1)},
                       {"followed", followed},
                       {"samples", d.count()},
                       {"min", round6(d.min())},
                       {"max", round6(d.max())},
                       {"mean", round6(d.mean())},
                       {"median", round6(d.quantile(0.5))},
                       {"p25", round6(d.quantile(0.25))},
                       {"p75", round6(d.quantile(0.75))}});
    }
  }
  m["follow_distance"] = pairs;
  // Streaming statistics (memory independent of the run's length): samples, min, max and
  // mean exact; median and quartiles within this relative accuracy of the exact ones.
  m["follow_distance_quantile_relative_accuracy"] = StreamingStats::kRelativeAccuracy;
  // Extra path: beyond the leader's, which flies the route (every slot of a V moving straight
  // covers the leader's distance).
  nlohmann::json agents = nlohmann::json::array();
  for (std::size_t i = 0; i < path_.size(); ++i) {
    agents.push_back({{"id", i + 1},
                      {"path_length_m", round6(path_[i])},
                      {"extra_path_m", round6(path_[i] - path_[0])},
                      {"max_slot_error_m", round6(max_slot_error_[i])}});
  }
  m["agents"] = agents;
  return m;
}

}  // namespace swarm::sim
