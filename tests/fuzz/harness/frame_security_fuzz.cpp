// libFuzzer harness of fw::FrameSecurity::open() and the freshness rebuild (issue 12;
// docs/FUZZING.md): the input is a script of bus events seen by agent 2 of an 8-agent swarm:
// genuine frames sealed by agents 1 and 3 (with the key), frames made of the input's bytes
// (without the key), genuine frames replayed with or without a bit flipped, and clock steps.
// Beyond "no crash, no sanitizer report" it aborts when
//   - a genuine frame, opened in the tick it was sealed in, is not Authentic (whatever came
//     before it: no input may pre-empt a sender or force a resynchronisation);
//   - a frame made without the key, or a replayed or altered genuine one, is Authentic;
//   - an Authentic frame's block differs from the bytes sealed;
//   - the counters do not add up to the frames opened;
//   - FreshnessReceiver::rebuild returns a value whose low 8 bits differ from the input's or
//     whose tick is further than half the 16-tick span from the receiver's.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "can_protocol/message_set.hpp"
#include "firmware/frame_security.hpp"

namespace {

using namespace swarm;

const can::AesKey kKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                          0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  bool empty() const { return n == 0; }
  std::uint8_t byte() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
};

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader in{data, size};
  fw::FrameSecurity me(kKey, 2, 8);
  fw::FrameSecurity one(kKey, 1, 8);
  fw::FrameSecurity three(kKey, 3, 8);
  std::vector<can::WireFrame> genuine;
  std::uint32_t tick = static_cast<std::uint32_t>(in.byte()) << 20 | in.byte();
  std::uint32_t opened = 0;
  while (!in.empty()) {
    const std::uint8_t op = in.byte();
    can::Frame out;
    switch (op % 5) {
      case 0: {  // a genuine frame, sealed and opened in this tick
        const can::MessageSpec& m = can::kMessages[in.byte() % can::kMessageCount];
        const can::NodeId sender = (op & 0x80) ? 3 : 1;
        can::Frame f;
        f.id = m.id_for(sender);
        f.dlc = 8;
        for (auto& b : f.data) b = in.byte();
        can::WireFrame w;
        const fw::SealResult s = (sender == 1 ? one : three).seal(f, tick, w);
        if (s != fw::SealResult::Secured) break;
        const fw::OpenResult r = me.open(w, tick, out);
        ++opened;
        check(r == fw::OpenResult::Authentic);
        check(out.id == f.id && out.data == f.data);
        genuine.push_back(w);
        break;
      }
      case 1: {  // a frame from the input's bytes
        can::WireFrame w;
        for (int i = 0; i < 4; ++i) w.id = w.id << 8 | in.byte();
        const std::uint8_t flags = in.byte();
        w.extended = (flags & 1) != 0;
        w.fd = (flags & 2) != 0;
        w.len = static_cast<std::uint8_t>(in.byte() % (can::kMaxFdBytes + 1));
        for (std::size_t i = 0; i < w.len; ++i) w.data[i] = in.byte();
        const fw::OpenResult r = me.open(w, tick, out);
        ++opened;
        check(r != fw::OpenResult::Authentic);
        break;
      }
      case 2:  // the clock
        tick += in.byte() % 24;
        break;
      case 3: {  // a genuine frame again, maybe altered, maybe at another tick
        if (genuine.empty()) break;
        can::WireFrame w = genuine[in.byte() % genuine.size()];
        const std::uint8_t flip = in.byte();
        if (flip & 1) w.data[(flip >> 1) % 12] ^= static_cast<std::uint8_t>(1u << (flip % 8));
        const std::uint32_t when = tick + in.byte() % 40;
        check(me.open(w, when, out) != fw::OpenResult::Authentic);
        ++opened;
        break;
      }
      case 4: {  // the freshness rebuild alone
        const std::uint8_t truncated = in.byte();
        const std::uint32_t own = tick ^ (static_cast<std::uint32_t>(in.byte()) << 24);
        const std::uint32_t fv = can::FreshnessReceiver::rebuild(truncated, own);
        check((fv & 0xFFu) == truncated);
        const std::int32_t d =
            static_cast<std::int32_t>(((can::freshness_tick(fv) - own) << 4) & 0xFFFFFFF0u) >> 4;
        check(d >= -8 && d < 8);
        break;
      }
    }
  }
  std::uint32_t total = 0;
  for (const std::uint32_t n : me.counters().opened) total += n;
  check(total == opened);
  return 0;
}
