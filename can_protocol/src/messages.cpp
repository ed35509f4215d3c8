#include "can_protocol/messages.hpp"

#include "can_protocol/signal_codec.hpp"

namespace swarm::can {
namespace {

// Payload signal i of a message starts after the CRC and counter.
constexpr std::uint8_t P(std::uint8_t i) {
  return static_cast<std::uint8_t>(2u + i);
}

class Packer {
 public:
  explicit Packer(MessageType t) : spec_(*find_spec(t)) {}
  Packer& real(std::uint8_t i, float v) {
    if (status_ == Status::Ok) status_ = to_raw(spec_.signals[P(i)], v, raw_[P(i)]);
    return *this;
  }
  Packer& integer(std::uint8_t i, std::int64_t v) {
    raw_[P(i)] = v;
    return *this;
  }
  Status finish(NodeId sender, std::uint8_t counter, Frame& out) {
    if (status_ != Status::Ok) return status_;
    return pack(spec_, sender, counter, raw_, out);
  }

 private:
  const MessageSpec& spec_;
  RawSignals raw_{};
  Status status_ = Status::Ok;
};

template <typename T>
T as(std::int64_t raw) {
  return static_cast<T>(raw);
}

// The payload signals of message T in their units, with each signal's scale and offset a
// constant (decode() runs for every frame heard) rather than loaded through the spec.
template <MessageType T>
struct Physical {
  const RawSignals& r;
  float operator()(std::uint8_t i) const {
    constexpr const MessageSpec* spec = find_spec(T);
    return to_physical(spec->signals[P(i)], r[P(i)]);
  }
};

}  // namespace

Status encode(const Sync& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::Sync)
      .integer(0, m.tick)
      .integer(1, m.step_ms)
      .finish(sender, counter, out);
}

Status encode(const ReshapeCommand& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::ReshapeCommand)
      .integer(0, m.epoch)
      .integer(1, static_cast<std::int64_t>(m.reshape_case))
      .integer(2, static_cast<std::int64_t>(m.merge))
      .integer(3, static_cast<std::int64_t>(m.phase))
      .real(4, m.spacing_m)
      .real(5, m.heading_deg)
      .finish(sender, counter, out);
}

Status encode(const ObstacleReport& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::ObstacleReport)
      .integer(0, m.count)
      .real(1, m.distance_m)
      .real(2, m.left_edge_deg)
      .real(3, m.right_edge_deg)
      .real(4, m.obs_angle_deg)
      .finish(sender, counter, out);
}

Status encode(const GapReport& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::GapReport)
      .real(0, m.centre_x_m)
      .real(1, m.centre_y_m)
      .real(2, m.width_m)
      .finish(sender, counter, out);
}

Status encode(const SlotAssignment& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::SlotAssignment)
      .integer(0, m.epoch)
      .integer(1, m.agent)
      .integer(2, m.slot)
      .integer(3, m.agent_count)
      .finish(sender, counter, out);
}

Status encode(const AgentPose& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::AgentPose)
      .real(0, m.x_m)
      .real(1, m.y_m)
      .real(2, m.heading_deg)
      .finish(sender, counter, out);
}

Status encode(const AgentMotion& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::AgentMotion)
      .real(0, m.vx_mps)
      .real(1, m.vy_mps)
      .integer(2, static_cast<std::int64_t>(m.mode))
      .integer(3, static_cast<std::int64_t>(m.role))
      .integer(4, m.leader)
      .integer(5, m.slot)
      .finish(sender, counter, out);
}

Status encode(const Heartbeat& m, NodeId sender, std::uint8_t counter, Frame& out) {
  return Packer(MessageType::Heartbeat)
      .integer(0, m.uptime_s)
      .integer(1, m.health)
      .integer(2, static_cast<std::int64_t>(m.mode))
      .integer(3, m.rejected)
      .integer(4, static_cast<std::int64_t>(m.failsafe))
      .integer(5, m.leader)
      .finish(sender, counter, out);
}

Status decode(const Frame& f, Message& out) {
  const MessageSpec* spec = nullptr;
  RawSignals r{};
  const Status st = unpack(f, spec, r);
  if (st != Status::Ok) return st;
  auto raw = [&](std::uint8_t i) { return r[P(i)]; };

  Message m;
  m.type = spec->type;
  m.sender = sender_of(f.id);
  m.counter = static_cast<std::uint8_t>(r[kCounterSignal]);
  switch (spec->type) {
    case MessageType::Sync:
      m.sync = Sync{as<std::uint32_t>(raw(0)), as<std::uint8_t>(raw(1))};
      break;
    case MessageType::ReshapeCommand: {
      const Physical<MessageType::ReshapeCommand> real{r};
      m.reshape = ReshapeCommand{as<std::uint8_t>(raw(0)),
                                 as<ReshapeCase>(raw(1)),
                                 as<Merge>(raw(2)),
                                 as<Phase>(raw(3)),
                                 real(4),
                                 real(5)};
      break;
    }
    case MessageType::ObstacleReport: {
      const Physical<MessageType::ObstacleReport> real{r};
      m.obstacle = ObstacleReport{as<std::uint8_t>(raw(0)), real(1), real(2), real(3), real(4)};
      break;
    }
    case MessageType::GapReport: {
      const Physical<MessageType::GapReport> real{r};
      m.gap = GapReport{real(0), real(1), real(2)};
      break;
    }
    case MessageType::SlotAssignment:
      m.slot = SlotAssignment{as<std::uint8_t>(raw(0)), as<NodeId>(raw(1)),
                              as<std::uint8_t>(raw(2)), as<std::uint8_t>(raw(3))};
      break;
    case MessageType::AgentPose: {
      const Physical<MessageType::AgentPose> real{r};
      m.pose = AgentPose{real(0), real(1), real(2)};
      break;
    }
    case MessageType::AgentMotion: {
      const Physical<MessageType::AgentMotion> real{r};
      m.motion = AgentMotion{real(0),
                             real(1),
                             as<Mode>(raw(2)),
                             as<Role>(raw(3)),
                             as<NodeId>(raw(4)),
                             as<std::uint8_t>(raw(5))};
      break;
    }
    case MessageType::Heartbeat:
      m.heartbeat =
          Heartbeat{as<std::uint32_t>(raw(0)), as<std::uint8_t>(raw(1)),   as<Mode>(raw(2)),
                    as<std::uint8_t>(raw(3)),  as<FailsafeReason>(raw(4)), as<NodeId>(raw(5))};
      break;
  }
  out = m;
  return Status::Ok;
}

}  // namespace swarm::can
