#pragma once
// What one run of swarm_sim leaves in its output folder, and how a reader tells that the
// files are one run's and whole:
//
//   frames.log, trace.csv   written during the run under NAME.partial, renamed when it ends
//   metrics.json            at the end, to a temporary name and renamed; its "run" object is
//                           the run identity below plus how the run ended
//   live.json, hosted.json  the live modes' statistics (same way)
//   node_N.log, node_N.json hosted mode with --spawn (the node processes write them)
//   manifest.json           written last: the same "run" object and the size and SHA-256 of
//                           every output above that the run wrote
//
// A run first removes these files (and their temporary names) left by an earlier run in the
// folder, so nothing of it survives beside the new outputs. A run killed outright (SIGKILL, a
// second Ctrl-C) leaves *.partial files and no manifest. tools/swarm_report.py checks the
// manifest and refuses files that do not match it.
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim_host/scenario.hpp"

namespace swarm::sim {

inline constexpr const char* kManifestName = "manifest.json";
inline constexpr const char* kManifestFormat = "swarm_sim run manifest 1";
inline constexpr const char* kPartialSuffix = ".partial";

// How a run ended (metrics.json and manifest.json "run"."end").
enum class RunEnd {
  Complete,     // every tick of the scenario's duration
  Interrupted,  // SIGINT/SIGTERM: stopped at a tick boundary
  Stopped,      // stopped early by the run's own machinery: a hosted node failed, an
                // interface could not be written, an observer stopped it
  NotStarted,   // hosted mode: the nodes never came up (no frames, trace or metrics)
};
const char* to_string(RunEnd e);

// "0.1.0 (git 9a4b999c1d2e)" of this build.
std::string build_version();

// What was flown by which build: the scenario file's SHA-256 and name, the algorithm, seed,
// duration, step and swarm size as run (after command-line overrides), the build version, and
// "id", 16 hex digits of a SHA-256 over all of them. The same configuration on the same build
// has the same id (runs are deterministic: their outputs are the same bytes); the manifest's
// file digests tell one run's files from another's.
nlohmann::json run_identity(const Scenario& s);

// run_identity() plus "end", "ticks" (ticks run), "planned_ticks" and, when the run stopped
// early for a reason, "error".
nlohmann::json run_record(const Scenario& s, RunEnd end, std::uint64_t ticks,
                          std::uint64_t planned_ticks, const std::string& error = {});

// The files an earlier run may have left in dir: the recorder's (frames.log, trace.csv,
// metrics.json, manifest.json) or all of them (also live.json, hosted.json, node_N.*), with
// their temporary names. Returns the names removed; throws std::runtime_error when one
// cannot be removed.
std::vector<std::string> remove_earlier_outputs(const std::string& dir, bool live_too);

// Writes path.tmp and renames it to path (whole or absent); throws std::runtime_error.
void write_file_atomically(const std::string& path, const std::string& bytes);

// An output's size and SHA-256 (64 lower-case hex digits), as the manifest lists it.
struct FileDigest {
  std::uint64_t bytes = 0;
  std::string sha256;
};

// manifest.json in dir: {"format", "run": run, "files": {name: {"bytes", "sha256"}}} for each
// of `files` that exists (names relative to dir). A file named in `written` takes the digest
// its writer kept of the bytes it wrote (sim_host/hashed_file.hpp) instead of being read back.
// Throws std::runtime_error.
void write_manifest(const std::string& dir, const nlohmann::json& run,
                    const std::vector<std::string>& files,
                    const std::map<std::string, FileDigest>& written = {});

}  // namespace swarm::sim
