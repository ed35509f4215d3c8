// fw::FrameSecurity (firmware/frame_security.hpp): every seal and open branch, and the attacks
// of issue 12 at the frame level: counter pre-emption, replay of a recorded genuine frame,
// forged ReshapeCommand / SlotAssignment / membership and election claims without the key, a
// downgrade to the classic frame, and ID conflicts. Each attack also shows that the classic
// path of today (can::decode, CRC-8 + counter) takes the forged frame.
#include "firmware/frame_security.hpp"

#include <gtest/gtest.h>

#include <random>

#include "can_protocol/messages.hpp"
#include "can_protocol/sequence.hpp"
#include "firmware/registration_share.hpp"

namespace swarm::fw {
namespace {

using can::MessageType;

const can::AesKey kSwarmKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                               0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};
const can::AesKey kOtherKey = {0x60, 0x3d, 0xeb, 0x10, 0x15, 0xca, 0x71, 0xbe,
                               0x2b, 0x73, 0xae, 0xf0, 0x85, 0x7d, 0x77, 0x81};
constexpr std::uint8_t kAgents = 5;

can::Frame reshape(can::NodeId sender, std::uint8_t counter, can::Phase phase, float heading) {
  can::ReshapeCommand m;
  m.epoch = 3;
  m.reshape_case = can::ReshapeCase::Gap;
  m.merge = can::Merge::LeftIntoRight;
  m.phase = phase;
  m.spacing_m = 4.0f;
  m.heading_deg = heading;
  can::Frame f;
  EXPECT_EQ(can::encode(m, sender, counter, f), can::Status::Ok);
  return f;
}

can::Frame slot(can::NodeId sender, std::uint8_t counter, can::NodeId agent, std::uint8_t s) {
  can::Frame f;
  EXPECT_EQ(can::encode(can::SlotAssignment{7, agent, s, kAgents}, sender, counter, f),
            can::Status::Ok);
  return f;
}

can::Frame pose(can::NodeId sender, std::uint8_t counter, float x) {
  can::Frame f;
  EXPECT_EQ(can::encode(can::AgentPose{x, 5.6f, 0.0f}, sender, counter, f), can::Status::Ok);
  return f;
}

can::Frame heartbeat(can::NodeId sender, std::uint8_t counter) {
  can::Frame f;
  EXPECT_EQ(can::encode(can::Heartbeat{12, 3, can::Mode::Formation, 0}, sender, counter, f),
            can::Status::Ok);
  return f;
}

can::WireFrame sealed(FrameSecurity& sender, const can::Frame& f, std::uint32_t tick) {
  can::WireFrame w;
  EXPECT_EQ(sender.seal(f, tick, w), SealResult::Secured);
  return w;
}

// What an attacker without the key can send: the secured layout with a MAC it guessed.
can::WireFrame forged(const can::Frame& f, std::uint8_t fv, std::uint32_t guess) {
  can::WireFrame w;
  w.id = f.id;
  w.fd = true;
  w.len = can::kSecuredDataBytes;
  for (std::size_t i = 0; i < can::kMaxDlc; ++i) w.data[i] = f.data[i];
  w.data[can::kSecuredFreshnessByte] = fv;
  for (std::size_t i = 0; i < can::kSecuredMacBytes; ++i) {
    w.data[can::kSecuredMacByte + i] = static_cast<std::uint8_t>(guess >> (8 * i));
  }
  return w;
}

// Today's receive path: the classic frame passes decode() and the sequence check.
bool classic_path_accepts(const can::Frame& f, can::SequenceCheck& seq) {
  can::Message m;
  if (can::decode(f, m) != can::Status::Ok) return false;
  std::uint8_t lost = 0;
  return seq.check(m.counter, lost) != can::Sequence::Repeated;
}

std::uint32_t count(const FrameSecurity& s, OpenResult r) {
  return s.counters().opened[static_cast<std::size_t>(r)];
}

TEST(FrameSecurity, TheTableSecuresEveryMessageButSync) {
  EXPECT_EQ(kSecuredMessageCount, can::kMessageCount - 1);
  EXPECT_EQ(secured_index(MessageType::Sync), -1);
  EXPECT_EQ(secured_index(MessageType::ReshapeCommand), 0);
}

TEST(FrameSecurity, SealedFramesOpenToTheSameBlockAtEverySkewInTheWindow) {
  for (int skew = -can::kMaxTickSkew - 2; skew <= can::kMaxTickSkew + 2; ++skew) {
    FrameSecurity leader(kSwarmKey, 1, kAgents);
    FrameSecurity follower(kSwarmKey, 2, kAgents);
    const can::Frame f = reshape(1, 0, can::Phase::Queue, 10.0f);
    const can::WireFrame w = sealed(leader, f, 1000);
    EXPECT_TRUE(w.fd);
    EXPECT_EQ(w.len, 12);
    can::Frame out;
    const auto own = static_cast<std::uint32_t>(1000 + skew);
    const OpenResult r = follower.open(w, own, out);
    if (skew < -can::kMaxTickSkew || skew > can::kMaxTickSkew) {
      EXPECT_EQ(r, OpenResult::OutOfWindow) << skew;
    } else {
      ASSERT_EQ(r, OpenResult::Authentic) << skew;
      EXPECT_EQ(out, f);
      can::Message m;
      EXPECT_EQ(can::decode(out, m), can::Status::Ok);
    }
  }
}

TEST(FrameSecurity, SyncStaysAClassicFrameBothWays) {
  FrameSecurity node(kSwarmKey, 2, kAgents);
  can::Frame sync;
  ASSERT_EQ(can::encode(can::Sync{42, 20}, can::kMasterNodeId, 0, sync), can::Status::Ok);
  can::WireFrame w;
  EXPECT_EQ(node.seal(sync, 42, w), SealResult::Unsecured);
  EXPECT_FALSE(w.fd);
  EXPECT_EQ(w.len, 8);
  can::Frame out;
  EXPECT_EQ(node.open(w, 42, out), OpenResult::Unsecured);
  EXPECT_EQ(out, sync);
  w.fd = true;
  EXPECT_EQ(node.open(w, 42, out), OpenResult::WrongFormat) << "Sync is never CAN FD";
  w.fd = false;
  w.len = 7;
  EXPECT_EQ(node.open(w, 42, out), OpenResult::WrongLength);
}

TEST(FrameSecurity, SealRefusesWhatItMustNotSend) {
  FrameSecurity node(kSwarmKey, 2, kAgents);
  can::WireFrame w;
  w.len = 99;
  EXPECT_EQ(node.seal(pose(3, 0, 1.0f), 5, w), SealResult::NotOwnId);
  can::Frame short_frame = pose(2, 0, 1.0f);
  short_frame.dlc = 7;
  EXPECT_EQ(node.seal(short_frame, 5, w), SealResult::WrongLength);
  can::Frame standard = pose(2, 0, 1.0f);
  standard.extended = false;
  EXPECT_EQ(node.seal(standard, 5, w), SealResult::WrongLength);
  can::Frame unknown = pose(2, 0, 1.0f);
  unknown.id = can::make_id(1, static_cast<MessageType>(0x14), 2);  // no such message
  EXPECT_EQ(node.seal(unknown, 5, w), SealResult::UnknownMessage);
  can::Frame reserved = pose(2, 0, 1.0f);
  reserved.id |= 1u << 9;
  EXPECT_EQ(node.seal(reserved, 5, w), SealResult::UnknownMessage);
  EXPECT_EQ(w.len, 99) << "a refused frame leaves the output alone";
  // 16 frames of one type per tick, then the 17th is refused until the next tick.
  for (std::uint8_t i = 0; i < can::kMaxFramesPerTick; ++i) {
    ASSERT_EQ(node.seal(heartbeat(2, i), 9, w), SealResult::Secured) << int{i};
  }
  EXPECT_EQ(node.seal(heartbeat(2, 0), 9, w), SealResult::Exhausted);
  EXPECT_EQ(node.seal(pose(2, 0, 1.0f), 9, w), SealResult::Secured) << "per type";
  EXPECT_EQ(node.seal(heartbeat(2, 1), 10, w), SealResult::Secured);
  const auto& c = node.counters().sealed;
  EXPECT_EQ(c[static_cast<std::size_t>(SealResult::Exhausted)], 1u);
  EXPECT_EQ(c[static_cast<std::size_t>(SealResult::NotOwnId)], 1u);
  EXPECT_EQ(c[static_cast<std::size_t>(SealResult::WrongLength)], 2u);
  EXPECT_EQ(c[static_cast<std::size_t>(SealResult::UnknownMessage)], 2u);
  EXPECT_EQ(c[static_cast<std::size_t>(SealResult::Secured)], 18u);
}

TEST(FrameSecurity, OpenRejectsMalformedFramesByReason) {
  FrameSecurity leader(kSwarmKey, 1, kAgents);
  FrameSecurity node(kSwarmKey, 2, kAgents);
  const can::WireFrame good = sealed(leader, pose(1, 0, 3.0f), 100);
  can::Frame out;
  can::WireFrame w = good;
  w.extended = false;
  EXPECT_EQ(node.open(w, 100, out), OpenResult::UnknownMessage);
  w = good;
  w.id = can::make_id(1, static_cast<MessageType>(0x14), 1);
  EXPECT_EQ(node.open(w, 100, out), OpenResult::UnknownMessage);
  w = good;
  w.id |= 1u << 12;  // reserved bit
  EXPECT_EQ(node.open(w, 100, out), OpenResult::UnknownMessage);
  w = good;
  w.id |= 1u << 29;  // not a 29-bit identifier
  EXPECT_EQ(node.open(w, 100, out), OpenResult::UnknownMessage);
  for (const std::uint8_t len : {0, 8, 11, 13, 16, 64}) {
    w = good;
    w.len = len;
    EXPECT_EQ(node.open(w, 100, out), OpenResult::WrongLength) << int{len};
  }
  EXPECT_EQ(count(node, OpenResult::UnknownMessage), 4u);
  EXPECT_EQ(count(node, OpenResult::WrongLength), 6u);
  EXPECT_EQ(node.open(good, 100, out), OpenResult::Authentic) << "none of them moved the state";
}

TEST(FrameSecurity, UnknownSendersAreRejectedBeforeTheMac) {
  FrameSecurity node(kSwarmKey, 2, kAgents);
  for (const can::NodeId sender : {can::NodeId{0}, can::NodeId{kAgents + 1}, can::kMaxNodeId}) {
    FrameSecurity other(kSwarmKey, sender, 127);
    const can::WireFrame w = sealed(other, heartbeat(sender, 0), 50);
    can::Frame out;
    EXPECT_EQ(node.open(w, 50, out), OpenResult::UnknownSender) << int{sender};
  }
  EXPECT_EQ(count(node, OpenResult::UnknownSender), 3u);
}

// Issue 12: the attacker sent the leader's next counter just before each genuine frame; 98 of
// 98 genuine frames were dropped as repeats. Here it sends, before each genuine frame, the
// leader's next freshness value with a forged payload and a guessed MAC.
TEST(FrameSecurityAttack, CounterPreEmptionCannotDropGenuineFrames) {
  FrameSecurity leader(kSwarmKey, 1, kAgents);
  FrameSecurity follower(kSwarmKey, 2, kAgents);
  can::SequenceCheck today;
  std::mt19937 rng(12);
  int genuine_accepted = 0, attacker_through_today = 0;
  for (std::uint32_t k = 0; k < 98; ++k) {
    const std::uint32_t tick = 200 + 5 * k;
    const auto counter = static_cast<std::uint8_t>(k & 0xF);
    const can::Frame evil = pose(1, counter, 35.6f);
    attacker_through_today += classic_path_accepts(evil, today) ? 1 : 0;
    const std::uint8_t next_fv = static_cast<std::uint8_t>(can::freshness_value(tick, 0));
    can::Frame out;
    EXPECT_EQ(follower.open(forged(evil, next_fv, rng()), tick, out), OpenResult::BadMac);
    const can::Frame genuine = pose(1, counter, 5.6f);
    if (follower.open(sealed(leader, genuine, tick), tick, out) == OpenResult::Authentic) {
      ++genuine_accepted;
      EXPECT_EQ(out, genuine);
    }
  }
  EXPECT_EQ(attacker_through_today, 98) << "the classic path takes every pre-empting frame";
  EXPECT_EQ(genuine_accepted, 98);
  EXPECT_EQ(count(follower, OpenResult::BadMac), 98u);
}

// A recorded genuine frame replayed: at once (stale), later (out of the window), and exactly
// 16 ticks later, where its 8 freshness bits rebuild to a fresh value (the MAC fails: it covers
// the full value).
TEST(FrameSecurityAttack, ReplayOfARecordedGenuineFrameIsRejected) {
  FrameSecurity leader(kSwarmKey, 1, kAgents);
  FrameSecurity follower(kSwarmKey, 2, kAgents);
  const can::Frame f = reshape(1, 4, can::Phase::Queue, 90.0f);
  const can::WireFrame recorded = sealed(leader, f, 400);
  can::Frame out;
  ASSERT_EQ(follower.open(recorded, 400, out), OpenResult::Authentic);
  EXPECT_EQ(follower.open(recorded, 400, out), OpenResult::Stale);
  EXPECT_EQ(follower.open(recorded, 402, out), OpenResult::Stale);
  EXPECT_EQ(follower.open(recorded, 410, out), OpenResult::OutOfWindow);
  EXPECT_EQ(follower.open(recorded, 416, out), OpenResult::BadMac);
  EXPECT_EQ(follower.open(recorded, 400 + 16 * 1000, out), OpenResult::BadMac);
  can::SequenceCheck today;
  EXPECT_TRUE(classic_path_accepts(f, today));
  EXPECT_TRUE(classic_path_accepts(reshape(1, 9, can::Phase::Queue, 90.0f), today))
      << "today: a replay with another counter resynchronises at once";
  // The next genuine frame is still taken.
  EXPECT_EQ(follower.open(sealed(leader, reshape(1, 5, can::Phase::Queue, 90.0f), 417), 417, out),
            OpenResult::Authentic);
}

// Issue 12: one forged ReshapeCommand put a follower in queue mode. Without the key, every
// guess of the 24-bit tag fails, and so does a tag made with another key.
TEST(FrameSecurityAttack, ForgedReshapeCommandWithoutTheKey) {
  FrameSecurity follower(kSwarmKey, 2, kAgents);
  FrameSecurity impostor(kOtherKey, 1, kAgents);
  const can::Frame evil = reshape(1, 0, can::Phase::Queue, 45.0f);
  can::SequenceCheck today;
  EXPECT_TRUE(classic_path_accepts(evil, today));
  std::mt19937 rng(1);
  can::Frame out;
  for (std::uint32_t i = 0; i < 4000; ++i) {
    const std::uint32_t tick = 1000 + i / 16;
    const auto fv = static_cast<std::uint8_t>(can::freshness_value(tick, i % 16));
    ASSERT_EQ(follower.open(forged(evil, fv, rng()), tick, out), OpenResult::BadMac) << i;
  }
  EXPECT_EQ(follower.open(sealed(impostor, evil, 2000), 2000, out), OpenResult::BadMac);
  // The classic frame itself (the protocol before issue 12) is refused outright.
  can::WireFrame classic;
  classic.id = evil.id;
  classic.len = 8;
  for (std::size_t i = 0; i < 8; ++i) classic.data[i] = evil.data[i];
  EXPECT_EQ(follower.open(classic, 2000, out), OpenResult::WrongFormat);
  EXPECT_EQ(count(follower, OpenResult::Authentic), 0u);
  EXPECT_EQ(follower.counters().rejected(), 4002u);
}

// Issue 12: three forged SlotAssignment frames moved agent 2 to another slot.
TEST(FrameSecurityAttack, ForgedSlotAssignmentsWithoutTheKey) {
  FrameSecurity leader(kSwarmKey, 1, kAgents);
  FrameSecurity follower(kSwarmKey, 2, kAgents);
  FrameSecurity impostor(kOtherKey, 1, kAgents);
  can::SequenceCheck today;
  can::Frame out;
  for (std::uint8_t k = 0; k < 3; ++k) {
    const can::Frame evil = slot(1, k, 2, 3);
    EXPECT_TRUE(classic_path_accepts(evil, today));
    EXPECT_EQ(follower.open(sealed(impostor, evil, 300 + k), 300 + k, out), OpenResult::BadMac);
  }
  const can::Frame genuine = slot(1, 3, 2, 2);
  ASSERT_EQ(follower.open(sealed(leader, genuine, 303), 303, out), OpenResult::Authentic);
  EXPECT_EQ(out, genuine);
}

// Membership and election claims: a forged Heartbeat of a member, one from a node ID outside
// the swarm, and a claim of a message type the table does not have (the election claim of
// issue 11 does not exist yet; when it is added the table must secure it:
// FrameSecurity.TheTableSecuresEveryMessageButSync and MessageTable.EveryMessageButSyncIsSecured).
TEST(FrameSecurityAttack, ForgedMembershipAndElectionClaims) {
  FrameSecurity impostor(kOtherKey, 1, 127);
  FrameSecurity outsider(kOtherKey, 9, 127);
  FrameSecurity follower(kSwarmKey, 2, kAgents);
  can::Frame out;
  EXPECT_EQ(follower.open(sealed(impostor, heartbeat(1, 0), 60), 60, out), OpenResult::BadMac);
  EXPECT_EQ(follower.open(sealed(outsider, heartbeat(9, 0), 60), 60, out),
            OpenResult::UnknownSender);
  can::WireFrame claim = sealed(impostor, heartbeat(1, 1), 61);
  claim.id = can::make_id(0, static_cast<MessageType>(0x14), 1);  // "I am the leader now"
  EXPECT_EQ(follower.open(claim, 61, out), OpenResult::UnknownMessage);
  // A leader claim through a message that exists: AgentMotion with Role = leader.
  can::Frame motion;
  ASSERT_EQ(can::encode(can::AgentMotion{0, 0, can::Mode::Formation, can::Role::Leader, 0, 1}, 3, 0,
                        motion),
            can::Status::Ok);
  FrameSecurity impostor3(kOtherKey, 3, kAgents);
  EXPECT_EQ(follower.open(sealed(impostor3, motion, 62), 62, out), OpenResult::BadMac);
  EXPECT_EQ(count(follower, OpenResult::Authentic), 0u);
}

TEST(FrameSecurityIdConflict, OwnEchoIsNotAConflict) {
  FrameSecurity node(kSwarmKey, 2, kAgents);
  can::Frame out;
  const can::WireFrame mine = sealed(node, pose(2, 0, 1.0f), 10);
  EXPECT_EQ(node.open(mine, 10, out), OpenResult::OwnEcho);
  EXPECT_FALSE(node.id_conflict());
  EXPECT_EQ(node.counters().rejected(), 0u);
  for (std::uint8_t i = 0; i < FrameSecurity::kEchoMemory; ++i)
    (void)sealed(node, heartbeat(2, i), 11);
  EXPECT_EQ(node.open(mine, 11, out), OpenResult::IdConflict)
      << "older than the echo memory: someone replays our frame";
}

TEST(FrameSecurityIdConflict, AnotherKeyedNodeWithOurIdRaisesTheState) {
  FrameSecurity node(kSwarmKey, 2, kAgents);
  FrameSecurity twin(kSwarmKey, 2, kAgents);  // misconfigured: the same node ID
  FrameSecurity forger(kOtherKey, 2, kAgents);
  can::Frame out;
  EXPECT_EQ(node.open(sealed(twin, pose(2, 0, 8.0f), 70), 70, out), OpenResult::IdConflict);
  EXPECT_TRUE(node.id_conflict());
  EXPECT_EQ(node.last_id_conflict_tick(), 70u);
  EXPECT_EQ(node.open(sealed(forger, pose(2, 1, 8.0f), 75), 75, out), OpenResult::IdConflict);
  EXPECT_EQ(node.last_id_conflict_tick(), 75u);
  EXPECT_EQ(node.counters().id_conflict_keyed, 1u);
  EXPECT_EQ(node.counters().id_conflict_forged, 1u);
  EXPECT_EQ(count(node, OpenResult::IdConflict), 2u);
  // Today's controller only counts rx_own_id; the classic frame passes decode().
  can::SequenceCheck today;
  EXPECT_TRUE(classic_path_accepts(pose(2, 0, 8.0f), today));
}

TEST(FrameSecurity, EveryRejectionIsCountedOnceAndRejectedSumsThem) {
  FrameSecurity leader(kSwarmKey, 1, kAgents);
  FrameSecurity node(kSwarmKey, 2, kAgents);
  can::Frame out;
  const can::WireFrame g = sealed(leader, pose(1, 0, 1.0f), 20);
  ASSERT_EQ(node.open(g, 20, out), OpenResult::Authentic);
  ASSERT_EQ(node.open(g, 20, out), OpenResult::Stale);
  can::WireFrame bad = sealed(leader, pose(1, 1, 1.0f), 21);
  bad.data[3] ^= 0x10;
  ASSERT_EQ(node.open(bad, 21, out), OpenResult::BadMac);
  ASSERT_EQ(node.open(sealed(leader, pose(1, 2, 1.0f), 22), 30, out), OpenResult::OutOfWindow);
  std::uint32_t total = 0;
  for (const std::uint32_t n : node.counters().opened) total += n;
  EXPECT_EQ(total, 4u);
  EXPECT_EQ(node.counters().rejected(), 3u);
}

TEST(FrameSecurity, NamesOfEveryResult) {
  for (std::size_t i = 0; i < kOpenResultCount; ++i) {
    EXPECT_STRNE(to_string(static_cast<OpenResult>(i)), "?") << i;
  }
  for (std::size_t i = 0; i < kSealResultCount; ++i) {
    EXPECT_STRNE(to_string(static_cast<SealResult>(i)), "?") << i;
  }
}

// The sealed frame's tag is the CMAC of the authenticated block as docs/PROTOCOL.md lays it
// out, built here byte by byte and tagged by the general multi-block Cmac::tag: an oracle
// independent of the word-wise path secure()/authenticate() take (can_protocol/secured_frame).
TEST(FrameSecurity, SealedTagIsTheCmacOfTheDocumentedBlockOnRandomFrames) {
  std::mt19937 rng(20261217u);
  for (int trial = 0; trial < 500; ++trial) {
    can::AesKey key;
    for (auto& b : key) b = static_cast<std::uint8_t>(rng());
    const can::Cmac mac(key);
    can::Frame c;
    c.id = static_cast<std::uint32_t>(rng()) & can::kExtendedIdMask;
    c.dlc = can::kMaxDlc;
    for (auto& b : c.data) b = static_cast<std::uint8_t>(rng());
    const std::uint32_t fv = static_cast<std::uint32_t>(rng());
    std::uint8_t block[16];
    for (int i = 0; i < 4; ++i) block[i] = static_cast<std::uint8_t>(c.id >> (8 * i));
    for (int i = 0; i < 8; ++i) block[4 + i] = c.data[static_cast<std::size_t>(i)];
    for (int i = 0; i < 4; ++i) block[12 + i] = static_cast<std::uint8_t>(fv >> (8 * (3 - i)));
    const can::CmacTag want = mac.tag(block, sizeof block);
    const can::SecuredFrame s = can::secure(mac, c, fv);
    for (std::size_t i = 0; i < can::kSecuredMacBytes; ++i) {
      ASSERT_EQ(s.data[can::kSecuredMacByte + i], want[i]) << "trial " << trial << " byte " << i;
    }
    // And it opens at the sender's tick, to the same classic frame; one flipped tag bit fails.
    can::FreshnessReceiver r;
    can::Frame out;
    ASSERT_EQ(can::authenticate(mac, s, can::freshness_tick(fv), r, out),
              can::Authenticity::Authentic)
        << "trial " << trial;
    ASSERT_EQ(out, c);
    can::SecuredFrame bad = s;
    bad.data[can::kSecuredMacByte + static_cast<std::size_t>(trial) % can::kSecuredMacBytes] ^=
        static_cast<std::uint8_t>(1u << (trial % 8));
    can::FreshnessReceiver fresh;
    ASSERT_EQ(can::authenticate(mac, bad, can::freshness_tick(fv), fresh, out),
              can::Authenticity::BadMac)
        << "trial " << trial;
  }
}

// The leader's registration share in a keyed step (registration_share.hpp): every authentic frame
// opened costs kRegistrationWorkPerAuthenticFrame units; never less than one unit.
TEST(RegistrationShare, AuthenticFramesComeOffTheShareDownToOneUnit) {
  const AgentConfig c{};
  EXPECT_EQ(registration_share(c, 0), c.registration_work_per_step) << "classic: the full share";
  EXPECT_EQ(registration_share(c, 27),
            c.registration_work_per_step - 27u * kRegistrationWorkPerAuthenticFrame);
  const std::uint32_t all = c.registration_work_per_step / kRegistrationWorkPerAuthenticFrame;
  EXPECT_EQ(registration_share(c, all + 1), 1u);
  EXPECT_EQ(registration_share(c, 0xFFFFFFFFu), 1u) << "no wrap";
}

}  // namespace
}  // namespace swarm::fw
