#include "instances.hpp"

#include <cmath>
#include <utility>

namespace swarm::test {

QueueInstance make_queue_instance(Rng& rng, int n) {
  constexpr double kPi = 3.14159265358979323846;
  QueueInstance q;
  q.n = n;
  q.src.assign(2 * static_cast<size_t>(n), 0.0f);
  q.dst.assign(2 * static_cast<size_t>(n), 0.0f);
  const double lx = rng.uniform(-1000.0, 1000.0), ly = rng.uniform(-1000.0, 1000.0);
  const double heading = rng.uniform(-kPi, kPi);
  const double ch = std::cos(heading), sh = std::sin(heading);
  const double leg = rng.uniform(30.0, 40.0) * kPi / 180.0;
  const double v_spacing = 10.0;
  const double spacing = rng.uniform(5.0, 10.0);
  const bool bend = rng.uniform() < 0.5;
  const int bend_at = bend ? rng.integer(1, n - 1) : n;
  const double bend_angle = rng.uniform(-40.0, 40.0) * kPi / 180.0;

  // Targets: slot s = j + 1; odd slots right leg, even slots left leg (firmware/formation.hpp).
  for (int j = 0; j < n; ++j) {
    const int slot = j + 1;
    double fwd = 0.0, left = 0.0;
    if (slot > 1) {
      const double r = static_cast<double>(slot / 2) * v_spacing;
      fwd = -r * std::cos(leg);
      left = (slot % 2 == 0 ? 1.0 : -1.0) * r * std::sin(leg);
    }
    q.dst[2 * static_cast<size_t>(j)] = static_cast<float>(lx + ch * fwd - sh * left);
    q.dst[2 * static_cast<size_t>(j) + 1] = static_cast<float>(ly + sh * fwd + ch * left);
  }

  // Queue positions 0..n-1 behind the leader (position 0 is the leader itself).
  std::vector<std::pair<double, double>> queue(static_cast<size_t>(n));
  double bx = 0.0, by = 0.0;  // body frame: x forward, y left
  for (int k = 1; k < n; ++k) {
    const double step = spacing * (1.0 + rng.uniform(-0.3, 0.3));
    const double dir = k >= bend_at ? bend_angle : 0.0;
    bx -= step * std::cos(dir);
    by -= step * std::sin(dir);
    queue[static_cast<size_t>(k)] = {bx, by + rng.uniform(-1.0, 1.0)};
  }
  // Followers 1..n-1 take the queue positions 1..n-1 in a random order.
  std::vector<int> order(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) order[static_cast<size_t>(k)] = k;
  for (int k = n - 1; k > 1; --k)
    std::swap(order[static_cast<size_t>(k)], order[static_cast<size_t>(rng.integer(1, k))]);
  for (int i = 0; i < n; ++i) {
    const auto [fwd, left] = queue[static_cast<size_t>(order[static_cast<size_t>(i)])];
    q.src[2 * static_cast<size_t>(i)] = static_cast<float>(lx + ch * fwd - sh * left);
    q.src[2 * static_cast<size_t>(i) + 1] = static_cast<float>(ly + sh * fwd + ch * left);
  }
  return q;
}

std::vector<double> squared_distance_costs(const QueueInstance& q) {
  const size_t n = static_cast<size_t>(q.n);
  std::vector<double> c(n * n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      const double dx = static_cast<double>(q.src[2 * i]) - static_cast<double>(q.dst[2 * j]);
      const double dy =
          static_cast<double>(q.src[2 * i + 1]) - static_cast<double>(q.dst[2 * j + 1]);
      c[i * n + j] = dx * dx + dy * dy;
    }
  }
  return c;
}

double total_squared_travel(const QueueInstance& q, const std::vector<int>& slot_of_agent) {
  const std::vector<double> c = squared_distance_costs(q);
  double sum = 0.0;
  for (int i = 0; i < q.n; ++i) {
    sum += c[static_cast<size_t>(i) * static_cast<size_t>(q.n) +
             static_cast<size_t>(slot_of_agent[static_cast<size_t>(i)])];
  }
  return sum;
}

}  // namespace swarm::test
