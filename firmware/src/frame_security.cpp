#include "firmware/frame_security.hpp"

#include "can_protocol/signal_codec.hpp"

namespace swarm::fw {

const char* to_string(SealResult r) {
  switch (r) {
    case SealResult::Secured:
      return "secured";
    case SealResult::Unsecured:
      return "unsecured";
    case SealResult::UnknownMessage:
      return "unknown_message";
    case SealResult::WrongLength:
      return "wrong_length";
    case SealResult::NotOwnId:
      return "not_own_id";
    case SealResult::Exhausted:
      return "freshness_exhausted";
  }
  return "?";
}

const char* to_string(OpenResult r) {
  switch (r) {
    case OpenResult::Authentic:
      return "authentic";
    case OpenResult::Unsecured:
      return "unsecured";
    case OpenResult::UnknownMessage:
      return "unknown_message";
    case OpenResult::WrongFormat:
      return "wrong_format";
    case OpenResult::WrongLength:
      return "wrong_length";
    case OpenResult::UnknownSender:
      return "unknown_sender";
    case OpenResult::OwnEcho:
      return "own_echo";
    case OpenResult::IdConflict:
      return "id_conflict";
    case OpenResult::OutOfWindow:
      return "out_of_window";
    case OpenResult::Stale:
      return "stale";
    case OpenResult::BadMac:
      return "bad_mac";
  }
  return "?";
}

namespace {

can::Frame classic_of(const can::WireFrame& in) {
  can::Frame c;
  c.id = in.id & can::kExtendedIdMask;
  c.dlc = can::kMaxDlc;
  c.extended = true;
  can::copy_classic_bytes(in.data.data(), c.data);
  return c;
}

can::SecuredFrame secured_of(const can::WireFrame& in) {
  can::SecuredFrame s;
  s.id = in.id & can::kExtendedIdMask;
  for (std::size_t i = 0; i < can::kSecuredDataBytes; ++i) s.data[i] = in.data[i];
  return s;
}

}  // namespace

FrameSecurity::FrameSecurity(const can::AesKey& key, can::NodeId own_id, std::uint8_t agent_count)
    : mac_(key),
      own_id_(own_id),
      agent_count_(agent_count > kMaxAgents ? static_cast<std::uint8_t>(kMaxAgents) : agent_count) {
}

SealResult FrameSecurity::seal(const can::Frame& classic, std::uint32_t tick, can::WireFrame& out) {
  if (!classic.extended || classic.dlc != can::kMaxDlc) return count(SealResult::WrongLength);
  const can::MessageSpec* spec = can::find_spec_by_id(classic.id);
  if (spec == nullptr || classic.id > can::kExtendedIdMask) {
    return count(SealResult::UnknownMessage);
  }
  if (!spec->secured()) {
    out = can::WireFrame{};
    out.id = classic.id;
    out.len = can::kMaxDlc;
    for (std::size_t i = 0; i < can::kMaxDlc; ++i) out.data[i] = classic.data[i];
    return count(SealResult::Unsecured);
  }
  if (can::sender_of(classic.id) != own_id_) return count(SealResult::NotOwnId);
  const auto k = static_cast<std::size_t>(secured_index(spec->type));
  std::uint32_t fv = 0;
  if (!send_[k].next(tick, fv)) return count(SealResult::Exhausted);
  const can::SecuredFrame s = can::secure(mac_, classic, fv);
  sent_[sent_count_ % kEchoMemory] = s;
  ++sent_count_;
  out = can::WireFrame{};
  out.id = s.id;
  out.fd = true;
  out.len = can::kSecuredDataBytes;
  for (std::size_t i = 0; i < can::kSecuredDataBytes; ++i) out.data[i] = s.data[i];
  return count(SealResult::Secured);
}

OpenResult FrameSecurity::open(const can::WireFrame& in, std::uint32_t tick, can::Frame& classic) {
  if (!in.extended || in.id > can::kExtendedIdMask) return count(OpenResult::UnknownMessage);
  const can::MessageSpec* spec = can::spec_of_id(in.id);
  if (spec == nullptr) return count(OpenResult::UnknownMessage);
  if (!spec->secured()) {
    if (in.fd) return count(OpenResult::WrongFormat);
    if (in.len != can::kMaxDlc) return count(OpenResult::WrongLength);
    classic = classic_of(in);
    return count(OpenResult::Unsecured);
  }
  if (!in.fd) return count(OpenResult::WrongFormat);
  if (in.len != can::kSecuredDataBytes) return count(OpenResult::WrongLength);
  const auto k =
      static_cast<std::size_t>(kSecuredIndices[static_cast<std::size_t>(spec - can::kMessages)]);
  const can::NodeId sender = can::sender_of(in.id);
  if (sender == own_id_) return count(own_id_frame(in, tick));
  if (sender < 1 || sender > agent_count_) return count(OpenResult::UnknownSender);
  can::Frame c;
  switch (can::authenticate(mac_, secured_of(in), tick, receive_[sender - 1u][k], c)) {
    case can::Authenticity::Authentic:
      classic = c;
      return count(OpenResult::Authentic);
    case can::Authenticity::Stale:
      return count(OpenResult::Stale);
    case can::Authenticity::OutOfWindow:
      return count(OpenResult::OutOfWindow);
    case can::Authenticity::BadMac:
      return count(OpenResult::BadMac);
  }
  return count(OpenResult::BadMac);
}

// A frame with our ID: our own echo, or someone else (another node configured with our ID, a
// replay of our frame, a forgery). Nothing of it is used.
OpenResult FrameSecurity::own_id_frame(const can::WireFrame& in, std::uint32_t tick) {
  const can::SecuredFrame s = secured_of(in);
  const std::size_t remembered = sent_count_ < kEchoMemory ? sent_count_ : kEchoMemory;
  for (std::size_t i = 0; i < remembered; ++i) {
    if (sent_[i] == s) return OpenResult::OwnEcho;
  }
  // Whether the tag verifies, for the counters only: a scratch receiver, so the check changes
  // no state.
  can::FreshnessReceiver scratch;
  can::Frame unused;
  if (can::authenticate(mac_, s, tick, scratch, unused) == can::Authenticity::Authentic) {
    ++report_.counters.id_conflict_keyed;
  } else {
    ++report_.counters.id_conflict_forged;
  }
  report_.id_conflict = true;
  report_.last_id_conflict_tick = tick;
  return OpenResult::IdConflict;
}

}  // namespace swarm::fw
