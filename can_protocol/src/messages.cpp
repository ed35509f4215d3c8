#include "can_protocol/messages.hpp"

#include <utility>

#include "can_protocol/signal_codec.hpp"
#include "field_layout.hpp"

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

template <typename T, typename Raw>
T as(Raw raw) {
  return static_cast<T>(raw);
}

// Message T's payload signals straight from its frame's word (field_layout.hpp), each
// signal's position, scale and offset a constant: decode() runs for every frame heard.
template <MessageType T>
struct Payload {
  static constexpr std::size_t K = layout::index_of(T);
  std::uint64_t word;

  template <std::uint8_t I>
  auto raw() const {
    return layout::field_value<K, P(I)>(word);
  }
  template <std::uint8_t I>
  float real() const {
    return to_physical(kMessages[K].signals[P(I)], raw<I>());
  }
  // Every signal of the frame (counter and payload) within its range.
  bool in_range() const { return in_range(std::make_index_sequence<kMessages[K].signal_count>{}); }

 private:
  template <std::size_t... I>
  bool in_range(std::index_sequence<I...>) const {
    return (layout::field_in_range<K, I>(layout::field_value<K, I>(word)) && ...);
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
  std::size_t k = 0;
  std::uint64_t word = 0;
  const Status st = layout::identify(f, k, word);
  if (st != Status::Ok) return st;
  // Checked before anything is written: a frame that does not decode leaves `out` as it was.
  Message m;
  m.type = kMessages[k].type;
  m.sender = sender_of(f.id);
  m.counter = static_cast<std::uint8_t>((word >> kCounterSignalSpec.start_bit) &
                                        layout::mask_of(kCounterSignalSpec.length));
  switch (m.type) {
    case MessageType::Sync: {
      const Payload<MessageType::Sync> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.sync = Sync{as<std::uint32_t>(p.raw<0>()), as<std::uint8_t>(p.raw<1>())};
      break;
    }
    case MessageType::ReshapeCommand: {
      const Payload<MessageType::ReshapeCommand> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.reshape = ReshapeCommand{as<std::uint8_t>(p.raw<0>()),
                                 as<ReshapeCase>(p.raw<1>()),
                                 as<Merge>(p.raw<2>()),
                                 as<Phase>(p.raw<3>()),
                                 p.real<4>(),
                                 p.real<5>()};
      break;
    }
    case MessageType::ObstacleReport: {
      const Payload<MessageType::ObstacleReport> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.obstacle = ObstacleReport{as<std::uint8_t>(p.raw<0>()), p.real<1>(), p.real<2>(),
                                  p.real<3>(), p.real<4>()};
      break;
    }
    case MessageType::GapReport: {
      const Payload<MessageType::GapReport> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.gap = GapReport{p.real<0>(), p.real<1>(), p.real<2>()};
      break;
    }
    case MessageType::SlotAssignment: {
      const Payload<MessageType::SlotAssignment> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.slot = SlotAssignment{as<std::uint8_t>(p.raw<0>()), as<NodeId>(p.raw<1>()),
                              as<std::uint8_t>(p.raw<2>()), as<std::uint8_t>(p.raw<3>())};
      break;
    }
    case MessageType::AgentPose: {
      const Payload<MessageType::AgentPose> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.pose = AgentPose{p.real<0>(), p.real<1>(), p.real<2>()};
      break;
    }
    case MessageType::AgentMotion: {
      const Payload<MessageType::AgentMotion> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.motion = AgentMotion{p.real<0>(),
                             p.real<1>(),
                             as<Mode>(p.raw<2>()),
                             as<Role>(p.raw<3>()),
                             as<NodeId>(p.raw<4>()),
                             as<std::uint8_t>(p.raw<5>())};
      break;
    }
    case MessageType::Heartbeat: {
      const Payload<MessageType::Heartbeat> p{word};
      if (!p.in_range()) return Status::OutOfRange;
      m.heartbeat = Heartbeat{as<std::uint32_t>(p.raw<0>()),  as<std::uint8_t>(p.raw<1>()),
                              as<Mode>(p.raw<2>()),           as<std::uint8_t>(p.raw<3>()),
                              as<FailsafeReason>(p.raw<4>()), as<NodeId>(p.raw<5>())};
      break;
    }
  }
  out = m;
  return Status::Ok;
}

}  // namespace swarm::can
