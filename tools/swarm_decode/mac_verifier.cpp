#include "mac_verifier.hpp"

#include "can_protocol/secured_frame.hpp"

namespace swarm::tools {

void MacVerifier::on_sync(std::uint32_t tick) {
  synced_ = true;
  sync_tick_ = tick;
}

bool MacVerifier::own_tick(const CandumpRecord& rec, std::uint32_t& tick) const {
  if (synced_) {
    tick = sync_tick_;
    return true;
  }
  if (!rec.has_timestamp) return false;
  if (rec.t_us <= origin_us_) {
    tick = 0;
    return true;
  }
  tick = static_cast<std::uint32_t>((rec.t_us - origin_us_ + step_us_ / 2) / step_us_);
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
