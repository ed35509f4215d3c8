#include "firmware/safe_velocity.hpp"

#include "firmware/fmath.hpp"

namespace swarm::fw {
namespace {

constexpr float kEpsilon = 1.0e-5f;

float dot(Point a, Point b) {
  return a.x * b.x + a.y * b.y;
}

float cross(Point a, Point b) {
  return a.x * b.y - a.y * b.x;
}

float violation(const HalfPlane& h, Point u) {
  return dot(u, h.normal) - h.bound;
}

// On the boundary line of lines[i], within the disc and the half-planes lines[0..i): the point
// closest to `opt` (direction = false) or furthest along the unit vector `opt` (true).
bool on_line(const HalfPlane* lines, std::size_t i, float radius, Point opt, bool direction,
             Point& result) {
  const HalfPlane& h = lines[i];
  const Point p{h.normal.x * h.bound, h.normal.y * h.bound};  // the line's point nearest 0
  const Point d{-h.normal.y, h.normal.x};                     // along the line
  const float disc = radius * radius - h.bound * h.bound;
  if (disc < 0.0f) return false;  // the line misses the speed disc
  const float half = fm::sqrt(disc);
  float lo = -half, hi = half;
  for (std::size_t j = 0; j < i; ++j) {
    const float den = dot(d, lines[j].normal);
    const float num = lines[j].bound - dot(p, lines[j].normal);  // p + t d: t * den <= num
    if (fm::abs(den) <= kEpsilon) {
      if (num < 0.0f) return false;  // parallel and wholly outside
      continue;
    }
    const float t = num / den;
    if (den > 0.0f) {
      hi = fm::min(hi, t);
    } else {
      lo = fm::max(lo, t);
    }
    if (lo > hi) return false;
  }
  float t = 0.0f;
  if (direction) {
    t = dot(opt, d) > 0.0f ? hi : lo;
  } else {
    t = fm::clamp(dot({opt.x - p.x, opt.y - p.y}, d), lo, hi);
  }
  result = {p.x + t * d.x, p.y + t * d.y};
  return true;
}

// Incremental over lines[0..n): returns n on success, else the index of the first line that
// could not be met (result then satisfies lines[0..that index)).
std::size_t program(const HalfPlane* lines, std::size_t n, float radius, Point opt, bool direction,
                    Point& result) {
  if (direction) {
    result = {opt.x * radius, opt.y * radius};
  } else {
    const float len = fm::hypot(opt.x, opt.y);
    result = len > radius ? Point{opt.x * radius / len, opt.y * radius / len} : opt;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (violation(lines[i], result) > 0.0f) {
      const Point before = result;
      if (!on_line(lines, i, radius, opt, direction, result)) {
        result = before;
        return i;
      }
    }
  }
  return n;
}

// lines[0..hard) must hold; from `first` on, make the largest violation of the others as
// small as possible (ORCA's linearProgram3). `scratch` holds at least n lines.
void least_violation(const HalfPlane* lines, std::size_t n, std::size_t hard, std::size_t first,
                     float radius, HalfPlane* scratch, Point& result) {
  float worst = 0.0f;
  for (std::size_t i = first; i < n; ++i) {
    if (violation(lines[i], result) <= worst) continue;
    // Where line j is violated no more than line i: u . (n_j - n_i) <= b_j - b_i.
    std::size_t m = 0;
    for (std::size_t j = 0; j < hard; ++j) scratch[m++] = lines[j];
    for (std::size_t j = hard; j < i; ++j) {
      const Point ni = lines[i].normal, nj = lines[j].normal;
      if (fm::abs(cross(ni, nj)) <= kEpsilon && dot(ni, nj) > 0.0f) continue;  // same direction
      const Point dn{nj.x - ni.x, nj.y - ni.y};
      const float len = fm::hypot(dn.x, dn.y);
      scratch[m++] = {{dn.x / len, dn.y / len}, (lines[j].bound - lines[i].bound) / len};
    }
    const Point before = result;
    // Furthest against line i's normal: line i's violation as small as it gets.
    if (program(scratch, m, radius, {-lines[i].normal.x, -lines[i].normal.y}, true, result) < m) {
      result = before;  // only by rounding: the result is already feasible for that program
    }
    worst = violation(lines[i], result);
  }
}

}  // namespace

float closing_speed_limit(float room, float brake, float reaction_s) {
  if (!(room > 0.0f) || !(brake > 0.0f)) return 0.0f;
  const float bt = brake * reaction_s;
  return fm::sqrt(bt * bt + 2.0f * brake * room) - bt;
}

bool VelocityConstraints::add_hard(Point normal, float bound) {
  if (n_hard_ == kMaxHard) {
    ++dropped_;
    return false;
  }
  // Hard constraints come first in the program: the first soft one moves to the end.
  if (n_soft_ > 0) c_[n_hard_ + n_soft_] = c_[n_hard_];
  c_[n_hard_++] = {normal, bound};
  return true;
}

bool VelocityConstraints::add_soft(Point normal, float bound) {
  if (n_soft_ == kMaxSoft) {
    ++dropped_;
    return false;
  }
  c_[n_hard_ + n_soft_++] = {normal, bound};
  return true;
}

VelocityConstraints::Result VelocityConstraints::solve(Point preferred, float max_speed) const {
  Result r;
  const std::size_t n = n_hard_ + n_soft_;
  const float radius = fm::max(0.0f, max_speed);
  const std::size_t failed = program(c_.data(), n, radius, preferred, false, r.velocity);
  if (failed < n) {
    std::array<HalfPlane, kMaxHard + kMaxSoft> scratch;
    least_violation(c_.data(), n, n_hard_, failed, radius, scratch.data(), r.velocity);
  }
  for (std::size_t i = n_hard_; i < n; ++i) {
    r.soft_violation = fm::max(r.soft_violation, violation(c_[i], r.velocity));
  }
  r.feasible = failed == n;
  return r;
}

}  // namespace swarm::fw
