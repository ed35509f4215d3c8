// Freshness values and secured frames (freshness.hpp, secured_frame.hpp): rebuilding the full
// value from 8 bits at every skew and across the tick wrap, the sender's per-tick index, and
// the attacks of issue 12 (counter pre-emption, replay, forgery, bit flips) on the receiver.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "can_protocol/message_set.hpp"
#include "can_protocol/signal_codec.hpp"

#include "can_protocol/secured_frame.hpp"

namespace swarm::can {
namespace {

const AesKey kKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                     0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};

Frame classic_frame(std::uint32_t id, std::uint8_t seed) {
  Frame f;
  f.id = id;
  f.dlc = kMaxDlc;
  for (std::size_t i = 0; i < kMaxDlc; ++i) f.data[i] = static_cast<std::uint8_t>(seed * 31u + i);
  return f;
}

TEST(Freshness, RebuildsEveryValueWithinTheUnambiguousSkew) {
  const std::uint32_t ticks[] = {
      0u, 1u, 7u, 8u, 100u, 12345u, kFreshnessTickMask - 3u, kFreshnessTickMask};
  for (const std::uint32_t own : ticks) {
    for (int skew = -7; skew <= 7; ++skew) {
      const std::uint32_t sender_tick =
          (own + static_cast<std::uint32_t>(skew)) & kFreshnessTickMask;
      for (std::uint32_t index = 0; index < kMaxFramesPerTick; ++index) {
        const std::uint32_t fv = freshness_value(sender_tick, index);
        EXPECT_EQ(FreshnessReceiver::rebuild(fv & kTruncatedFreshnessMask, own), fv)
            << "own " << own << " skew " << skew << " index " << index;
      }
    }
  }
}

TEST(Freshness, SkewBeyondTheWindowIsRejectedAndChangesNothing) {
  FreshnessReceiver r;
  std::uint32_t fv = 0;
  for (int skew = -8; skew <= 7; ++skew) {
    const std::uint32_t sender = static_cast<std::uint32_t>(1000 + skew);
    const Freshness f = r.check(freshness_value(sender, 0) & 0xFFu, 1000, fv);
    EXPECT_EQ(f, (skew < -kMaxTickSkew || skew > kMaxTickSkew) ? Freshness::OutOfWindow
                                                               : Freshness::Fresh)
        << skew;
  }
  EXPECT_FALSE(r.seen()) << "check() alone records nothing";
}

TEST(Freshness, StrictlyIncreasingAcrossTicksIndicesAndTheWrap) {
  FreshnessReceiver r;
  std::uint32_t fv = 0;
  r.accept(freshness_value(kFreshnessTickMask, 2));  // the last tick before the wrap
  EXPECT_EQ(r.check(freshness_value(kFreshnessTickMask, 2) & 0xFFu, kFreshnessTickMask, fv),
            Freshness::Stale);
  EXPECT_EQ(r.check(freshness_value(kFreshnessTickMask, 1) & 0xFFu, kFreshnessTickMask, fv),
            Freshness::Stale);
  EXPECT_EQ(r.check(freshness_value(kFreshnessTickMask, 3) & 0xFFu, kFreshnessTickMask, fv),
            Freshness::Fresh);
  EXPECT_EQ(r.check(freshness_value(0, 0) & 0xFFu, 0, fv), Freshness::Fresh) << "after the wrap";
  EXPECT_EQ(fv, freshness_value(0, 0));
}

TEST(FreshnessSender, IndexPerTickAndABoundThatIsReported) {
  FreshnessSender s;
  std::uint32_t fv = 0;
  for (std::uint32_t i = 0; i < kMaxFramesPerTick; ++i) {
    ASSERT_TRUE(s.next(50, fv));
    EXPECT_EQ(fv, freshness_value(50, i));
  }
  std::uint32_t untouched = 0xDEADu;
  EXPECT_FALSE(s.next(50, untouched)) << "a 17th frame in one tick is refused";
  EXPECT_EQ(untouched, 0xDEADu);
  ASSERT_TRUE(s.next(51, fv));
  EXPECT_EQ(fv, freshness_value(51, 0));
}

TEST(SecuredFrame, LayoutAndTagOverTheAuthenticatedBlock) {
  const Cmac mac(kKey);
  const Frame c = classic_frame(0x0C480018u, 7);
  const std::uint32_t fv = freshness_value(0x0123456u, 5);
  const SecuredFrame s = secure(mac, c, fv);
  EXPECT_EQ(s.id, c.id);
  for (std::size_t i = 0; i < kMaxDlc; ++i) EXPECT_EQ(s.data[i], c.data[i]);
  EXPECT_EQ(s.data[kSecuredFreshnessByte], fv & 0xFFu);
  const AesBlock block = authenticated_block(c, fv);
  EXPECT_EQ(block[0], 0x18);  // identifier little-endian
  EXPECT_EQ(block[3], 0x0C);
  EXPECT_EQ(block[12], static_cast<std::uint8_t>(fv >> 24));  // freshness big-endian
  EXPECT_EQ(block[15], static_cast<std::uint8_t>(fv));
  const CmacTag tag = mac.tag(block.data(), block.size());
  for (std::size_t i = 0; i < kSecuredMacBytes; ++i) EXPECT_EQ(s.data[kSecuredMacByte + i], tag[i]);
}

TEST(SecuredFrame, GenuineAcceptedReplayRejected) {
  const Cmac mac(kKey);
  FreshnessReceiver r;
  Frame out;
  const SecuredFrame s = secure(mac, classic_frame(0x0C480002u, 1), freshness_value(200, 0));
  EXPECT_EQ(authenticate(mac, s, 201, r, out), Authenticity::Authentic);
  EXPECT_EQ(out.data, classic_frame(0x0C480002u, 1).data);
  EXPECT_EQ(authenticate(mac, s, 201, r, out), Authenticity::Stale) << "immediate replay";
  // Later replays rebuild to another tick: outside the window, or inside it with a tag they
  // do not carry (8 transmitted bits give 4 of the tick; the MAC covers all 28).
  for (std::uint32_t later = 202; later < 2000; ++later) {
    const Authenticity a = authenticate(mac, s, later, r, out);
    if (later <= 200 + kMaxTickSkew) {
      EXPECT_EQ(a, Authenticity::Stale) << later;
    } else {
      EXPECT_TRUE(a == Authenticity::BadMac || a == Authenticity::OutOfWindow) << later;
    }
  }
}

// Issue 12's pre-emption: an attacker sends the leader's next freshness value just before the
// genuine frame. Without the key its tag fails and the receiver's state does not move, so every
// genuine frame still gets through (today 98 of 98 were dropped as repeats).
TEST(SecuredFrame, CounterPreemptionWithoutTheKeyNeverBlocksTheGenuineFrame) {
  const Cmac leader(kKey);
  AesKey guess = kKey;
  guess[5] ^= 0x40;
  const Cmac attacker(guess);
  std::mt19937 rng(12);
  FreshnessReceiver r;
  Frame out;
  int genuine_accepted = 0;
  int forged_accepted = 0;
  for (std::uint32_t tick = 1000; tick < 1098; ++tick) {
    const Frame genuine = classic_frame(0x04400001u, static_cast<std::uint8_t>(tick));
    Frame fake = genuine;
    fake.data[3] ^= 0x55;  // the target the attacker wants
    SecuredFrame forged = secure(attacker, fake, freshness_value(tick, 0));
    if (tick % 2 == 0) {  // or a random tag instead of one under a wrong key
      for (std::size_t i = 0; i < kSecuredMacBytes; ++i) {
        forged.data[kSecuredMacByte + i] = static_cast<std::uint8_t>(rng());
      }
    }
    forged_accepted += authenticate(leader, forged, tick, r, out) == Authenticity::Authentic;
    genuine_accepted += authenticate(leader, secure(leader, genuine, freshness_value(tick, 0)),
                                     tick + 1, r, out) == Authenticity::Authentic;
  }
  EXPECT_EQ(forged_accepted, 0);
  EXPECT_EQ(genuine_accepted, 98);
}

TEST(SecuredFrame, AnyFlippedBitFails) {
  const Cmac mac(kKey);
  const SecuredFrame s = secure(mac, classic_frame(0x0C480005u, 9), freshness_value(77, 3));
  int accepted = 0;
  for (std::size_t bit = 0; bit < kSecuredDataBytes * 8u; ++bit) {
    SecuredFrame t = s;
    t.data[bit / 8] = static_cast<std::uint8_t>(t.data[bit / 8] ^ (1u << (bit % 8)));
    FreshnessReceiver r;
    Frame out;
    accepted += authenticate(mac, t, 77, r, out) == Authenticity::Authentic;
  }
  for (std::uint32_t bit = 0; bit < 29; ++bit) {
    SecuredFrame t = s;
    t.id ^= 1u << bit;  // the identifier is authenticated: another sender or type fails
    FreshnessReceiver r;
    Frame out;
    accepted += authenticate(mac, t, 77, r, out) == Authenticity::Authentic;
  }
  EXPECT_EQ(accepted, 0);
}

// docs/PROTOCOL.md: 1664 pairs of valid identifiers share the CRC-8 for every payload, so a
// frame moved from one to the other passes the CRC. Each such pair is found here again (the
// CRC is affine: equal for two payloads means equal for all), and for every one a genuine
// secured frame moved to the twin identifier fails the MAC.
TEST(SecuredFrame, CrcTwinIdentifiersFailTheMac) {
  const Cmac mac(kKey);
  std::vector<std::uint32_t> ids;
  for (const MessageSpec& m : kMessages) {
    for (unsigned node = 0; node <= kMaxNodeId; ++node)
      ids.push_back(m.id_for(static_cast<NodeId>(node)));
  }
  std::array<std::uint8_t, kMaxDlc> zero{}, other{};
  for (std::size_t i = 0; i < kMaxDlc; ++i) other[i] = static_cast<std::uint8_t>(0x5Au + 17u * i);
  std::size_t pairs = 0, passed_crc = 0, accepted = 0;
  for (std::size_t a = 0; a < ids.size(); ++a) {
    for (std::size_t b = a + 1; b < ids.size(); ++b) {
      if (frame_crc(ids[a], zero) != frame_crc(ids[b], zero) ||
          frame_crc(ids[a], other) != frame_crc(ids[b], other)) {
        continue;
      }
      ++pairs;
      Frame f = classic_frame(ids[a], static_cast<std::uint8_t>(a));
      f.data[0] = frame_crc(ids[a], f.data);
      SecuredFrame s = secure(mac, f, freshness_value(500, 0));
      s.id = ids[b];
      passed_crc += frame_crc(ids[b], f.data) == f.data[0] ? 1u : 0u;
      FreshnessReceiver r;
      Frame out;
      accepted += authenticate(mac, s, 500, r, out) == Authenticity::Authentic ? 1u : 0u;
    }
  }
  EXPECT_EQ(pairs, 1664u);
  EXPECT_EQ(passed_crc, pairs) << "the CRC cannot tell the twins apart";
  EXPECT_EQ(accepted, 0u) << "the MAC can";
}

}  // namespace
}  // namespace swarm::can
