#pragma once
// Everything the agent controller touches, handed to it at construction by a backend.
#include "hal/can_port.hpp"
#include "hal/clock.hpp"
#include "hal/localization.hpp"
#include "hal/motion.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::hal {

struct Hal {
  Clock& clock;
  CanPort& can;
  Localization& localization;
  RangeSensor& range;
  MotionCommand& motion;
};

}  // namespace swarm::hal
