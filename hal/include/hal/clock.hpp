#pragma once
#include <cstdint>

namespace swarm::hal {

// Monotonic time in ticks of the fixed controller step; the only time the firmware sees.
using Tick = std::uint32_t;

class Clock {
 public:
  virtual Tick now() const = 0;
  virtual std::uint32_t tick_period_us() const = 0;

 protected:
  ~Clock() = default;  // never deleted through the interface: no operator delete on target
};

}  // namespace swarm::hal
