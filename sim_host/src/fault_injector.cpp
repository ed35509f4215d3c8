#include "sim_host/fault_injector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace swarm::sim {

namespace {

constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();
constexpr std::uint64_t kFaultStream = 0xfa17'0000'0000ull;  // + (fault << 8) + node

std::uint64_t to_ns(double s) {
  if (!std::isfinite(s)) return kNever;
  return static_cast<std::uint64_t>(std::llround(s * 1e9));
}

double round6(double v) {
  return std::round(v * 1e6) / 1e6;
}

std::string uav_list(const std::vector<std::uint32_t>& nodes) {
  std::string s = nodes.size() == 1 ? "UAV " : "UAVs ";
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    if (k > 0) s += ", ";
    s += std::to_string(nodes[k]);
  }
  return s;
}

std::string percent(double p) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g %%", p * 100.0);
  return buf;
}

std::string describe(const Fault& f) {
  const std::string who = uav_list(f.nodes);
  switch (f.kind) {
    case FaultKind::FrameLoss: {
      const std::string from = f.senders.empty() ? "" : " of " + uav_list(f.senders);
      return f.model == LossModel::Random ? "frame loss " + percent(f.loss) + from + " at " + who
                                          : "burst frame loss (Gilbert-Elliott, mean " +
                                                percent(mean_loss(f)) + ")" + from + " at " + who;
    }
    case FaultKind::TxSilent:
      return who + " transmitter silent";
    case FaultKind::Crash:
      return who + " controller crashed" +
             (f.vehicle == CrashedVehicle::Hover ? ", vehicle hovers" : ", vehicle keeps flying");
    case FaultKind::Babble: {
      char id[16];
      std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(f.babble_frame.id));
      return who + " babbling id " + id;
    }
    case FaultKind::BusErrors:
      return who + " bus errors " + percent(f.error_rate);
    case FaultKind::BusOff:
      return who + " bus-off";
    case FaultKind::RangeDropout:
      return who + " range sensor dropout";
    case FaultKind::FixDropout:
      return who + " fix dropout";
    case FaultKind::FixBias:
      return who + " fix bias";
  }
  return "fault";
}

}  // namespace

bool Fault::applies_to(std::size_t agent_index) const {
  return std::binary_search(nodes.begin(), nodes.end(),
                            static_cast<std::uint32_t>(agent_index + 1));
}

bool Fault::loses_from(std::size_t sender_index) const {
  return senders.empty() || std::binary_search(senders.begin(), senders.end(),
                                               static_cast<std::uint32_t>(sender_index + 1));
}

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::FrameLoss:
      return "frame_loss";
    case FaultKind::TxSilent:
      return "tx_silent";
    case FaultKind::Crash:
      return "crash";
    case FaultKind::Babble:
      return "babble";
    case FaultKind::BusErrors:
      return "bus_errors";
    case FaultKind::BusOff:
      return "bus_off";
    case FaultKind::RangeDropout:
      return "range_dropout";
    case FaultKind::FixDropout:
      return "fix_dropout";
    case FaultKind::FixBias:
      return "fix_bias";
  }
  return "unknown";
}

bool supported_in_hosted_mode(FaultKind k) {
  return k != FaultKind::Crash;
}

std::string hosted_mode_problem(const std::vector<Fault>& faults, const std::string& path) {
  for (std::size_t k = 0; k < faults.size(); ++k) {
    const Fault& f = faults[k];
    if (supported_in_hosted_mode(f.kind)) continue;
    return path + ":" + std::to_string(f.line) + ": fault[" + std::to_string(k) + "].kind: \"" +
           to_string(f.kind) +
           "\" is not supported with --hosted (a crash would stop the node's process; kill it "
           "instead: kill -9, with --allow-node-loss); every other fault kind is";
  }
  return {};
}

double burst_state_probability(const Fault& f) {
  const double sum = f.p_enter_burst + f.p_leave_burst;
  return sum > 0.0 ? f.p_enter_burst / sum : 0.0;
}

double mean_loss(const Fault& f) {
  if (f.model == LossModel::Random) return f.loss;
  const double pb = burst_state_probability(f);
  return (1.0 - pb) * f.loss_outside + pb * f.loss_in_burst;
}

double mean_burst_frames(const Fault& f) {
  return f.p_leave_burst > 0.0 ? 1.0 / f.p_leave_burst : std::numeric_limits<double>::infinity();
}

FaultInjector::FaultInjector(const std::vector<Fault>& faults, std::uint64_t seed,
                             std::size_t agents)
    : faults_(faults), agents_(agents) {
  for (const Fault& f : faults_) {
    from_ns_.push_back(to_ns(f.from_s));
    until_ns_.push_back(to_ns(f.until_s));
  }
  channels_.reserve(faults_.size() * agents_);
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    for (std::size_t i = 0; i < agents_; ++i) {
      channels_.push_back(Channel{Rng(seed, kFaultStream + (k << 8) + i), false, 0, {}});
    }
  }
}

bool FaultInjector::active(std::size_t k, std::size_t node, std::uint64_t t_ns) const {
  return node < agents_ && t_ns >= from_ns_[k] && t_ns < until_ns_[k] &&
         faults_[k].applies_to(node);
}

bool FaultInjector::may_transmit(std::size_t node, std::uint64_t t_ns) {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::TxSilent && active(k, node, t_ns)) return false;
  }
  return true;
}

bool FaultInjector::babble(std::size_t node, std::uint64_t t_ns, can::Frame& frame) {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind != FaultKind::Babble || !active(k, node, t_ns)) continue;
    if (channel(k, node).next_babble_ns <= t_ns) {
      frame = faults_[k].babble_frame;
      return true;
    }
  }
  return false;
}

void FaultInjector::babbled(std::size_t node, std::uint64_t t_ns) {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind != FaultKind::Babble || !active(k, node, t_ns)) continue;
    Channel& c = channel(k, node);
    if (c.next_babble_ns > t_ns) continue;
    c.next_babble_ns = t_ns + to_ns(faults_[k].interval_ms * 1e-3);
    ++c.counts.babbled;
    return;
  }
}

std::uint64_t FaultInjector::next_babble_ns(std::size_t node, std::uint64_t t_ns) {
  std::uint64_t next = kNever;
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind != FaultKind::Babble || node >= agents_ || !faults_[k].applies_to(node))
      continue;
    const std::uint64_t at = std::max({t_ns, from_ns_[k], channel(k, node).next_babble_ns});
    if (at < until_ns_[k]) next = std::min(next, at);
  }
  return next;
}

bool FaultInjector::corrupted(std::size_t sender, std::uint64_t t_ns) {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind != FaultKind::BusErrors || !active(k, sender, t_ns)) continue;
    Channel& c = channel(k, sender);
    if (c.rng.uniform() < faults_[k].error_rate) {
      ++c.counts.corrupted;
      return true;
    }
  }
  return false;
}

bool FaultInjector::lost(std::size_t receiver, std::size_t sender, std::uint64_t t_ns) {
  bool lost = false;
  // Every active loss fault draws for every frame of its senders, lost or not: each fault's
  // stream does not depend on the others.
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    const Fault& f = faults_[k];
    if (f.kind != FaultKind::FrameLoss || !active(k, receiver, t_ns) || !f.loses_from(sender))
      continue;
    Channel& c = channel(k, receiver);
    ++c.counts.offered;
    double p = f.loss;
    if (f.model == LossModel::Burst) {
      // The chain moves once per frame offered, then the frame is lost with the probability
      // of the state it moved to.
      const bool was_bad = c.bad;
      c.bad = c.rng.uniform() < (c.bad ? 1.0 - f.p_leave_burst : f.p_enter_burst);
      if (c.bad && !was_bad) ++c.counts.bursts;
      p = c.bad ? f.loss_in_burst : f.loss_outside;
    }
    if (c.rng.uniform() < p) {
      ++c.counts.lost;
      lost = true;
    }
  }
  return lost;
}

bool FaultInjector::forced_bus_off(std::size_t node, std::uint64_t t_ns) {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::BusOff && active(k, node, t_ns)) return true;
  }
  return false;
}

std::uint64_t FaultInjector::restart_ns(std::size_t node, std::uint64_t t_ns) {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::BusErrors && active(k, node, t_ns))
      return to_ns(faults_[k].restart_ms * 1e-3);
  }
  return to_ns(0.1);  // SocketCAN's usual restart-ms 100
}

void FaultInjector::begin_tick(std::uint64_t t_ns) {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::FrameLoss || faults_[k].kind == FaultKind::Babble ||
        faults_[k].kind == FaultKind::BusErrors)
      continue;
    for (std::uint32_t id : faults_[k].nodes) {
      const std::size_t i = id - 1u;
      const bool on = faults_[k].kind == FaultKind::Crash ? i < agents_ && t_ns >= from_ns_[k]
                                                          : active(k, i, t_ns);
      if (on) ++channel(k, i).counts.ticks;
    }
  }
}

const Fault* FaultInjector::crash(std::size_t agent, std::uint64_t t_ns) const {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::Crash && t_ns >= from_ns_[k] && faults_[k].applies_to(agent))
      return &faults_[k];
  }
  return nullptr;
}

bool FaultInjector::fix_dropped(std::size_t agent, std::uint64_t t_ns) const {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::FixDropout && active(k, agent, t_ns)) return true;
  }
  return false;
}

Vec2 FaultInjector::fix_bias(std::size_t agent, std::uint64_t t_ns) const {
  Vec2 b{0.0, 0.0};
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::FixBias && active(k, agent, t_ns)) {
      b.x += faults_[k].bias.x;
      b.y += faults_[k].bias.y;
    }
  }
  return b;
}

bool FaultInjector::range_dropped(std::size_t agent, std::uint64_t t_ns) const {
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    if (faults_[k].kind == FaultKind::RangeDropout && active(k, agent, t_ns)) return true;
  }
  return false;
}

nlohmann::json FaultInjector::json(double end_s) const {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t k = 0; k < faults_.size(); ++k) {
    const Fault& f = faults_[k];
    nlohmann::json j;
    j["kind"] = to_string(f.kind);
    j["line"] = f.line;
    j["nodes"] = f.nodes;
    j["from_s"] = f.from_s;
    j["until_s"] = std::isfinite(f.until_s) ? nlohmann::json(f.until_s) : nlohmann::json(nullptr);
    j["applied"] = f.from_s < end_s;
    j["text"] = describe(f);
    switch (f.kind) {
      case FaultKind::FrameLoss:
        j["model"] = f.model == LossModel::Random ? "random" : "burst";
        if (f.model == LossModel::Random) {
          j["loss"] = f.loss;
        } else {
          j["p_enter_burst"] = f.p_enter_burst;
          j["p_leave_burst"] = f.p_leave_burst;
          j["loss_in_burst"] = f.loss_in_burst;
          j["loss_outside"] = f.loss_outside;
          j["mean_burst_frames"] = round6(mean_burst_frames(f));
        }
        if (!f.senders.empty()) j["senders"] = f.senders;  // absent: every sender
        j["expected_loss"] = round6(mean_loss(f));
        break;
      case FaultKind::Babble:
        j["id"] = f.babble_frame.id;
        j["extended"] = f.babble_frame.extended;
        j["dlc"] = f.babble_frame.dlc;
        j["interval_ms"] = f.interval_ms;
        break;
      case FaultKind::BusErrors:
        j["error_rate"] = f.error_rate;
        j["restart_ms"] = f.restart_ms;
        break;
      case FaultKind::Crash:
        j["vehicle"] = f.vehicle == CrashedVehicle::Hover ? "hover" : "last_setpoint";
        j["hold_s"] = f.hold_s;
        break;
      case FaultKind::FixBias:
        j["bias_m"] = {f.bias.x, f.bias.y};
        break;
      default:
        break;
    }
    nlohmann::json by = nlohmann::json::array();
    std::uint64_t offered = 0, lost = 0;
    for (std::uint32_t id : f.nodes) {
      if (id - 1u >= agents_) continue;
      const FaultCounts& c = channels_[k * agents_ + (id - 1u)].counts;
      nlohmann::json n = {{"agent", id}};
      switch (f.kind) {
        case FaultKind::FrameLoss:
          n["offered"] = c.offered;
          n["lost"] = c.lost;
          if (f.model == LossModel::Burst) n["bursts"] = c.bursts;
          offered += c.offered;
          lost += c.lost;
          break;
        case FaultKind::Babble:
          n["frames"] = c.babbled;
          break;
        case FaultKind::BusErrors:
          n["corrupted"] = c.corrupted;
          break;
        default:
          n["ticks"] = c.ticks;
          break;
      }
      by.push_back(n);
    }
    if (f.kind == FaultKind::FrameLoss) {
      j["measured_loss"] =
          offered == 0
              ? nlohmann::json(nullptr)
              : nlohmann::json(round6(static_cast<double>(lost) / static_cast<double>(offered)));
    }
    j["by_node"] = by;
    out.push_back(j);
  }
  return out;
}

nlohmann::json FaultInjector::events(double end_s,
                                     const std::vector<BusOffEpisode>& bus_off) const {
  nlohmann::json out = nlohmann::json::array();
  for (const Fault& f : faults_) {
    if (!(f.from_s < end_s)) continue;
    const double until = std::min(f.until_s, end_s);
    nlohmann::json e = {{"t_s", f.from_s},
                        {"kind", "fault"},
                        {"severity", "fault"},
                        {"agents", f.nodes},
                        {"text", describe(f) + " (injected)"}};
    if (until > f.from_s) e["duration_s"] = round6(until - f.from_s);
    out.push_back(e);
  }
  for (const BusOffEpisode& b : bus_off) {
    if (b.forced) continue;  // the bus_off fault's own event above marks it
    const double from = static_cast<double>(b.from_ns) * 1e-9;
    const double until = b.until_ns == 0 ? end_s : static_cast<double>(b.until_ns) * 1e-9;
    const std::string who = "UAV " + std::to_string(b.node + 1);
    nlohmann::json e = {
        {"t_s", round6(from)},
        {"kind", "bus_off"},
        {"severity", "fault"},
        {"agent", b.node + 1},
        {"text", who + (b.forced ? " bus-off (injected)" : " bus-off (error counter above 255)")}};
    if (until > from) e["duration_s"] = round6(until - from);
    out.push_back(e);
  }
  std::stable_sort(out.begin(), out.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["t_s"].get<double>() < b["t_s"].get<double>();
  });
  return out;
}

}  // namespace swarm::sim
