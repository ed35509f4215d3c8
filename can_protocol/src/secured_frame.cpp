#include "can_protocol/secured_frame.hpp"

#include <cstddef>

namespace swarm::can {

AesBlock authenticated_block(const Frame& classic, std::uint32_t full_freshness) {
  AesBlock b{};
  const std::uint32_t id = classic.id & kExtendedIdMask;
  for (std::size_t i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(id >> (8u * i));
  for (std::size_t i = 0; i < kMaxDlc; ++i) b[4 + i] = classic.data[i];
  for (std::size_t i = 0; i < 4; ++i) {
    b[12 + i] = static_cast<std::uint8_t>(full_freshness >> (8u * (3u - i)));
  }
  return b;
}

SecuredFrame secure(const Cmac& mac, const Frame& classic, std::uint32_t full_freshness) {
  SecuredFrame out;
  out.id = classic.id & kExtendedIdMask;
  for (std::size_t i = 0; i < kMaxDlc; ++i) out.data[i] = classic.data[i];
  out.data[kSecuredFreshnessByte] =
      static_cast<std::uint8_t>(full_freshness & kTruncatedFreshnessMask);
  const AesBlock block = authenticated_block(classic, full_freshness);
  const CmacTag tag = mac.tag_block(block);
  for (std::size_t i = 0; i < kSecuredMacBytes; ++i) out.data[kSecuredMacByte + i] = tag[i];
  return out;
}

Authenticity authenticate(const Cmac& mac, const SecuredFrame& frame, std::uint32_t own_tick,
                          FreshnessReceiver& fresh, Frame& classic) {
  std::uint32_t fv = 0;
  const Freshness f = fresh.check(frame.data[kSecuredFreshnessByte], own_tick, fv);
  if (f == Freshness::OutOfWindow) return Authenticity::OutOfWindow;
  if (f == Freshness::Stale) return Authenticity::Stale;
  Frame c;
  c.id = frame.id & kExtendedIdMask;
  c.dlc = kMaxDlc;
  c.extended = true;
  for (std::size_t i = 0; i < kMaxDlc; ++i) c.data[i] = frame.data[i];
  const AesBlock block = authenticated_block(c, fv);
  if (!mac.verify(block.data(), block.size(), &frame.data[kSecuredMacByte], kSecuredMacBytes)) {
    return Authenticity::BadMac;
  }
  fresh.accept(fv);
  classic = c;
  return Authenticity::Authentic;
}

}  // namespace swarm::can
