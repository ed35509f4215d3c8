#include "mac_verifier.hpp"

#include "can_protocol/secured_frame.hpp"

namespace swarm::tools {

void MacVerifier::on_sync(const CandumpRecord& rec, std::uint32_t tick) {
  if (!rec.has_timestamp) return;
  synced_ = true;
  sync_tick_ = tick;
  sync_t_us_ = rec.t_us;
}

bool MacVerifier::own_tick(const CandumpRecord& rec, std::uint32_t& tick) const {
  if (!rec.has_timestamp) return false;
  const auto steps = [this](std::uint64_t from, std::uint64_t to) -> std::int64_t {
    const std::uint64_t d = to >= from ? to - from : from - to;
    const auto n = static_cast<std::int64_t>((d + step_us_ / 2) / step_us_);
    return to >= from ? n : -n;
  };
  if (synced_) {
    tick = static_cast<std::uint32_t>(static_cast<std::int64_t>(sync_tick_) +
                                      steps(sync_t_us_, rec.t_us));
  } else {
    const std::int64_t n = steps(origin_us_, rec.t_us);
    tick = n < 0 ? 0u : static_cast<std::uint32_t>(n);
  }
  return true;
}

std::string MacVerifier::check(const CandumpRecord& rec) {
  std::uint32_t tick = 0;
  if (!own_tick(rec, tick)) return "no_time";
  swarm::can::SecuredFrame f;
  f.id = rec.id & swarm::can::kExtendedIdMask;
  for (std::size_t i = 0; i < swarm::can::kSecuredDataBytes; ++i) f.data[i] = rec.data[i];
  swarm::can::Frame block;
  return swarm::can::to_string(swarm::can::authenticate(mac_, f, tick, fresh_[f.id], block));
}

}  // namespace swarm::tools
