// Every field of every message at its limits: the minimum and maximum encode and decode,
// anything just beyond either, NaN and infinities are OutOfRange; angles that wrap reduce
// modulo 360 degrees instead.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "can_protocol/messages.hpp"
#include "can_protocol/signal_codec.hpp"

namespace swarm::can {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

const SignalSpec& signal(MessageType t, const char* name) {
  const MessageSpec& m = *find_spec(t);
  for (std::uint8_t i = 0; i < m.signal_count; ++i) {
    if (std::strcmp(m.signals[i].name, name) == 0) return m.signals[i];
  }
  ADD_FAILURE() << "no signal " << name;
  return m.signals[0];
}

template <typename T>
Status try_encode(const T& msg, Message* out = nullptr) {
  Frame f;
  Frame before = f;
  const Status st = encode(msg, 1, 0, f);
  if (st != Status::Ok) {
    EXPECT_EQ(f, before) << "frame written although encoding failed";
    return st;
  }
  Message m;
  EXPECT_EQ(decode(f, m), Status::Ok);
  if (out != nullptr) *out = m;
  return st;
}

// A real-valued field: set(msg, v) writes it, get(decoded) reads it back.
template <typename T, typename Set, typename Get>
void check_real(MessageType type, const char* name, Set set, Get get) {
  const SignalSpec& s = signal(type, name);
  SCOPED_TRACE(std::string(find_spec(type)->name) + "." + name);
  ASSERT_FALSE(s.wraps);
  const float tol = s.scale_f() * 1e-3f;
  Message d;
  T msg{};
  set(msg, s.min_f());
  ASSERT_EQ(try_encode(msg, &d), Status::Ok);
  EXPECT_NEAR(get(d), s.min_f(), tol);
  set(msg, s.max_f());
  ASSERT_EQ(try_encode(msg, &d), Status::Ok);
  EXPECT_NEAR(get(d), s.max_f(), tol);
  // Half an LSB inside either limit still rounds onto it.
  set(msg, s.max_f() - 0.49f * s.scale_f());
  ASSERT_EQ(try_encode(msg, &d), Status::Ok);
  EXPECT_NEAR(get(d), s.max_f(), tol);
  set(msg, s.min_f() + 0.49f * s.scale_f());
  ASSERT_EQ(try_encode(msg, &d), Status::Ok);
  EXPECT_NEAR(get(d), s.min_f(), tol);
  // Just beyond: the next float, and one LSB.
  for (float v : {std::nextafter(s.min_f(), -kInf), s.min_f() - s.scale_f(),
                  std::nextafter(s.max_f(), kInf), s.max_f() + s.scale_f(), kNaN, -kNaN, kInf,
                  -kInf, std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest()}) {
    set(msg, v);
    EXPECT_EQ(try_encode(msg), Status::OutOfRange) << v;
  }
}

// An integer (or enumerated) field whose C++ type spans [type_lo, type_hi].
template <typename T, typename Set, typename Get>
void check_int(MessageType type, const char* name, std::int64_t type_lo, std::int64_t type_hi,
               Set set, Get get) {
  const SignalSpec& s = signal(type, name);
  SCOPED_TRACE(std::string(find_spec(type)->name) + "." + name);
  Message d;
  T msg{};
  for (std::int64_t v : {s.raw_min(), s.raw_max(), (s.raw_min() + s.raw_max()) / 2}) {
    set(msg, v);
    ASSERT_EQ(try_encode(msg, &d), Status::Ok) << v;
    EXPECT_EQ(get(d), v);
  }
  if (s.raw_min() - 1 >= type_lo) {
    set(msg, s.raw_min() - 1);
    EXPECT_EQ(try_encode(msg), Status::OutOfRange) << "min - 1";
  }
  if (s.raw_max() + 1 <= type_hi) {
    set(msg, s.raw_max() + 1);
    EXPECT_EQ(try_encode(msg), Status::OutOfRange) << "max + 1";
    set(msg, type_hi);
    EXPECT_EQ(try_encode(msg), Status::OutOfRange) << "type max";
  }
}

constexpr std::int64_t kU8 = 255;
constexpr std::int64_t kU32 = 4294967295;

#define REAL(T, member, view) \
  [](T& m, float v) { m.member = v; }, [](const Message& d) { return d.view.member; }
#define INT(T, member, view, FieldT)                               \
  [](T& m, std::int64_t v) { m.member = static_cast<FieldT>(v); }, \
      [](const Message& d) { return static_cast<std::int64_t>(d.view.member); }

TEST(FieldLimits, Sync) {
  check_int<Sync>(MessageType::Sync, "Tick", 0, kU32, INT(Sync, tick, sync, std::uint32_t));
  check_int<Sync>(MessageType::Sync, "StepMs", 0, kU8, INT(Sync, step_ms, sync, std::uint8_t));
}

TEST(FieldLimits, ReshapeCommand) {
  using T = ReshapeCommand;
  constexpr auto k = MessageType::ReshapeCommand;
  check_int<T>(k, "Epoch", 0, kU8, INT(T, epoch, reshape, std::uint8_t));
  check_int<T>(k, "Case", 0, kU8, INT(T, reshape_case, reshape, ReshapeCase));
  check_int<T>(k, "Merge", 0, kU8, INT(T, merge, reshape, Merge));
  check_int<T>(k, "Phase", 0, kU8, INT(T, phase, reshape, Phase));
  check_real<T>(k, "Spacing", REAL(T, spacing_m, reshape));
}

TEST(FieldLimits, ObstacleReport) {
  using T = ObstacleReport;
  constexpr auto k = MessageType::ObstacleReport;
  check_int<T>(k, "Count", 0, kU8, INT(T, count, obstacle, std::uint8_t));
  check_real<T>(k, "Distance", REAL(T, distance_m, obstacle));
  check_real<T>(k, "LeftEdge", REAL(T, left_edge_deg, obstacle));
  check_real<T>(k, "RightEdge", REAL(T, right_edge_deg, obstacle));
  check_real<T>(k, "ObsAng", REAL(T, obs_angle_deg, obstacle));
}

TEST(FieldLimits, GapReport) {
  using T = GapReport;
  constexpr auto k = MessageType::GapReport;
  check_real<T>(k, "CentreX", REAL(T, centre_x_m, gap));
  check_real<T>(k, "CentreY", REAL(T, centre_y_m, gap));
  check_real<T>(k, "Width", REAL(T, width_m, gap));
}

TEST(FieldLimits, SlotAssignment) {
  using T = SlotAssignment;
  constexpr auto k = MessageType::SlotAssignment;
  check_int<T>(k, "Epoch", 0, kU8, INT(T, epoch, slot, std::uint8_t));
  check_int<T>(k, "Agent", 0, kU8, INT(T, agent, slot, NodeId));
  check_int<T>(k, "Slot", 0, kU8, INT(T, slot, slot, std::uint8_t));
  check_int<T>(k, "AgentCount", 0, kU8, INT(T, agent_count, slot, std::uint8_t));
}

TEST(FieldLimits, AgentPose) {
  using T = AgentPose;
  constexpr auto k = MessageType::AgentPose;
  check_real<T>(k, "PosX", REAL(T, x_m, pose));
  check_real<T>(k, "PosY", REAL(T, y_m, pose));
}

TEST(FieldLimits, AgentMotion) {
  using T = AgentMotion;
  constexpr auto k = MessageType::AgentMotion;
  check_real<T>(k, "VelX", REAL(T, vx_mps, motion));
  check_real<T>(k, "VelY", REAL(T, vy_mps, motion));
  check_int<T>(k, "Mode", 0, kU8, INT(T, mode, motion, Mode));
  check_int<T>(k, "Role", 0, kU8, INT(T, role, motion, Role));
  check_int<T>(k, "Leader", 0, kU8, INT(T, leader, motion, NodeId));
  check_int<T>(k, "Slot", 0, kU8, INT(T, slot, motion, std::uint8_t));
}

TEST(FieldLimits, Heartbeat) {
  using T = Heartbeat;
  constexpr auto k = MessageType::Heartbeat;
  check_int<T>(k, "Uptime", 0, kU32, INT(T, uptime_s, heartbeat, std::uint32_t));
  check_int<T>(k, "Health", 0, kU8, INT(T, health, heartbeat, std::uint8_t));
  check_int<T>(k, "Mode", 0, kU8, INT(T, mode, heartbeat, Mode));
  check_int<T>(k, "Rejected", 0, kU8, INT(T, rejected, heartbeat, std::uint8_t));
  check_int<T>(k, "Failsafe", 0, kU8, INT(T, failsafe, heartbeat, FailsafeReason));
}

// --- wrapping angles -----------------------------------------------------------------------

struct WrapCase {
  float in;
  float expect;  // decoded, in [-180, 180)
};

// Heading LSB is 360/4096 deg = 0.087890625 deg.
constexpr float kLsb = static_cast<float>(kAngleLsb);
const WrapCase kWrapCases[] = {
    {0.0f, 0.0f},
    {-0.0f, 0.0f},
    {90.0f, 90.0f},
    {-90.0f, -90.0f},
    {179.99f, -180.0f},  // nearest grid point is +180, which is -180
    {180.0f, -180.0f},
    {-180.0f, -180.0f},
    {540.0f, -180.0f},
    {-540.0f, -180.0f},
    {-190.0f, 170.0f},  // 170 is not on the grid: checked to half an LSB
    {190.0f, -170.0f},
    {360.0f, 0.0f},
    {-360.0f, 0.0f},
    {720.0f, 0.0f},
    {359.9f, -0.1f},
    {180.0f - kLsb, 180.0f - kLsb},  // the maximum
    {179.95f, 180.0f - kLsb},        // rounds down onto the maximum
    {-180.04f, -180.0f},             // wraps to +179.96, rounds up to +180 = -180
    {-180.0f - kLsb, 180.0f - kLsb},
    {3600.5f, 0.5f},
    {-99999.0f, 81.0f},  // -99999 + 278 * 360
    {999999.0f, -81.0f},
};

template <typename T, typename Set, typename Get>
void check_wrapping(MessageType type, Set set, Get get) {
  const SignalSpec& s = signal(type, "Heading");
  SCOPED_TRACE(find_spec(type)->name);
  ASSERT_TRUE(s.wraps);
  for (const WrapCase& c : kWrapCases) {
    T msg{};
    set(msg, c.in);
    Message d;
    ASSERT_EQ(try_encode(msg, &d), Status::Ok) << c.in;
    const float got = get(d);
    EXPECT_GE(got, -180.0f) << c.in;
    EXPECT_LT(got, 180.0f) << c.in;
    EXPECT_NEAR(got, c.expect, 0.5f * kLsb + 1e-4f) << c.in;
    // Exactly on the raw grid.
    const float steps = got / kLsb;
    EXPECT_EQ(steps, std::round(steps)) << c.in;
  }
  for (float v : {kNaN, -kNaN, kInf, -kInf, 1.0e6f, -1.0e6f, 3.0e38f}) {
    T msg{};
    set(msg, v);
    EXPECT_EQ(try_encode(msg), Status::OutOfRange) << v;
  }
}

TEST(FieldLimits, AgentPoseHeadingWraps) {
  check_wrapping<AgentPose>(MessageType::AgentPose, REAL(AgentPose, heading_deg, pose));
}

TEST(FieldLimits, ReshapeHeadingWraps) {
  check_wrapping<ReshapeCommand>(MessageType::ReshapeCommand,
                                 REAL(ReshapeCommand, heading_deg, reshape));
}

TEST(FieldLimits, WrapIsExactModulo360AcrossManyTurns) {
  const SignalSpec& s = signal(MessageType::AgentPose, "Heading");
  for (std::int64_t raw = s.raw_min(); raw <= s.raw_max(); raw += 7) {
    const float base = to_physical(s, raw);
    for (int turns = -5; turns <= 5; ++turns) {
      std::int64_t got = 0;
      ASSERT_EQ(to_raw(s, base + 360.0f * static_cast<float>(turns), got), Status::Ok);
      ASSERT_EQ(got, raw) << base << " + " << turns << " turns";
    }
  }
}

}  // namespace
}  // namespace swarm::can
