#pragma once
// Freshness values for authenticated frames (issue 12), in the manner of AUTOSAR SecOC with a
// time-based freshness value: the full value is the sender's control tick and the frame's index
// within that tick,
//
//   FV (32 bits) = tick (28 bits, modulo 2^28) << 4 | index (0..15, frames of this message
//                  type this sender sent earlier in the same tick)
//
// and a frame carries only its low 8 bits (SecOC profile 1: 8-bit truncated FV). The receiver
// rebuilds the full value as the one nearest its own tick with those low bits, so it never
// needs a synchronisation message: after any silence, a reboot or a lost burst the next genuine
// frame is fresh again. The MAC covers the full value, so an attacker without the key cannot
// move a receiver's state: a replay inside the window repeats an old value (rejected by the
// strictly increasing rule), one outside it rebuilds to another tick (the MAC fails), and a
// pre-empted value is only taken once its MAC has verified.
//
// What it needs: every agent's clock within kMaxTickSkew ticks of every other's (lockstep SYNC
// in the simulator, a GNSS-disciplined clock on a real swarm) and frames delivered within that
// skew. Capacity: at most kMaxFramesPerTick frames of one type per sender and tick (reported,
// never wrapped).
#include <cstdint>

namespace swarm::can {

inline constexpr std::uint32_t kFreshnessIndexBits = 4;
inline constexpr std::uint32_t kMaxFramesPerTick = 1u << kFreshnessIndexBits;
inline constexpr std::uint32_t kTruncatedFreshnessBits = 8;
inline constexpr std::uint32_t kTruncatedFreshnessMask = (1u << kTruncatedFreshnessBits) - 1u;
inline constexpr std::uint32_t kTickBitsInTruncated = kTruncatedFreshnessBits - kFreshnessIndexBits;
// Accepted difference between the sender's and the receiver's tick, either way. The truncated
// value holds 4 tick bits (16 ticks), so the rebuilt tick is unambiguous up to +-7; 4 ticks
// (80 ms at 50 Hz) covers a lockstep bus's one-tick delivery and queueing with room to spare.
inline constexpr std::int32_t kMaxTickSkew = 4;
static_assert(kMaxTickSkew < (1 << (kTickBitsInTruncated - 1)), "rebuilt tick must be unambiguous");

inline constexpr std::uint32_t kFreshnessTickMask = (1u << (32 - kFreshnessIndexBits)) - 1u;

constexpr std::uint32_t freshness_value(std::uint32_t tick, std::uint32_t index) {
  return ((tick & kFreshnessTickMask) << kFreshnessIndexBits) | (index & (kMaxFramesPerTick - 1u));
}
constexpr std::uint32_t freshness_tick(std::uint32_t fv) {
  return fv >> kFreshnessIndexBits;
}

// Sender side, one per message type: the next value for a frame sent in `tick`.
class FreshnessSender {
 public:
  // False (and `fv` untouched) when this tick already used every index: the frame must not be
  // sent; the caller counts it.
  constexpr bool next(std::uint32_t tick, std::uint32_t& fv) {
    tick &= kFreshnessTickMask;
    if (!started_ || tick != tick_) {
      started_ = true;
      tick_ = tick;
      used_ = 0;
    }
    if (used_ >= kMaxFramesPerTick) return false;
    fv = freshness_value(tick_, used_++);
    return true;
  }

 private:
  bool started_ = false;
  std::uint32_t tick_ = 0;
  std::uint32_t used_ = 0;
};

enum class Freshness : std::uint8_t {
  Fresh,       // rebuilt value newer than the last accepted one, tick within the skew
  Stale,       // not newer than the last accepted value: a replay or a duplicate
  OutOfWindow  // the rebuilt tick is further than kMaxTickSkew from ours
};

// Receiver side, one per (sender, message type). check() rebuilds and judges a value without
// changing anything; accept() records it, and is called only after the MAC verified.
class FreshnessReceiver {
 public:
  constexpr Freshness check(std::uint32_t truncated, std::uint32_t own_tick,
                            std::uint32_t& fv) const {
    fv = rebuild(truncated, own_tick);
    const std::int32_t skew = tick_difference(freshness_tick(fv), own_tick);
    if (skew > kMaxTickSkew || skew < -kMaxTickSkew) return Freshness::OutOfWindow;
    if (seen_ && !newer(fv, last_)) return Freshness::Stale;
    return Freshness::Fresh;
  }
  constexpr void accept(std::uint32_t fv) {
    seen_ = true;
    last_ = fv;
  }
  constexpr bool seen() const { return seen_; }
  constexpr std::uint32_t last() const { return last_; }

  // The full value with these low bits whose tick is nearest own_tick (modulo 2^28).
  static constexpr std::uint32_t rebuild(std::uint32_t truncated, std::uint32_t own_tick) {
    truncated &= kTruncatedFreshnessMask;
    const std::uint32_t tick_low = truncated >> kFreshnessIndexBits;
    const std::uint32_t span = 1u << kTickBitsInTruncated;
    const std::uint32_t own = own_tick & kFreshnessTickMask;
    // Candidate tick in [own - span/2, own + span/2) with the transmitted low tick bits.
    const std::uint32_t base = (own - span / 2u) & kFreshnessTickMask;
    const std::uint32_t offset = (tick_low - base) & (span - 1u);
    const std::uint32_t tick = (base + offset) & kFreshnessTickMask;
    return freshness_value(tick, truncated);
  }

 private:
  // a - b in ticks, modulo 2^28, as a signed difference.
  static constexpr std::int32_t tick_difference(std::uint32_t a, std::uint32_t b) {
    const std::uint32_t d = (a - b) & kFreshnessTickMask;
    const std::uint32_t half = (kFreshnessTickMask + 1u) / 2u;
    return d >= half ? -static_cast<std::int32_t>((kFreshnessTickMask + 1u) - d)
                     : static_cast<std::int32_t>(d);
  }
  // fv strictly after last, comparing ticks modulo 2^28 (a run far shorter than 2^27 ticks, 62
  // days at 50 Hz, never sees the wrap as a step back).
  static constexpr bool newer(std::uint32_t fv, std::uint32_t last) {
    const std::int32_t dt = tick_difference(freshness_tick(fv), freshness_tick(last));
    if (dt != 0) return dt > 0;
    return (fv & (kMaxFramesPerTick - 1u)) > (last & (kMaxFramesPerTick - 1u));
  }

  bool seen_ = false;
  std::uint32_t last_ = 0;
};

}  // namespace swarm::can
