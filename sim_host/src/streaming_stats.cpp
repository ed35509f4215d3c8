#include "sim_host/streaming_stats.hpp"

#include <algorithm>
#include <cmath>

namespace swarm::sim {
namespace {

constexpr double kGamma =
    (1.0 + StreamingStats::kRelativeAccuracy) / (1.0 - StreamingStats::kRelativeAccuracy);
const double kLogGamma = std::log(kGamma);

std::int64_t bucket_of(double v) {
  return static_cast<std::int64_t>(std::ceil(std::log(v) / kLogGamma));
}

double value_of(std::int64_t bucket) {
  return 2.0 * std::exp(static_cast<double>(bucket) * kLogGamma) / (kGamma + 1.0);
}

// Buckets are added this many at a time beyond the one needed, so a series that drifts does
// not reallocate on every new extreme.
constexpr std::int64_t kGrowth = 256;

}  // namespace

void StreamingStats::add(double v) {
  if (!std::isfinite(v) || v < 0.0) return;  // distances only; nothing else is summarised
  ++n_;
  const double y = v - sum_carry_;
  const double t = sum_ + y;
  sum_carry_ = (t - sum_) - y;
  sum_ = t;
  min_ = std::min(min_, v);
  max_ = std::max(max_, v);
  if (v < kSmallest) {
    ++small_;
    return;
  }
  const std::int64_t b = bucket_of(v);
  if (counts_.empty()) {
    first_ = b - kGrowth;
    counts_.assign(static_cast<std::size_t>(2 * kGrowth + 1), 0);
  } else if (b < first_) {
    const std::int64_t add = first_ - b + kGrowth;
    counts_.insert(counts_.begin(), static_cast<std::size_t>(add), 0);
    first_ -= add;
  } else if (b >= first_ + static_cast<std::int64_t>(counts_.size())) {
    counts_.resize(static_cast<std::size_t>(b - first_ + 1 + kGrowth), 0);
  }
  ++counts_[static_cast<std::size_t>(b - first_)];
}

double StreamingStats::order_statistic(std::uint64_t rank) const {
  if (rank == 0) return min_;
  if (rank + 1 >= n_) return max_;
  if (rank < small_) return 0.0;
  std::uint64_t seen = small_;
  for (std::size_t i = 0; i < counts_.size(); ++i) {
    seen += counts_[i];
    if (rank < seen) {
      return std::clamp(value_of(first_ + static_cast<std::int64_t>(i)), min_, max_);
    }
  }
  return max_;
}

double StreamingStats::quantile(double q) const {
  if (n_ == 0) return 0.0;
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(n_ - 1);
  const auto lo = static_cast<std::uint64_t>(std::floor(pos));
  const std::uint64_t hi = std::min(lo + 1, n_ - 1);
  const double a = order_statistic(lo);
  const double b = order_statistic(hi);
  return a + (b - a) * (pos - static_cast<double>(lo));
}

}  // namespace swarm::sim
