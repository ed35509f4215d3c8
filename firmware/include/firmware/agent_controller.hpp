#pragma once
// One agent's complete controller. It owns all of its state (no globals, no heap), so any
// number of instances can live in one process; everything it senses or does goes through
// the HAL it is given. step() runs once per tick of the HAL clock:
//
//   every tick        receive and decode frames; read sensors; Obstacle_Detection and
//                     Navigation (Algorithm 1); fly (leader: route or gap passage; follower:
//                     V slot, queue place or Turn-Back slot); obstacle avoidance and the
//                     separation layer; motion setpoint
//   state period      AgentPose + AgentMotion (10 Hz by default); the leader adds its
//                     ReshapeCommand and, with obstacles ahead, ObstacleReport and GapReport
//   heartbeat period  Heartbeat (1 Hz)
//   Turn-Back         the leader registers CShape onto TShape (TPS-RPM, spread over steps)
//                     and sends the SlotAssignment set, a few frames per tick
//
// Swarm phases (the leader's ReshapeCommand carries them; docs/ALGORITHM.md):
//   Formation -> Reshape (obstacles ahead: gap -> queue, else avoidance) -> TurnBack (every
//   agent past the exit line: registration, fresh slots) -> Formation (CShape == TShape).
#include <array>
#include <cstdint>

#include "can_protocol/messages.hpp"
#include "firmware/agent_config.hpp"
#include "firmware/avoidance.hpp"
#include "firmware/diagnostics.hpp"
#include "firmware/fix_filter.hpp"
#include "firmware/membership.hpp"
#include "firmware/navigation.hpp"
#include "firmware/neighbour_table.hpp"
#include "firmware/obstacle_detection.hpp"
#include "firmware/rate_group.hpp"
#include "firmware/registration.hpp"
#include "firmware/slot_table.hpp"
#include "hal/hal.hpp"

namespace swarm::fw {

// What the controller decided in its last step, for logs and tests.
struct ControllerStatus {
  can::Mode mode = can::Mode::Standby;
  can::Role role = can::Role::Follower;
  can::Phase phase = can::Phase::Formation;  // swarm phase as this agent knows it
  std::uint8_t slot = 0;
  can::NodeId leader = 0;  // node followed: immediate leader (V) or temporary leader (queue)
  Point target;            // position aimed at
  bool target_valid = false;
  bool avoiding = false;  // the avoidance layer changed the velocity this step
  hal::MotionSetpoint setpoint;
  std::uint8_t waypoint = 0;  // leader: index of the route point flown to
  bool route_done = false;
  std::uint8_t epoch = 0;  // reshape episode
};

// The gap the leader is flying through, world frame.
struct GapTrack {
  bool latched = false;
  Point centre;
  Point axis{1.0f, 0.0f};  // unit, direction of passage
  float width_m = 0.0f;
  bool passed = false;  // the leader is through
};

// Gaps the leader has found narrower than Safe_dist (world frame): a later, coarser look at
// one of them (from farther, or another angle) never makes it wide enough again. The world
// is static, so they are kept for the mission; when all slots are used the oldest goes.
struct NarrowGapMemory {
  static constexpr std::size_t kCapacity = 4;
  std::array<GapTrack, kCapacity> gaps{};  // `latched`: the slot is in use
  std::uint8_t next = 0;                   // the slot the next one takes
  std::uint32_t overwritten = 0;           // gaps forgotten to make room (reported, not silent)
};

// The path a follower's temporary leader has flown in the queue (its broadcast positions, one
// every 1/16 of the queue spacing), so that the follower flies the path one spacing behind it
// rather than cut its turns: aiming one spacing behind it along its velocity puts the aim
// point inside the turn, and down a queue of N the cuts add up (two gaps in a row, the second
// on the other side: the fourth in the queue hit the first wall's edge).
struct QueueTrail {
  static constexpr std::size_t kPoints = 40;  // 2.5 spacings of path
  std::array<Point, kPoints> p{};
  std::uint8_t head = 0;   // index of the newest point
  std::uint8_t count = 0;  // points stored
  can::NodeId of = 0;      // the temporary leader it is the path of
  std::uint8_t epoch = 0;
};

// Where the leader left the obstacles: Turn-Back starts there.
struct ExitLine {
  bool known = false;
  Point point;
  Point axis{1.0f, 0.0f};
};

class AgentController {
 public:
  AgentController(const AgentConfig& config, hal::Hal hal);
  AgentController(const AgentController&) = delete;
  AgentController& operator=(const AgentController&) = delete;

  void step();

  const AgentConfig& config() const { return cfg_; }
  const Diagnostics& diagnostics() const { return diag_; }
  const ControllerStatus& status() const { return status_; }
  const Navigation& navigation() const { return nav_; }
  const NeighbourTable& neighbours() const { return table_; }
  const Membership& membership() const { return members_; }
  const Detection& detection() const { return detection_; }
  const SlotTable& slots() const { return slots_; }
  const GapTrack& gap() const { return gap_; }
  const NarrowGapMemory& narrow_gaps() const { return narrow_gaps_; }
  const ExitLine& exit_line() const { return exit_; }
  const Registration& registration() const { return registration_; }

 private:
  struct Counters {  // rolling counter per message type we send
    std::uint8_t pose = 0, motion = 0, heartbeat = 0, obstacle = 0, gap = 0, reshape = 0, slot = 0;
  };

  // agent_controller.cpp: the step, receiving, sending
  void receive(hal::Tick now);
  void dispatch(const can::Message& m, hal::Tick now);
  void on_reshape_command(const can::ReshapeCommand& m);
  void on_slot_assignment(const can::SlotAssignment& m);
  void broadcast(hal::Tick now);
  void send_slot_assignments();
  template <typename M>
  bool send(const M& message, std::uint8_t& counter);
  bool leader_pose(hal::Tick now, SwarmPose& out) const;
  Shape current_shape(hal::Tick now) const;
  float dt_s() const;
  bool neighbour(can::NodeId id, hal::Tick now, NeighbourState& out) const;
  // heading_if_slow is the heading when hardly moving; with hold_heading, always (unless the
  // avoidance layer turned the velocity).
  void finish_velocity(hal::Tick now, Point v, float heading_if_slow, bool hold_heading = false);

  // leader.cpp: route, gap passage, the swarm's phases, Turn-Back registration
  void lead(hal::Tick now);
  void start_episode(const ReshapeDecision& d);
  bool track_gap();
  void remember_narrow_gap(const GapTrack& g);
  bool queue_in_passage(hal::Tick now) const;
  void apply_gap_memory();
  void track_exit(hal::Tick now);
  void start_registration(hal::Tick now);
  void assign_slots(const RegistrationResult* r);
  Point route_velocity(float& heading);
  Point gap_velocity();

  // follower.cpp: V slot, queue place, Turn-Back slot
  void follow(hal::Tick now);
  bool fly_v_slot(hal::Tick now, Point& v, float& heading);
  bool fly_queue(hal::Tick now, Point& v, float& heading);
  bool trail_point(const NeighbourState& tl, Point& aim, Point& tangent);
  bool fly_turn_back_slot(hal::Tick now, Point& v, float& heading);
  bool chained_reference(std::uint8_t slot, hal::Tick now, NeighbourState& ref) const;
  bool track(Point target, const NeighbourState& ref, Point& v, float& heading);

  AgentConfig cfg_;
  hal::Hal hal_;
  StepClock clock_;
  hal::Tick boot_tick_ = 0;
  Diagnostics diag_;
  ControllerStatus status_;
  NeighbourTable table_;
  Membership members_;  // who is in the swarm, and in this episode (membership.hpp)
  Navigation nav_;
  SlotTable slots_;
  SlotTable queue_slots_;  // the table when the episode began: the queue's order (followers)
  SlotAssignmentCollector collector_;
  hal::RangeScan scan_{};
  Detection detection_{};
  hal::LocalizationFix fix_{};  // filtered (FixFilter): what the controller flies by
  FixFilter fix_filter_;
  Counters counters_;
  AvoidState avoid_state_;
  bool had_reference_ = false;   // a leader state was ever available (followers)
  bool has_gap_centre_ = false;  // the leader's GapReport (followers)
  bool emerged_ = false;         // out of this episode's passage once, in Turn-Back (followers)
  QueueTrail trail_;             // the temporary leader's path (followers, in the queue)
  Point gap_centre_;

  // Swarm phase as the leader commands it (followers) or decides it (leader).
  can::Phase phase_ = can::Phase::Formation;
  std::uint8_t epoch_ = 0;
  bool assignment_applied_ = false;  // Turn-Back slots of this epoch in force

  // Leader only.
  Point leg_origin_;  // where the current route leg began: its bearing orients the V
  bool leg_origin_known_ = false;
  GapTrack gap_;
  NarrowGapMemory narrow_gaps_;
  ExitLine exit_;
  Registration registration_;
  bool registering_ = false;
  bool registration_started_ = false;  // start() ran this step: anneal from the next
  std::array<std::uint8_t, kMaxAgents + 1> assigned_{};  // slot per agent from the registration
  std::array<can::NodeId, kMaxAgents> registered_{};     // agent of each registered point
  std::uint8_t assignment_frames_left_ = 0;              // SlotAssignment frames still to send
  std::uint8_t assignment_cursor_ = 0;
  std::uint16_t formation_announce_ = 0;  // ticks we keep telling "formation" after an episode
};

}  // namespace swarm::fw
