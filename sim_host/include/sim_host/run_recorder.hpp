#pragma once
// Everything a run leaves behind: the candump -L log of every frame on the bus and the CSV
// trace of every agent's state per tick, written as the run goes under temporary names
// (sim_host/run_outputs.hpp) and renamed when it ends, and at the end a JSON summary of the
// metrics with the run's identity and how it ended.
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "sim_host/candump_log.hpp"
#include "sim_host/hashed_file.hpp"
#include "sim_host/mission_metrics.hpp"
#include "sim_host/run_outputs.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim {

struct RecorderOptions {
  std::string out_dir;     // created if missing
  bool trace = true;       // trace.csv
  double settle_s = 20.0;  // slot errors count from here on ("steady state")
};

// The names (in the output folder) of the files a recorder with these options writes:
// frames.log, trace.csv unless options.trace is off, metrics.json.
std::vector<std::string> recorder_outputs(const RecorderOptions& options);

// Ground-truth slot error of agent i: distance from the V slot it holds (its controller's slot
// table) around the true pose of the leader, agent index `leader` (acting_leader(),
// mission_metrics.hpp); 0 for the leader itself.
double slot_error_m(const Simulation& sim, std::size_t i, std::size_t leader);

class RunRecorder {
 public:
  // Removes what an earlier run left of the recorder's files in the folder; throws
  // std::runtime_error when an output file cannot be created.
  RunRecorder(const Simulation& sim, RecorderOptions options);
  ~RunRecorder();

  // After step_controllers(): the world at t_k and the setpoints decided at t_k.
  void sample(const Simulation& sim);
  // After finish_tick(): the frames the bus completed in that tick.
  void frames(const std::vector<DeliveredFrame>& delivered);
  // The files are written one tick behind: a tick's trace rows and candump lines go to their
  // files (and their digests) during the next sample()'s parallel loop, as two more of its
  // ranges, so that no thread waits for them; finish() writes the last tick's.

  // After finish(): the size and SHA-256 of frames.log and trace.csv as written, for
  // write_manifest().
  const std::map<std::string, FileDigest>& digests() const { return digests_; }
  // Flushes the log and trace and gives them their names, writes metrics.json (its "run":
  // run_record() with `end` and `error`), returns the metrics.
  nlohmann::json finish(const Simulation& sim, RunEnd end = RunEnd::Complete,
                        const std::string& error = {});

  // Final paths (the files have them once finish() returned).
  const std::string& log_path() const { return log_path_; }
  const std::string& trace_path() const { return trace_path_; }
  const std::string& metrics_path() const { return metrics_path_; }
  // The names (in the output folder) of the files this recorder writes.
  std::vector<std::string> outputs() const { return recorder_outputs(options_); }

 private:
  struct Stat {
    double sum = 0, sum_sq = 0, max = 0;
    std::uint64_t n = 0;
    void add(double v);
    nlohmann::json json() const;
  };
  // What sample() works out for agent i, on any thread, before it is merged in index order.
  struct AgentSample {
    double slot_error_m = 0.0;
    double clearance_m = 0.0;
    double min_separation_m = 0.0;            // to the nearest agent j > i (1e300: none)
    std::size_t min_separation_with = 0;      // that j, the first one at that distance
    std::uint64_t separation_violations = 0;  // agents j > i closer than the bound
  };
  void write_pending_frames();  // the frames of the last frames() to frames.log
  void write_pending_rows();    // the trace rows of the last sample() to trace.csv
  RecorderOptions options_;
  std::vector<AgentSample> agent_samples_;
  std::vector<double> slot_errors_;  // agent_samples_[i].slot_error_m, for the mission metrics
  std::string log_path_, trace_path_, metrics_path_;
  HashedFileBuf log_file_, trace_file_;
  std::ostream log_stream_{&log_file_}, trace_{&trace_file_};
  std::unique_ptr<CandumpLogWriter> log_;
  std::vector<DeliveredFrame> pending_frames_;  // frames() not yet in frames.log
  // Two sets of trace rows, one per agent, each reused tick after tick: sample() fills one
  // while its loop writes the other (the tick before) to trace.csv.
  std::array<std::vector<std::string>, 2> trace_rows_;
  std::size_t filling_ = 0;    // the set this sample() fills
  bool rows_pending_ = false;  // the other set holds rows not yet written
  std::map<std::string, FileDigest> digests_;

  Stat slot_error_;
  std::vector<Stat> slot_error_by_agent_;
  std::vector<double> path_length_;
  std::vector<Vec2> last_position_;
  double min_separation_ = 1e300;
  std::size_t min_sep_a_ = 0, min_sep_b_ = 0;
  double min_sep_t_ = 0;
  double min_clearance_ = 1e300;
  std::size_t min_clear_agent_ = 0;
  double min_clear_t_ = 0;
  double crashed_min_clearance_ = 1e300;
  std::uint64_t separation_violation_ticks_ = 0;
  std::uint64_t clearance_violation_ticks_ = 0;
  std::uint64_t samples_ = 0;
  MissionMetrics mission_;
};

}  // namespace swarm::sim
