#include "can_protocol/secured_frame.hpp"

#include <cstddef>

namespace swarm::can {
namespace {

// The authenticated block as the cipher's column words (aes128.hpp: AesWords): word 0 the
// identifier (its little-endian bytes), words 1 and 2 the data bytes, word 3 the freshness
// value's big-endian bytes read little-endian. The bytes are authenticated_block()'s; built
// as words because a keyed agent does this for every frame it sends or receives.
[[gnu::always_inline]] inline AesWords authenticated_words(std::uint32_t id,
                                                           const std::uint8_t* data,
                                                           std::uint32_t full_freshness) {
  const std::uint32_t f = full_freshness;
  return AesWords{id & kExtendedIdMask, le_word(&data[0]), le_word(&data[4]),
                  (f >> 24u) | ((f >> 8u) & 0xFF00u) | ((f << 8u) & 0xFF0000u) | (f << 24u)};
}

// The truncated tag as it is sent: the first tag bytes, in the low bytes of the tag's word 0.
static_assert(kSecuredMacBytes <= 4, "the truncated tag lies within the tag's first word");
inline constexpr std::uint32_t kTagMask =
    kSecuredMacBytes == 4 ? 0xFFFFFFFFu : (1u << (8u * kSecuredMacBytes)) - 1u;

}  // namespace

AesBlock authenticated_block(const Frame& classic, std::uint32_t full_freshness) {
  return aes_block_of(authenticated_words(classic.id, classic.data.data(), full_freshness));
}

SecuredFrame secure(const Cmac& mac, const Frame& classic, std::uint32_t full_freshness) {
  SecuredFrame out;
  out.id = classic.id & kExtendedIdMask;
  for (std::size_t i = 0; i < kMaxDlc; ++i) out.data[i] = classic.data[i];
  out.data[kSecuredFreshnessByte] =
      static_cast<std::uint8_t>(full_freshness & kTruncatedFreshnessMask);
  const std::uint32_t tag =
      mac.tag_words(authenticated_words(classic.id, classic.data.data(), full_freshness))[0];
  for (std::size_t i = 0; i < kSecuredMacBytes; ++i) {
    out.data[kSecuredMacByte + i] = static_cast<std::uint8_t>(tag >> (8u * i));
  }
  return out;
}

Authenticity authenticate(const Cmac& mac, const SecuredFrame& frame, std::uint32_t own_tick,
                          FreshnessReceiver& fresh, Frame& classic) {
  std::uint32_t fv = 0;
  const Freshness f = fresh.check(frame.data[kSecuredFreshnessByte], own_tick, fv);
  if (f == Freshness::OutOfWindow) return Authenticity::OutOfWindow;
  if (f == Freshness::Stale) return Authenticity::Stale;
  const std::uint32_t tag = mac.tag_words(authenticated_words(frame.id, frame.data.data(), fv))[0];
  std::uint32_t received = 0;
  for (std::size_t i = 0; i < kSecuredMacBytes; ++i) {
    received |= static_cast<std::uint32_t>(frame.data[kSecuredMacByte + i]) << (8u * i);
  }
  // Every tag byte compared, whatever the first difference (as Cmac::verify).
  if (((tag ^ received) & kTagMask) != 0) return Authenticity::BadMac;
  fresh.accept(fv);
  classic.id = frame.id & kExtendedIdMask;
  classic.dlc = kMaxDlc;
  classic.extended = true;
  copy_classic_bytes(frame.data.data(), classic.data);
  return Authenticity::Authentic;
}

}  // namespace swarm::can
