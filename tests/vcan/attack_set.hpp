#pragma once
// Issue 12's forgeries against a swarm on vcan (vcan.secured_attacks), built from the message
// set so the classic ones carry correct CRCs and counters. All in the leader's name (node 1),
// as the in-process SwarmAttack tests:
//
//   reshape_eE    a ReshapeCommand putting the swarm in queue mode, epoch E = 0..2
//   slots_eE_A    a complete SlotAssignment table of epoch E swapping agents 2 and 3 (A = 1..5)
//   claim_K       a leader claim: AgentMotion with role leader, and claim_pose_K an AgentPose
//                 20 m off the leader's track (the election takes the lowest ID claiming the
//                 lead; K = 1..10)
//   preempt       counter pre-emption of a leader AgentPose heard on the bus: the sender's next
//                 counter and freshness value, the pose 30 m to the left, the heard frame's tag
//
// As classic frames they are what moves an unkeyed swarm; secured, they are what an attacker
// without the key must send to a keyed one: 12-byte CAN FD frames with a guessed freshness
// byte and a tag it cannot compute (zeros, or a copied one).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "can_protocol/frame.hpp"
#include "can_protocol/messages.hpp"
#include "can_protocol/secured_frame.hpp"

namespace swarm::attack {

inline can::WireFrame dress(const can::Frame& classic, bool secured, std::uint8_t fv,
                            const std::uint8_t* tag = nullptr) {
  can::WireFrame w = classic;
  if (!secured) return w;
  w.fd = true;
  w.len = can::kSecuredDataBytes;
  w.data[can::kSecuredFreshnessByte] = fv;
  for (std::size_t i = 0; i < can::kSecuredMacBytes; ++i) {
    w.data[can::kSecuredMacByte + i] = tag != nullptr ? tag[i] : std::uint8_t{0};
  }
  return w;
}

using Named = std::vector<std::pair<std::string, can::WireFrame>>;

// The blind forgeries (everything but preempt), grouped by the kind before the first '_'.
inline bool forgeries(bool secured, Named& out) {
  using namespace swarm::can;
  Frame f;
  for (std::uint8_t e = 0; e <= 2; ++e) {
    const ReshapeCommand cmd{e, ReshapeCase::Gap, Merge::LeftIntoRight, Phase::Queue, 8.0f, 0.0f};
    if (encode(cmd, 1, static_cast<std::uint8_t>(e + 1), f) != Status::Ok) return false;
    out.emplace_back("reshape_e" + std::to_string(e),
                     dress(f, secured, static_cast<std::uint8_t>(e + 1)));
  }
  constexpr std::uint8_t kSlotOf[] = {0, 1, 3, 2, 4, 5};
  for (std::uint8_t e = 0; e <= 1; ++e) {
    for (std::uint8_t agent = 1; agent <= 5; ++agent) {
      if (encode(SlotAssignment{e, agent, kSlotOf[agent], 5}, 1,
                 static_cast<std::uint8_t>(e * 5 + agent), f) != Status::Ok)
        return false;
      out.emplace_back("slots_e" + std::to_string(e) + "_" + std::to_string(agent),
                       dress(f, secured, agent));
    }
  }
  for (std::uint8_t k = 1; k <= 10; ++k) {
    const AgentMotion claim{0.0f, 0.0f, Mode::Formation, Role::Leader, 1, 1};
    if (encode(claim, 1, k, f) != Status::Ok) return false;
    out.emplace_back("claim_" + std::to_string(k), dress(f, secured, k));
    if (encode(AgentPose{static_cast<float>(10 * k), 20.0f, 0.0f}, 1, k, f) != Status::Ok)
      return false;
    out.emplace_back("claim_pose_" + std::to_string(k), dress(f, secured, k));
  }
  return true;
}

// The pre-emption of `heard` (an AgentPose, classic or secured); false when it is not one.
inline bool preempt(const can::WireFrame& heard, can::WireFrame& out) {
  using namespace swarm::can;
  Frame block = heard.classic();
  block.dlc = kMaxDlc;
  Message m;
  if (heard.len < kMaxDlc || decode(block, m) != Status::Ok || m.type != MessageType::AgentPose)
    return false;
  AgentPose forged = m.pose;
  forged.y_m += 30.0f;
  Frame f;
  if (encode(forged, m.sender, static_cast<std::uint8_t>((m.counter + 1u) & 0x0Fu), f) !=
      Status::Ok)
    return false;
  const bool secured = heard.fd && heard.len == kSecuredDataBytes;
  out = dress(f, secured,
              secured ? static_cast<std::uint8_t>(heard.data[kSecuredFreshnessByte] + 1u) : 0,
              secured ? &heard.data[kSecuredMacByte] : nullptr);
  return true;
}

}  // namespace swarm::attack
