// Cost of Turn-Back's registration (docs/REGISTRATION.md), host-side:
//   BM_Registration/N        one full registration (start + every level + hardening), the
//                            paper's defaults, N points (the leader pinned)
//   BM_RegistrationAnchor/N  the same with anchor = 100
//   BM_RegistrationStep/N    one control step's share: run() with the firmware's default
//                            work budget, turn_back_params()
// N = 5, 16, 32, 64 (capped at kMaxAgents). Counter "levels": annealing levels per registration.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "firmware/agent_config.hpp"
#include "firmware/capacities.hpp"
#include "firmware/formation.hpp"
#include "firmware/registration.hpp"

namespace {

using namespace swarm::fw;

struct Problem {
  std::vector<float> src, dst;
  std::uint8_t n = 0;
};

// A queue behind the leader (8 m spacing, a deterministic +-1 m lateral wiggle, followers in a
// scrambled order) and the V slots around the leader.
Problem queue_to_v(int n) {
  Problem p;
  p.n = static_cast<std::uint8_t>(n);
  const VShape v{};
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::uint32_t s = 12345u;
  for (int i = n - 1; i > 1; --i) {  // followers shuffled, the leader stays first
    s = s * 1664525u + 1013904223u;
    std::swap(order[static_cast<std::size_t>(i)],
              order[static_cast<std::size_t>(1u + (s >> 8) % static_cast<std::uint32_t>(i))]);
  }
  for (int i = 0; i < n; ++i) {
    const int k = order[static_cast<std::size_t>(i)];
    p.src.push_back(-8.0f * static_cast<float>(k));
    p.src.push_back(k == 0 ? 0.0f : std::sin(1.7f * static_cast<float>(k)));
    const Offset o = slot_offset(static_cast<std::uint8_t>(i + 1), v);
    p.dst.push_back(o.forward_m);
    p.dst.push_back(o.left_m);
  }
  return p;
}

void full(benchmark::State& state, const RegistrationParams& params) {
  const int n = static_cast<int>(state.range(0));
  const Problem p = queue_to_v(n);
  auto reg = std::make_unique<Registration>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(reg->solve(p.src.data(), p.dst.data(), p.n, params).slot_of);
  }
  state.counters["levels"] = reg->levels();
}

void BM_Registration(benchmark::State& state) {
  full(state, RegistrationParams{});
}

void BM_RegistrationAnchor(benchmark::State& state) {
  RegistrationParams params;
  params.anchor = 100.0f;
  full(state, params);
}

// One control step's share of the Turn-Back: run() with the firmware's default work budget,
// the anchored parameters the leader uses. "units" is the work metered per step.
void BM_RegistrationStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Problem p = queue_to_v(n);
  const std::uint32_t budget = swarm::fw::AgentConfig{}.registration_work_per_step;
  auto reg = std::make_unique<Registration>();
  reg->start(p.src.data(), p.dst.data(), p.n, swarm::fw::turn_back_params());
  std::uint64_t units = 0;
  for (auto _ : state) {
    if (reg->done()) {
      state.PauseTiming();
      reg->start(p.src.data(), p.dst.data(), p.n, swarm::fw::turn_back_params());
      state.ResumeTiming();
    }
    reg->run(budget);
    units += reg->last_run_work();
  }
  state.counters["units"] =
      benchmark::Counter(static_cast<double>(units), benchmark::Counter::kAvgIterations);
  state.counters["units_per_s"] =
      benchmark::Counter(static_cast<double>(units), benchmark::Counter::kIsRate);
}

void sizes(benchmark::internal::Benchmark* b) {
  for (int n : {5, 16, 32, 64}) {
    if (n <= static_cast<int>(kMaxAgents)) b->Arg(n);
  }
  b->Unit(benchmark::kMicrosecond);
}

}  // namespace

BENCHMARK(BM_Registration)->Apply(sizes);
BENCHMARK(BM_RegistrationAnchor)->Apply(sizes);
BENCHMARK(BM_RegistrationStep)->Apply(sizes);

BENCHMARK_MAIN();
