#pragma once

namespace swarm::hal {

// Velocity and heading setpoint for the vehicle's own low-level controller, world frame.
struct MotionSetpoint {
  float vx_mps = 0.0f;
  float vy_mps = 0.0f;
  float heading_rad = 0.0f;
};

class MotionCommand {
 public:
  virtual void command(const MotionSetpoint& setpoint) = 0;

 protected:
  ~MotionCommand() = default;
};

}  // namespace swarm::hal
