#include "sim_host/run_outputs.hpp"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>

#include "sim_host/sha256.hpp"
#include "sim_host/version.hpp"

namespace swarm::sim {
namespace fs = std::filesystem;

namespace {

const std::vector<std::string>& recorder_names() {
  static const std::vector<std::string> names = {"frames.log", "trace.csv", "metrics.json",
                                                 kManifestName};
  return names;
}

const std::vector<std::string>& live_names() {
  static const std::vector<std::string> names = {"live.json", "hosted.json"};
  return names;
}

std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

const char* to_string(RunEnd e) {
  switch (e) {
    case RunEnd::Complete:
      return "complete";
    case RunEnd::Interrupted:
      return "interrupted";
    case RunEnd::Stopped:
      return "stopped";
    case RunEnd::NotStarted:
      return "not_started";
  }
  return "unknown";
}

std::string build_version() {
  return std::string(SWARM_VERSION) + " (git " + SWARM_GIT_COMMIT + ")";
}

nlohmann::json run_identity(const Scenario& s) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["scenario_file"] = s.path;
  j["scenario_sha256"] = s.source_sha256;
  j["algorithm"] = to_string(s.algorithm);
  j["seed"] = s.seed;
  j["duration_s"] = s.duration_s;
  j["step_ms"] = s.step_ms;
  j["agents"] = s.agents;
  j["version"] = build_version();
  // The file's path is not part of the id: the same bytes flown from another folder are the
  // same run.
  const std::string canonical =
      "scenario_sha256=" + s.source_sha256 + "\nalgorithm=" + to_string(s.algorithm) +
      "\nseed=" + std::to_string(s.seed) + "\nduration_s=" + shortest(s.duration_s) +
      "\nstep_ms=" + std::to_string(s.step_ms) + "\nagents=" + std::to_string(s.agents) +
      "\nversion=" + build_version() + "\n";
  j["id"] = sha256_hex(canonical).substr(0, 16);
  return j;
}

nlohmann::json run_record(const Scenario& s, RunEnd end, std::uint64_t ticks,
                          std::uint64_t planned_ticks, const std::string& error) {
  nlohmann::json j = run_identity(s);
  j["end"] = to_string(end);
  j["ticks"] = ticks;
  j["planned_ticks"] = planned_ticks;
  if (!error.empty()) j["error"] = error;
  return j;
}

std::vector<std::string> remove_earlier_outputs(const std::string& dir, bool live_too) {
  std::vector<std::string> removed;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return removed;
  std::vector<std::string> names = recorder_names();
  if (live_too) names.insert(names.end(), live_names().begin(), live_names().end());
  const auto remove = [&](const std::string& name) {
    const fs::path p = fs::path(dir) / name;
    std::error_code e;
    if (!fs::is_regular_file(fs::symlink_status(p, e))) return;
    if (!fs::remove(p, e) || e) {
      throw std::runtime_error(p.string() +
                               ": cannot remove the output of an earlier run: " + e.message());
    }
    removed.push_back(name);
  };
  for (const std::string& n : names) {
    remove(n);
    remove(n + kPartialSuffix);
    remove(n + ".tmp");
  }
  if (live_too) {
    static const std::regex node_file(R"(node_[0-9]+\.(log|json)(\.tmp)?)");
    std::vector<std::string> nodes;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      if (std::regex_match(name, node_file)) nodes.push_back(name);
    }
    for (const std::string& n : nodes) remove(n);
  }
  return removed;
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::out | std::ios::trunc | std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": cannot rename " + tmp + ": " + ec.message());
}

void write_manifest(const std::string& dir, const nlohmann::json& run,
                    const std::vector<std::string>& files,
                    const std::map<std::string, FileDigest>& written) {
  nlohmann::ordered_json m;
  m["format"] = kManifestFormat;
  m["run"] = run;
  nlohmann::ordered_json listed = nlohmann::ordered_json::object();
  for (const std::string& name : files) {
    if (const auto w = written.find(name); w != written.end()) {
      listed[name] = {{"bytes", w->second.bytes}, {"sha256", w->second.sha256}};
      continue;
    }
    const fs::path p = fs::path(dir) / name;
    std::ifstream in(p, std::ios::binary);
    if (!in) continue;
    Sha256 h;
    std::uint64_t bytes = 0;
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
      h.update(buf, static_cast<std::size_t>(in.gcount()));
      bytes += static_cast<std::uint64_t>(in.gcount());
    }
    if (in.bad()) throw std::runtime_error(p.string() + ": cannot read it for the manifest");
    listed[name] = {{"bytes", bytes}, {"sha256", h.hex()}};
  }
  m["files"] = listed;
  write_file_atomically((fs::path(dir) / kManifestName).string(), m.dump(2) + "\n");
}

}  // namespace swarm::sim
