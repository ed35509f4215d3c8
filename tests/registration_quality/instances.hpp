#pragma once
// Random queue-to-V registration instances for the quality test, the exploration runs and the
// benchmark: after a gap, the agents fly in a queue behind the leader; Turn-Back registers the
// queue (sources, agent 0 the leader) onto the V slots around the leader's pose (targets,
// target 0 = slot 1 at the leader). Seeded and built from raw generator bits only, so every
// platform draws the same instances (std:: distributions differ between libraries).
#include <cstdint>
#include <random>
#include <vector>

namespace swarm::test {

struct QueueInstance {
  int n = 0;
  std::vector<float> src;  // x0, y0, x1, y1, ...: agents in the queue
  std::vector<float> dst;  // V slots 1..n, same layout
};

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : g_(seed) {}
  double uniform() { return static_cast<double>(g_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi) {  // lo..hi inclusive
    return lo + static_cast<int>(uniform() * static_cast<double>(hi - lo + 1));
  }

 private:
  std::mt19937_64 g_;
};

// n agents: the leader at its pose, the followers in a shuffled order along a queue behind it
// (spacing 5..10 m, along-track jitter +-30 % of the spacing, lateral noise +-1 m, in half of
// the instances a bend of +-40 deg part-way down the queue); targets the V slots (10 m
// spacing, leg angle 30..40 deg) in the paper's numbering.
QueueInstance make_queue_instance(Rng& rng, int n);

// Squared-distance cost matrix (row-major, double) and the total squared travel of an
// assignment slot_of_agent.
std::vector<double> squared_distance_costs(const QueueInstance& q);
double total_squared_travel(const QueueInstance& q, const std::vector<int>& slot_of_agent);

}  // namespace swarm::test
