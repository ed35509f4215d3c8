// Turn-Back's registration against the optimal assignment: random queue-to-V instances
// (instances.hpp), N uniform in 3..kMaxAgents; the total squared travel of the TPS-RPM
// assignment over that of the Hungarian optimum. Writes a Markdown report to
// SWARM_QUALITY_REPORT (docs/REGISTRATION.md cites it) and prints it.
//
// 1000 instances; 300 under SWARM_SANITIZE (ASan + UBSan at -O0 are ~5x slower). The
// environment variable SWARM_QUALITY_INSTANCES overrides the count.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/capacities.hpp"
#include "firmware/registration.hpp"
#include "hungarian.hpp"
#include "instances.hpp"

namespace {

using swarm::fw::kMaxAgents;
using swarm::fw::Registration;
using swarm::fw::RegistrationParams;
using swarm::fw::RegistrationResult;

constexpr std::uint64_t kSeed = 20260613;

int instance_count() {
  if (const char* env = std::getenv("SWARM_QUALITY_INSTANCES")) return std::max(1, std::atoi(env));
#ifdef SWARM_SANITIZE
  return 300;
#else
  return 1000;
#endif
}

struct Bucket {
  int lo, hi;
  int count = 0;
  int optimal = 0;
  double sum = 0.0, worst = 1.0;
};

struct Stats {
  std::string name;
  int count = 0, optimal = 0, invalid = 0, converged = 0;
  double sum = 0.0, worst = 1.0, levels = 0.0, seconds = 0.0;
  int worst_n = 0;
  std::vector<Bucket> buckets;
  double mean() const { return count ? sum / count : 0.0; }
};

std::vector<Bucket> make_buckets() {
  std::vector<Bucket> b;
  const int edges[] = {3, 8, 16, 24, 32, 48, 64, 96, 127};
  int lo = 3;
  for (int e : edges) {
    if (e < lo) continue;
    const int hi = std::min(e, static_cast<int>(kMaxAgents));
    if (lo > hi) break;
    b.push_back({lo, hi});
    lo = hi + 1;
  }
  return b;
}

bool valid_permutation(const RegistrationResult& r, int n) {
  if (r.n != n) return false;
  std::vector<bool> seen(static_cast<size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    const int s = r.slot_of[static_cast<size_t>(i)];
    if (s < 0 || s >= n || seen[static_cast<size_t>(s)]) return false;
    seen[static_cast<size_t>(s)] = true;
  }
  return true;
}

// The optimum for the same problem: with pin_first the leader keeps slot 1 and the others are
// assigned among themselves.
std::vector<int> optimal_assignment(const swarm::test::QueueInstance& q, bool pinned) {
  const std::vector<double> c = swarm::test::squared_distance_costs(q);
  const int n = q.n;
  if (!pinned) return swarm::test::hungarian(c, n);
  const int m = n - 1;
  std::vector<double> sub(static_cast<size_t>(m) * static_cast<size_t>(m));
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      sub[static_cast<size_t>(i * m + j)] = c[static_cast<size_t>((i + 1) * n + j + 1)];
    }
  }
  const std::vector<int> a = swarm::test::hungarian(sub, m);
  std::vector<int> out(static_cast<size_t>(n), 0);
  for (int i = 0; i < m; ++i) out[static_cast<size_t>(i + 1)] = a[static_cast<size_t>(i)] + 1;
  return out;
}

Stats evaluate(const std::string& name, const RegistrationParams& p, int count) {
  Stats s;
  s.name = name;
  s.buckets = make_buckets();
  swarm::test::Rng rng(kSeed);
  auto reg = std::make_unique<Registration>();
  for (int c = 0; c < count; ++c) {
    const int n = rng.integer(3, static_cast<int>(kMaxAgents));
    const swarm::test::QueueInstance q = swarm::test::make_queue_instance(rng, n);
    const auto t0 = std::chrono::steady_clock::now();
    const RegistrationResult& r =
        reg->solve(q.src.data(), q.dst.data(), static_cast<std::uint8_t>(n), p);
    s.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++s.count;
    if (!valid_permutation(r, n) || (p.pin_first && r.slot_of[0] != 0)) {
      ++s.invalid;
      continue;
    }
    std::vector<int> perm(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = r.slot_of[static_cast<size_t>(i)];
    const double got = swarm::test::total_squared_travel(q, perm);
    const double best = swarm::test::total_squared_travel(q, optimal_assignment(q, p.pin_first));
    const double ratio = best > 0.0 ? got / best : 1.0;
    s.sum += ratio;
    if (ratio > s.worst) {
      s.worst = ratio;
      s.worst_n = n;
    }
    const bool opt = ratio <= 1.0 + 1e-9;
    s.optimal += opt;
    s.converged += r.converged;
    s.levels += r.temperatures;
    for (Bucket& b : s.buckets) {
      if (n < b.lo || n > b.hi) continue;
      ++b.count;
      b.optimal += opt;
      b.sum += ratio;
      b.worst = std::max(b.worst, ratio);
    }
  }
  return s;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string fmt_range(int lo, int hi) {
  return std::to_string(lo) + "-" + std::to_string(hi);
}

std::string report(const std::vector<Stats>& all, int count) {
  std::ostringstream o;
  o << "# Turn-Back registration quality\n\n"
    << count << " random queue-to-V instances (seed " << kSeed << ", N uniform in 3.." << kMaxAgents
    << ", tests/registration_quality/instances.hpp); ratio = total squared "
    << "travel of the TPS-RPM assignment / that of the optimal assignment (Hungarian). "
    << "\"optimal\": ratio <= 1 + 1e-9. Time: host, this build, per registration.\n\n"
    << "| variant | mean ratio | worst ratio (N) | optimal | converged | levels | ms/reg |\n"
    << "|---|---|---|---|---|---|---|\n";
  for (const Stats& s : all) {
    o << "| " << s.name << " | " << fmt("%.4f", s.mean()) << " | " << fmt("%.4f", s.worst) << " ("
      << s.worst_n << ") | " << fmt("%.1f %%", 100.0 * s.optimal / s.count) << " | "
      << fmt("%.1f %%", 100.0 * s.converged / s.count) << " | " << fmt("%.0f", s.levels / s.count)
      << " | " << fmt("%.2f", 1e3 * s.seconds / s.count) << " |\n";
    if (s.invalid) o << "\n**" << s.invalid << " invalid permutations**\n\n";
  }
  for (const Stats& s : all) {
    o << "\n## " << s.name << ", by N\n\n"
      << "| N | instances | mean ratio | worst ratio | optimal |\n|---|---|---|---|---|\n";
    for (const Bucket& b : s.buckets) {
      if (!b.count) continue;
      o << "| " << (b.lo == b.hi ? std::to_string(b.lo) : fmt_range(b.lo, b.hi)) << " | " << b.count
        << " | " << fmt("%.4f", b.sum / b.count) << " | " << fmt("%.4f", b.worst) << " | "
        << fmt("%.1f %%", 100.0 * b.optimal / b.count) << " |\n";
    }
  }
  return o.str();
}

void publish(const std::string& text, const char* path) {
  std::printf("%s\n", text.c_str());
  std::ofstream f(path);
  f << text;
  EXPECT_TRUE(f.good()) << "cannot write " << path;
  std::printf("written to %s\n", path);
}

RegistrationParams with_anchor(float anchor) {
  RegistrationParams p;
  p.anchor = anchor;
  return p;
}

}  // namespace

// What the leader flies with (firmware/include/firmware/registration.hpp); pinned here because
// the instances include the leader as point 0, which the firmware leaves out.
RegistrationParams firmware_params() {
  RegistrationParams p = swarm::fw::turn_back_params();
  p.pin_first = true;
  return p;
}

TEST(RegistrationQuality, TpsRpmAgainstTheOptimalAssignment) {
  const int count = instance_count();
  RegistrationParams unpinned;
  unpinned.pin_first = false;
  const std::vector<Stats> all = {
      evaluate("paper: lambda = 0, leader pinned (defaults)", RegistrationParams{}, count),
      evaluate("paper: lambda = 0, leader registered too", unpinned, count),
      evaluate("anchor = 100, leader pinned", with_anchor(100.0f), count),
      evaluate("firmware: turn_back_params(), leader pinned", firmware_params(), count),
  };
  publish(report(all, count), SWARM_QUALITY_REPORT);
  for (const Stats& s : all) {
    EXPECT_EQ(s.invalid, 0) << s.name;
    EXPECT_LE(s.mean(), 1.05) << s.name;  // the bar
  }
  // The anchored variants are the near-optimal ones (docs/REGISTRATION.md).
  EXPECT_LE(all[2].mean(), 1.001);
  EXPECT_LE(all[3].mean(), 1.001);
}

// The parameter study of docs/REGISTRATION.md (not run by CTest):
//   registration_quality_test --gtest_also_run_disabled_tests --gtest_filter=*Sweep*
TEST(RegistrationQuality, DISABLED_ParameterSweep) {
  const int count = instance_count();
  std::vector<std::pair<std::string, RegistrationParams>> v;
  auto add = [&](const std::string& name, auto&& edit) {
    RegistrationParams p;
    edit(p);
    v.emplace_back(name, p);
  };
  add("defaults (lambda = 0, T0 = 0.1 s^2, 1 iteration/T)", [](RegistrationParams&) {});
  add("T0 = s^2", [](RegistrationParams& p) { p.t_initial = -1.0f; });
  add("T0 = 4 s^2 (the order of Chui-Rangarajan max d^2)",
      [](RegistrationParams& p) { p.t_initial = -4.0f; });
  add("T0 = 0.03 s^2", [](RegistrationParams& p) { p.t_initial = -0.03f; });
  add("2 iterations per T", [](RegistrationParams& p) { p.iterations_per_temperature = 2; });
  add("anneal rate 0.85", [](RegistrationParams& p) { p.anneal_rate = 0.85f; });
  add("10 Sinkhorn sweeps", [](RegistrationParams& p) { p.sinkhorn_iterations = 10; });
  add("outlier weight 0.01", [](RegistrationParams& p) { p.outlier_weight = 0.01f; });
  add("regulariser 1e-2", [](RegistrationParams& p) { p.regulariser = 1e-2f; });
  add("lambda = 1 (fixed)", [](RegistrationParams& p) { p.lambda = 1.0f; });
  add("lambda = 100 (fixed)", [](RegistrationParams& p) { p.lambda = 100.0f; });
  add("lambda annealed 1 * T/T0", [](RegistrationParams& p) { p.lambda_anneal = 1.0f; });
  add("lambda annealed 100 * T/T0", [](RegistrationParams& p) { p.lambda_anneal = 100.0f; });
  add("anchor 1", [](RegistrationParams& p) { p.anchor = 1.0f; });
  add("anchor 10", [](RegistrationParams& p) { p.anchor = 10.0f; });
  add("anchor 100", [](RegistrationParams& p) { p.anchor = 100.0f; });
  add("anchor 100, T0 = s^2", [](RegistrationParams& p) {
    p.anchor = 100.0f;
    p.t_initial = -1.0f;
  });
  add("anchor 100, anneal rate 0.85", [](RegistrationParams& p) {
    p.anchor = 100.0f;
    p.anneal_rate = 0.85f;
  });
  add("anchor 100, 10 Sinkhorn sweeps", [](RegistrationParams& p) {
    p.anchor = 100.0f;
    p.sinkhorn_iterations = 10;
  });
  add("anneal rate 0.85, 10 Sinkhorn sweeps", [](RegistrationParams& p) {
    p.anneal_rate = 0.85f;
    p.sinkhorn_iterations = 10;
  });
  add("anchor 100, anneal rate 0.85, 10 Sinkhorn sweeps", [](RegistrationParams& p) {
    p.anchor = 100.0f;
    p.anneal_rate = 0.85f;
    p.sinkhorn_iterations = 10;
  });
  std::vector<Stats> all;
  for (const auto& [name, p] : v) all.push_back(evaluate(name, p, count));
  std::string text = report(all, count);
  text = text.substr(0, text.find("\n## "));  // the summary table only
  const std::string path = std::string(SWARM_QUALITY_REPORT);
  publish(text, (path.substr(0, path.size() - 3) + "_sweep.md").c_str());
}
