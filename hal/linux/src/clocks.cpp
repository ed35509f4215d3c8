#include "hal/linux/clocks.hpp"

#include <time.h>

namespace swarm::hal::socketcan {
namespace {

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace

LinuxMonotonicClock::LinuxMonotonicClock(std::uint32_t tick_period_us)
    : start_ns_(monotonic_ns()), period_us_(tick_period_us == 0 ? 1 : tick_period_us) {}

Tick LinuxMonotonicClock::now() const {
  return static_cast<Tick>(elapsed_us() / period_us_);
}

std::uint64_t LinuxMonotonicClock::elapsed_us() const {
  return (monotonic_ns() - start_ns_) / 1000u;
}

const char* to_string(SyncVerdict v) {
  switch (v) {
    case SyncVerdict::Accepted:
      return "accepted";
    case SyncVerdict::NotSync:
      return "not_sync";
    case SyncVerdict::Malformed:
      return "malformed";
    case SyncVerdict::WrongSender:
      return "wrong_sender";
    case SyncVerdict::WrongStep:
      return "wrong_step";
    case SyncVerdict::Repeated:
      return "repeated";
    case SyncVerdict::Unexpected:
      return "unexpected_tick";
  }
  return "?";
}

SyncVerdict SyncClock::on_frame(const can::Frame& frame) {
  const SyncVerdict v = [&] {
    can::Message m;
    if (can::decode(frame, m) != can::Status::Ok) return SyncVerdict::Malformed;
    if (m.type != can::MessageType::Sync) return SyncVerdict::NotSync;
    if (m.sender != can::kMasterNodeId) return SyncVerdict::WrongSender;
    if (m.sync.step_ms != step_ms_) return SyncVerdict::WrongStep;
    if (started_ && m.sync.tick != tick_ + 1u) {
      // The same tick again with the same counter is a repeat; anything else is out of step.
      return m.sync.tick == tick_ ? SyncVerdict::Repeated : SyncVerdict::Unexpected;
    }
    std::uint8_t lost = 0;
    if (sequence_.check(m.counter, lost) == can::Sequence::Repeated) return SyncVerdict::Repeated;
    tick_ = m.sync.tick;
    started_ = true;
    return SyncVerdict::Accepted;
  }();
  ++counts_[static_cast<std::uint8_t>(v)];
  return v;
}

}  // namespace swarm::hal::socketcan
