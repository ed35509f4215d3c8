#pragma once
// The leader's gap passage (part of its planner, leader_planner.hpp): the gap it latches and
// flies through, the gaps it has found too narrow, and the exit line where it left the
// obstacles. World frame throughout.
//
// Memory between steps: the latched gap (GapTrack), the narrow gaps (NarrowGapMemory, 4 of
// them) and the exit line: 168 bytes.
#include <array>
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "firmware/link.hpp"
#include "firmware/navigation.hpp"
#include "firmware/obstacle_detection.hpp"
#include "hal/localization.hpp"
#include "hal/range_sensor.hpp"

namespace swarm::fw {

// The gap the leader is flying through, world frame.
struct GapTrack {
  bool latched = false;
  Point centre;
  Point axis{1.0f, 0.0f};  // unit, direction of passage
  float width_m = 0.0f;
  bool passed = false;            // the leader is through
  std::uint8_t narrow_looks = 0;  // looks in a row narrower than Safe_dist (track())
  bool entered = false;           // the leader has had its walls beside it: committed
};

// A look narrower than Safe_dist refuses the latched passage only when this many in a row
// show it (3 steps, 60 ms at 50 Hz): range noise can split one wall into two obstacles with a
// "gap" between them for one scan, and one such look refused a passage for good.
inline constexpr std::uint8_t kNarrowLooksToRefuse = 3;

// Once the leader has the passage's walls beside it, a closer look refuses the passage only
// when it is narrower than the avoidance corridor (2 avoid_half_width_m), which no vehicle
// can fly keeping its clearance; narrower than Safe_dist no longer does. Range noise puts
// returns inside the true faces, and at the mouth, with both faces close and many beams on
// them, the narrowest look read 0.2 to 1.6 m below the true width (fault campaign: 14 of the
// 25 no-crash DFRPSR runs that never got through were a 6.2 to 10 m passage refused there at
// 5.5 to 5.98 m). Refused at its mouth, the leader went on in case 2 with the gap it was in
// closed round it, and hovered there to the end. The paper decides at the mouth, once.
inline constexpr float kCommittedCorridors = 2.0f;

// A follower in a gap episode: marks the gaps of its own `detection` that are the passage the
// leader reports (GapReport's centre, `reported`) as committed, so that its own noisy look at
// the passage, narrower than the leader's, does not close it round the queue (the leader's
// decision stands until the leader makes another: a fresh episode).
void mark_reported_passage(Detection& detection, Point reported, const hal::LocalizationFix& fix,
                           const AgentConfig& cfg);

// The passages the leader has reported in this episode, for a follower: with gaps in close
// succession one episode spans them, and the leader's GapReport names the next gap as soon as
// it has latched it, while the rear of the queue is still inside the first. Marking only the
// gap named last, the agents still in the first passage read it narrower than Safe_dist on
// their own noisy looks, closed it round themselves and hovered in it to the end (fault
// campaign, no crash: scenes 46 and 498, the rear four of 14 agents). Every passage reported
// in the episode stays committed until the episode ends (`clear`: back in formation, or a
// fresh episode). Capacity 4 (a queue spans at most a few passages); when full, the oldest
// goes, counted.
struct ReportedPassages {
  static constexpr std::size_t kCapacity = 4;
  std::array<Point, kCapacity> centres{};
  std::uint8_t count = 0;
  std::uint32_t overwritten = 0;

  // The leader's latest report: the same passage as the last one noted (its latched centre
  // moves as it looks closer) updates it, another one is added.
  void note(Point reported, const AgentConfig& cfg);
  void clear() { count = 0; }
  // Marks the gaps of `detection` that are any of the noted passages (mark_reported_passage).
  void mark(Detection& detection, const hal::LocalizationFix& fix, const AgentConfig& cfg) const;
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

// Where the leader left the obstacles: Turn-Back starts there.
struct ExitLine {
  bool known = false;
  Point point;
  Point axis{1.0f, 0.0f};
};

class GapPassage {
 public:
  // Another episode: no gap latched, no exit line (the narrow gaps are kept).
  void restart() {
    gap_ = GapTrack{};
    exit_ = ExitLine{};
  }

  // Latches the gap of the current detection, follows it while it stays the same passage, and
  // moves on to the next one once the leader is through (two gaps in a row). The latched width
  // is the narrowest any look at the passage has shown (each look is an upper bound of the true
  // width, docs/ALGORITHM.md "Gap width"). False when that has fallen below Safe_dist: the gap
  // is then forgotten as a passage and remembered as too narrow.
  bool track(const Detection& detection, const hal::LocalizationFix& fix,
             const hal::RangeScan& scan, const AgentConfig& cfg);
  // What the leader knows of the gaps in view: one it found too narrow stays too narrow (a look
  // from farther or from another angle can only show it wider than it is), and so does a gap
  // whose passage it found too narrow further along its axis, within `reach_m` (the sensor's
  // range) of it. Then Detection::gap is chosen again.
  void apply_memory(Detection& detection, const hal::LocalizationFix& fix, const AgentConfig& cfg,
                    float reach_m) const;
  // Marks the gaps of `detection` that are the passage the leader has entered (Gap::committed)
  // so that close_narrow_gaps leaves it open round the leader whatever one look reads.
  void mark_committed(Detection& detection, const hal::LocalizationFix& fix,
                      const AgentConfig& cfg) const;
  // The exit line: where the leader is once through the gap, or once no obstacle is ahead of
  // it in the avoidance cases.
  void track_exit(const ReshapeDecision& decision, const Detection& detection,
                  const hal::LocalizationFix& fix);
  // Pure pursuit of a point on the gap's axis a little ahead of the leader: aligned with the
  // passage before it reaches it, at cruise speed (the swarm does not slow down). `target`:
  // the point pursued.
  Point velocity(const hal::LocalizationFix& fix, const AgentConfig& cfg, Point& target) const;
  // Some follower is not yet out of the gap latched last (by the exit margin past its centre,
  // as the followers judge it), or not known: the queue is still in the passage.
  bool queue_in_passage(const NeighbourView& others, const Membership& members, can::NodeId leader,
                        const AgentConfig& cfg) const;

  const GapTrack& gap() const { return gap_; }
  const NarrowGapMemory& narrow_gaps() const { return narrow_gaps_; }
  const ExitLine& exit_line() const { return exit_; }

 private:
  void remember_narrow_gap(const GapTrack& g);

  GapTrack gap_;
  NarrowGapMemory narrow_gaps_;
  ExitLine exit_;
};

}  // namespace swarm::fw
