#pragma once
// Receiver side of the 4-bit rolling counter (E2E profile-1 style): tells a fresh frame
// from a repeat of the last one, and counts frames lost in between.
#include <cstdint>

namespace swarm::can {

enum class Sequence : std::uint8_t {
  First,     // nothing seen before from this sender and message: accepted
  Fresh,     // counter advanced by one: accepted
  Lost,      // counter advanced by 2..kMaxCounterDelta: accepted, frames were lost
  Repeated,  // same counter as last time: a stale repeat, rejected
  Resync,    // jumped further than kMaxCounterDelta: accepted as a fresh start, counted
};

inline constexpr std::uint8_t kMaxCounterDelta = 3;

class SequenceCheck {
 public:
  // `lost` receives the number of frames missed (Lost only).
  constexpr Sequence check(std::uint8_t counter, std::uint8_t& lost) {
    lost = 0;
    counter &= 0x0Fu;
    if (!seen_) {
      seen_ = true;
      last_ = counter;
      return Sequence::First;
    }
    const auto delta = static_cast<std::uint8_t>((counter - last_) & 0x0Fu);
    if (delta == 0) return Sequence::Repeated;
    last_ = counter;
    if (delta == 1) return Sequence::Fresh;
    if (delta <= kMaxCounterDelta) {
      lost = static_cast<std::uint8_t>(delta - 1u);
      return Sequence::Lost;
    }
    return Sequence::Resync;
  }
  constexpr void reset() { seen_ = false; }

 private:
  bool seen_ = false;
  std::uint8_t last_ = 0;
};

}  // namespace swarm::can
