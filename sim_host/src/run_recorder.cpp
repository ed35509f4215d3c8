#include "sim_host/run_recorder.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <utility>

#include "can_protocol/status.hpp"
#include "firmware/formation.hpp"
#include "sim_host/diagnostics_json.hpp"
#include "sim_host/fixed_format.hpp"

namespace swarm::sim {
namespace {

std::string join(const std::string& dir, const char* name) {
  return (std::filesystem::path(dir) / name).string();
}

// Rounded to a decimal quantum (1e-6, 1e-9) so the JSON prints short, exact-looking numbers.
double round_to(double v, double q) {
  return std::round(v / q) / std::round(1.0 / q);
}

// One trace.csv line assembled with std::to_chars and format_fixed (the same characters as
// to_chars' fixed form, faster: sim_host/fixed_format.hpp), which format a double with a
// fixed precision exactly as printf("%.Nf") does (C locale) at a fraction of its cost: the
// trace was the largest share of a whole run.
class CsvLine {
 public:
  // Assembled in a buffer on the stack and stored into `text` by finish(), in one copy (its
  // capacity stays, so a reused buffer allocates nothing once it has held the longest line).
  explicit CsvLine(std::string& text) : text_(text) {}
  CsvLine& fixed(double v, int precision) {
    end_ = format_fixed(field(), line_ + sizeof line_, v, precision);
    return *this;
  }
  CsvLine& integer(unsigned long long v) {
    end_ = std::to_chars(field(), line_ + sizeof line_, v).ptr;
    return *this;
  }
  void finish() {
    *end_++ = '\n';
    text_.assign(line_, end_);
  }

 private:
  // 309 integer digits (DBL_MAX), sign, point and the precision: every double fits in this.
  static constexpr std::size_t kFieldChars = 352;
  static constexpr std::size_t kMaxFields = 24;
  // Where the next field goes, after its comma.
  char* field() {
    if (end_ != line_) *end_++ = ',';
    if (static_cast<std::size_t>(line_ + sizeof line_ - end_) < kFieldChars + 1)
      throw std::logic_error("trace.csv: more fields in a line than CsvLine holds");
    return end_;
  }
  char line_[kMaxFields * (kFieldChars + 1) + 1];
  char* end_ = line_;
  std::string& text_;
};

// slot_error_m() with the leader's pose and the V read once for all agents.
struct SlotFrame {
  SlotFrame(const Simulation& sim, std::size_t leader_index)
      : index(leader_index),
        leader(sim.world().vehicle(leader_index)),
        shape(formation_shape(sim.scenario())),
        c(std::cos(leader.heading_rad)),
        s(std::sin(leader.heading_rad)) {}
  double error_m(const Simulation& sim, std::size_t i) const {
    if (i == index) return 0.0;
    const fw::Offset o =
        fw::slot_offset(sim.agent(i).slots().slot_of(static_cast<can::NodeId>(i + 1)), shape);
    const Vec2 slot{leader.position.x + c * o.forward_m - s * o.left_m,
                    leader.position.y + s * o.forward_m + c * o.left_m};
    return distance(sim.world().vehicle(i).position, slot);
  }
  std::size_t index;
  const VehicleState& leader;
  fw::VShape shape;
  double c, s;
};

}  // namespace

void RunRecorder::Stat::add(double v) {
  sum += v;
  sum_sq += v * v;
  max = std::max(max, v);
  ++n;
}

nlohmann::json RunRecorder::Stat::json() const {
  if (n == 0) return {{"samples", 0}};
  const double mean = sum / static_cast<double>(n);
  return {{"samples", n},
          {"mean", round_to(mean, 1e-6)},
          {"rms", round_to(std::sqrt(sum_sq / static_cast<double>(n)), 1e-6)},
          {"max", round_to(max, 1e-6)}};
}

double slot_error_m(const Simulation& sim, std::size_t i, std::size_t leader) {
  return SlotFrame(sim, leader).error_m(sim, i);
}

RunRecorder::RunRecorder(const Simulation& sim, RecorderOptions options)
    : options_(std::move(options)) {
  std::error_code ec;
  std::filesystem::create_directories(options_.out_dir, ec);
  if (ec) throw std::runtime_error(options_.out_dir + ": cannot create: " + ec.message());
  remove_earlier_outputs(options_.out_dir, false);
  log_path_ = join(options_.out_dir, "frames.log");
  trace_path_ = join(options_.out_dir, "trace.csv");
  metrics_path_ = join(options_.out_dir, "metrics.json");
  if (!log_file_.open(log_path_ + kPartialSuffix))
    throw std::runtime_error("candump log: cannot create '" + log_path_ + kPartialSuffix + "'");
  log_ = std::make_unique<CandumpLogWriter>(log_stream_, sim.scenario().interface);
  if (options_.trace) {
    if (!trace_file_.open(trace_path_ + kPartialSuffix))
      throw std::runtime_error(trace_path_ + kPartialSuffix + ": cannot create");
    trace_ << "tick,t_s,agent,x_m,y_m,vx_mps,vy_mps,heading_deg,mode,role,leader,slot,"
              "setpoint_vx_mps,setpoint_vy_mps,slot_error_m,rx_rejected,tx_refused\n";
  }
  slot_error_by_agent_.resize(sim.agents());
  agent_samples_.resize(sim.agents());
  if (options_.trace)
    for (std::vector<std::string>& rows : trace_rows_) rows.resize(sim.agents());
  path_length_.assign(sim.agents(), 0.0);
  for (std::size_t i = 0; i < sim.agents(); ++i)
    last_position_.push_back(sim.world().vehicle(i).position);
}

RunRecorder::~RunRecorder() = default;

void RunRecorder::sample(const Simulation& sim) {
  const double t = sim.time_s();
  const World& w = sim.world();
  const std::size_t n = sim.agents();
  mission_.follow_leader(sim);
  const SlotFrame slots(sim, mission_.leader());
  const bool steady = t >= options_.settle_s;
  std::vector<std::string>& rows = trace_rows_[filling_];
  // Per agent on the simulation's threads: what depends on agent i alone, and its closest
  // partner j > i (the first one, as a scan in (i, j) order finds it). Then merged in index
  // order below, so every sum, minimum and trace row comes out as a serial loop makes it.
  const auto agent = [&](std::size_t i) {
    AgentSample& a = agent_samples_[i];
    const VehicleState& v = w.vehicle(i);
    const bool crashed = sim.crashed(i);
    a.slot_error_m = slots.error_m(sim, i);
    a.clearance_m = w.clearance(v.position);
    a.min_separation_m = 1e300;
    a.min_separation_with = 0;
    a.separation_violations = 0;
    // The square root only for a pair that may be the closest yet or inside the bound: sqrt
    // is monotonic, so a square above the closest's square cannot give a smaller distance,
    // and one above the bound's square (with a margin far beyond rounding) cannot break it.
    // The distances compared are distance()'s, bit for bit, in the same order.
    const double bound = sim.scenario().separation_m;
    const double bound_sq = bound * bound * (1.0 + 1e-9);
    double closest_sq = std::numeric_limits<double>::infinity();
    for (std::size_t j = i + 1; j < n; ++j) {
      if (crashed && sim.crashed(j)) continue;  // two wrecks are nobody's separation
      const Vec2 delta = v.position - w.vehicle(j).position;
      const double d_sq = dot(delta, delta);
      if (d_sq > closest_sq && d_sq > bound_sq) continue;
      const double d = std::sqrt(d_sq);  // = distance(v.position, w.vehicle(j).position)
      if (d < a.min_separation_m) {
        a.min_separation_m = d;
        a.min_separation_with = j;
        closest_sq = d_sq;
      }
      if (d < bound) ++a.separation_violations;
    }
    // Agent i's own series: its path, its slot error statistics, its mission figures.
    path_length_[i] += distance(v.position, last_position_[i]);
    last_position_[i] = v.position;
    if (i > 0 && i != mission_.leader() && steady && !crashed)
      slot_error_by_agent_[i].add(a.slot_error_m);
    mission_.sample_agent(sim, i, a.slot_error_m);
    if (options_.trace) {
      const AgentView& c = sim.agent(i);
      const fw::ControllerStatus& st = c.status();
      CsvLine(rows[i])
          .integer(sim.tick())
          .fixed(t, 3)
          .integer(i + 1)
          .fixed(v.position.x, 4)
          .fixed(v.position.y, 4)
          .fixed(v.velocity.x, 4)
          .fixed(v.velocity.y, 4)
          .fixed(v.heading_rad * 180.0 / M_PI, 3)
          .integer(static_cast<unsigned>(st.mode))
          .integer(static_cast<unsigned>(st.role))
          .integer(static_cast<unsigned>(st.leader))
          .integer(static_cast<unsigned>(st.slot))
          .fixed(static_cast<double>(st.setpoint.vx_mps), 4)
          .fixed(static_cast<double>(st.setpoint.vy_mps), 4)
          .fixed(a.slot_error_m, 4)
          .integer(c.diagnostics().rejected_total())
          .integer(c.diagnostics().tx_refused)
          .finish();
    }
  };
  // Ranges 0 .. blocks - 1 are agents, kAgentsPerRange each; the two last ranges write the
  // tick before's candump lines and trace rows (one file each, so one thread each). The
  // workers claim from the back: they take the files first and the agents fill in around them.
  constexpr std::size_t kAgentsPerRange = 4;
  const std::size_t blocks = (n + kAgentsPerRange - 1) / kAgentsPerRange;
  sim.parallel_for(blocks + 2, 1, [&](std::size_t first, std::size_t last) {
    for (std::size_t r = first; r < last; ++r) {
      if (r == blocks) {
        write_pending_frames();
      } else if (r == blocks + 1) {
        write_pending_rows();
      } else {
        for (std::size_t i = r * kAgentsPerRange; i < std::min(n, (r + 1) * kAgentsPerRange); ++i)
          agent(i);
      }
    }
  });
  rows_pending_ = options_.trace;
  filling_ ^= 1u;
  for (std::size_t i = 0; i < n; ++i) {
    const AgentSample& a = agent_samples_[i];
    const double err = a.slot_error_m;
    const bool crashed = sim.crashed(i);
    if (i > 0 && i != mission_.leader() && steady && !crashed) slot_error_.add(err);
    const double clear = a.clearance_m;
    if (crashed) {
      // Nobody controls a crashed agent's vehicle: its clearance is recorded, not held to
      // the bound. The others must still keep their separation from it (below).
      crashed_min_clearance_ = std::min(crashed_min_clearance_, clear);
    } else if (clear < min_clearance_) {
      min_clearance_ = clear;
      min_clear_agent_ = i;
      min_clear_t_ = t;
    }
    if (clear < sim.scenario().clearance_m && !crashed) ++clearance_violation_ticks_;
    if (a.min_separation_m < min_separation_) {
      min_separation_ = a.min_separation_m;
      min_sep_a_ = i;
      min_sep_b_ = a.min_separation_with;
      min_sep_t_ = t;
    }
    separation_violation_ticks_ += a.separation_violations;
  }
  slot_errors_.resize(n);
  for (std::size_t i = 0; i < n; ++i) slot_errors_[i] = agent_samples_[i].slot_error_m;
  mission_.sample_swarm(sim, slot_errors_);
  ++samples_;
}

void RunRecorder::frames(const std::vector<DeliveredFrame>& delivered) {
  // Written during the next sample() (or by finish()); kept in order until then.
  pending_frames_.insert(pending_frames_.end(), delivered.begin(), delivered.end());
}

void RunRecorder::write_pending_frames() {
  log_->write(pending_frames_);
  pending_frames_.clear();
}

void RunRecorder::write_pending_rows() {
  if (!rows_pending_) return;
  for (const std::string& row : trace_rows_[filling_ ^ 1u]) trace_ << row;
  if (!trace_) throw std::runtime_error(trace_path_ + ": write failed");
  rows_pending_ = false;
}

std::vector<std::string> recorder_outputs(const RecorderOptions& options) {
  std::vector<std::string> names = {"frames.log"};
  if (options.trace) names.push_back("trace.csv");
  names.push_back("metrics.json");
  return names;
}

namespace {

void rename_partial(const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(path + kPartialSuffix, path, ec);
  if (ec)
    throw std::runtime_error(path + ": cannot rename " + kPartialSuffix + ": " + ec.message());
}

}  // namespace

nlohmann::json RunRecorder::finish(const Simulation& sim, RunEnd end, const std::string& error) {
  write_pending_frames();
  log_->flush();
  log_.reset();
  if (!log_file_.close()) throw std::runtime_error("candump log: write failed");
  rename_partial(log_path_);
  digests_["frames.log"] = log_file_.digest();
  if (options_.trace) {
    write_pending_rows();
    trace_.flush();
    if (!trace_ || !trace_file_.close()) throw std::runtime_error(trace_path_ + ": write failed");
    rename_partial(trace_path_);
    digests_["trace.csv"] = trace_file_.digest();
  }
  const Scenario& s = sim.scenario();
  nlohmann::json m;
  m["run"] = run_record(s, end, sim.tick(), sim.total_ticks(), error);
  m["scenario"] = s.name;
  m["file"] = s.path;
  m["algorithm"] = to_string(s.algorithm);
  m["seed"] = s.seed;
  m["agents"] = s.agents;
  m["step_ms"] = s.step_ms;
  m["ticks"] = sim.tick();
  m["simulated_s"] = round_to(sim.time_s(), 1e-9);
  nlohmann::json formation;
  formation["settle_s"] = options_.settle_s;
  formation["slot_error_m"] = slot_error_.json();
  nlohmann::json per_agent = nlohmann::json::array();
  for (std::size_t i = 1; i < sim.agents(); ++i) {
    per_agent.push_back({{"agent", i + 1}, {"slot_error_m", slot_error_by_agent_[i].json()}});
  }
  formation["by_agent"] = per_agent;
  double final_max = 0;
  for (std::size_t i = 1; i < sim.agents(); ++i)
    if (i != mission_.leader() && !sim.crashed(i))
      final_max = std::max(final_max, slot_error_m(sim, i, mission_.leader()));
  formation["final_slot_error_max_m"] = round_to(final_max, 1e-6);
  m["formation"] = formation;

  nlohmann::json safety;
  if (sim.agents() > 1) {
    safety["min_separation_m"] = round_to(min_separation_, 1e-6);
    safety["min_separation_pair"] = {min_sep_a_ + 1, min_sep_b_ + 1};
    safety["min_separation_t_s"] = round_to(min_sep_t_, 1e-6);
  }
  safety["separation_bound_m"] = s.separation_m;
  safety["separation_violation_ticks"] = separation_violation_ticks_;
  if (!s.obstacles.empty()) {
    safety["min_clearance_m"] = round_to(min_clearance_, 1e-6);
    safety["min_clearance_agent"] = min_clear_agent_ + 1;
    safety["min_clearance_t_s"] = round_to(min_clear_t_, 1e-6);
  }
  safety["clearance_bound_m"] = s.clearance_m;
  safety["clearance_violation_ticks"] = clearance_violation_ticks_;
  if (sim.faults() != nullptr) {
    // How the bounds treat crashed agents (scenarios/README.md, "Faults").
    nlohmann::json crashed = nlohmann::json::array();
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      if (sim.crashed(i))
        crashed.push_back({{"agent", i + 1}, {"t_s", round_to(sim.crash_time_s(i), 1e-6)}});
    }
    safety["crashed_agents"] = crashed;
    if (!crashed.empty() && !s.obstacles.empty()) {
      safety["crashed_min_clearance_m"] = round_to(crashed_min_clearance_, 1e-6);
    }
    safety["crashed_agents_rule"] =
        "a crashed agent's own clearance is not held to the bound; separation between a "
        "crashed agent and any other still counts, between two crashed agents not; mission and "
        "formation figures leave crashed agents out";
  }
  // swarm_sim's exit status 7 and its summary line say the same (README, "Exit status").
  safety["bounds_kept"] = separation_violation_ticks_ == 0 && clearance_violation_ticks_ == 0;
  m["safety"] = safety;
  m["mission"] = mission_.json(sim);

  const BusStats& b = sim.bus().stats();
  nlohmann::json by_type = nlohmann::json::object();
  for (std::size_t t = 0; t < b.frames_by_type.size(); ++t) {
    if (b.frames_by_type[t] == 0) continue;
    const can::MessageSpec* spec = can::find_spec(static_cast<can::MessageType>(t));
    by_type[spec != nullptr ? spec->name : std::to_string(t)] = b.frames_by_type[t];
  }
  m["bus"] = {{"bitrate_bps", s.bitrate_bps},
              {"frames", b.frames},
              {"bits", b.bits},
              {"stuff_bits", b.stuff_bits},
              {"load", round_to(b.load(), 1e-9)},
              {"max_window_load", round_to(b.max_window_load, 1e-9)},
              {"max_queue_wait_ns", b.max_queue_wait_ns},
              {"tx_dropped", b.tx_dropped},
              {"rx_dropped", b.rx_dropped},
              {"frames_by_message", by_type}};

  nlohmann::json agents = nlohmann::json::array();
  for (std::size_t i = 0; i < sim.agents(); ++i) {
    const VehicleState& v = sim.world().vehicle(i);
    nlohmann::json a = diagnostics_json(sim.agent(i).diagnostics());
    // Only in keyed runs (or when a stranger's CAN FD frames arrived): every classic run's
    // metrics.json stays as it was.
    if (const fw::FrameSecurityReport* fs = sim.agent(i).security()) {
      a["security"] = security_json(*fs, sim.agent(i).diagnostics());
    }
    if (sim.agent(i).diagnostics().rx_fd_without_key != 0) {
      a["rx_fd_without_key"] = sim.agent(i).diagnostics().rx_fd_without_key;
    }
    // Only when a follower dropped one (never in a shipped scenario).
    if (sim.agent(i).diagnostics().reported_passages_dropped != 0) {
      a["reported_passages_dropped"] = sim.agent(i).diagnostics().reported_passages_dropped;
    }
    a["id"] = i + 1;
    a["path_length_m"] = round_to(path_length_[i], 1e-6);
    a["final_position_m"] = {round_to(v.position.x, 1e-6), round_to(v.position.y, 1e-6)};
    agents.push_back(std::move(a));
  }
  m["agent_diagnostics"] = agents;
  if (const FaultInjector* faults = sim.faults()) {
    nlohmann::json errors = nlohmann::json::array();
    for (std::size_t i = 0; i < sim.agents(); ++i) {
      const NodeErrorState e = sim.bus().error_state(i);
      errors.push_back({{"agent", i + 1},
                        {"tec", e.tec},
                        {"rec", e.rec},
                        {"bus_off", e.bus_off},
                        {"error_frames", e.error_frames},
                        {"bus_off_entries", e.bus_off_entries}});
    }
    m["bus"]["error_frames"] = b.error_frames;
    m["bus"]["error_bits"] = b.error_bits;
    m["bus"]["fault_lost"] = b.fault_lost;
    m["bus"]["babble_frames"] = b.babble_frames;
    m["bus"]["error_counters"] = errors;
    m["faults"] = faults->json(sim.time_s());
    m["events"] = faults->events(sim.time_s(), sim.bus().bus_off_episodes());
  }

  write_file_atomically(metrics_path_, m.dump(2) + "\n");
  return m;
}

}  // namespace swarm::sim
