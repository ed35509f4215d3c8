// swarm_frame_meter: the Cortex-M cost of a keyed frame, piece by piece (issue 12, docs/MCU.md
// "Keyed frames"). It reads the SysTick meter around many repetitions of each piece a keyed
// agent runs per frame:
//
//   encrypt    one AES-128 block (Aes128::encrypt)
//   tag_block  the CMAC of one block (Cmac::tag_block: K1 and one encryption)
//   seal       FrameSecurity::seal of an AgentPose frame (freshness, tag, the CAN FD frame)
//   open       FrameSecurity::open of that frame at the receiver (freshness, tag, checks)
//   open_bad   FrameSecurity::open of the frame with a wrong tag (counted, state unchanged)
//
// and prints per piece the repetitions and the SysTick counts they took. Under
// `qemu-system-arm -icount shift=0` a count is 40 instructions on the mps2 boards
// (tests/mcu/frame_meter.py turns the counts into instructions per piece and checks bounds).
//
//   qemu-system-arm -M mps2-an386 -icount shift=0 -semihosting-config enable=on,target=native
//       -kernel swarm_frame_meter.elf
//
// Exit status 0; 3 when a sealed frame does not open (the meter would measure a rejection);
// 70 on a hard fault.
#include <cstddef>
#include <cstdint>

#include "can_protocol/aes128.hpp"
#include "can_protocol/cmac.hpp"
#include "can_protocol/frame.hpp"
#include "can_protocol/message_set.hpp"
#include "firmware/capacities.hpp"
#include "firmware/frame_security.hpp"
#include "hal/cortex_m/console_line.hpp"
#include "hal/cortex_m/semihosting.hpp"
#include "hal/cortex_m/static_slot.hpp"
#include "hal/cortex_m/systick_clock.hpp"

#ifndef SWARM_MCU_CORE_HZ
#error "SWARM_MCU_CORE_HZ (the processor clock of the board) must be defined by the build"
#endif

namespace swarm::frame_meter {

namespace sh = hal::cortex_m::semihosting;
using Line = hal::cortex_m::ConsoleLine;

inline constexpr std::uint32_t kMeterPeriodUs = 100000;  // SysTick rarely interrupts a piece
inline constexpr std::uint32_t kRepeats = 1000;
// The key of FIPS-197 C.1 (any fixed key: the cost does not depend on its value).
inline constexpr can::AesKey kKey = {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07,
                                     0x08, 0x09, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f};
inline constexpr can::NodeId kSender = 2;
inline constexpr can::NodeId kReceiver = 1;

// What is metered, built once in a static slot (no heap, no file-scope constructor).
struct Pieces {
  can::Aes128 aes{kKey};
  can::Cmac mac{kKey};
  fw::FrameSecurity tx{kKey, kSender, static_cast<std::uint8_t>(fw::kMaxAgents)};
  fw::FrameSecurity rx{kKey, kReceiver, static_cast<std::uint8_t>(fw::kMaxAgents)};
};
template <typename T>
using Slot = hal::cortex_m::StaticSlot<T>;
constinit Slot<Pieces> pieces_slot{};  // freestanding-allow(mutable-global): image state

void report(const char* piece, std::uint32_t n, std::uint64_t counts) {
  Line line;
  line << "frame_meter: piece=" << piece << " n=" << n
       << " counts=" << static_cast<std::uint32_t>(counts) << "\n";
  line.print();
}

can::Frame pose_frame(std::uint32_t i) {
  can::Frame f;
  f.id = can::find_spec(can::MessageType::AgentPose)->id_for(kSender);
  f.dlc = can::kMaxDlc;
  f.extended = true;
  for (std::size_t b = 0; b < can::kMaxDlc; ++b) {
    f.data[b] = static_cast<std::uint8_t>(i * 31u + b * 7u);
  }
  return f;
}

int run(hal::cortex_m::SysTickClock& clock) {
  Pieces& p = pieces_slot.make();
  const can::Aes128& aes = p.aes;
  const can::Cmac& mac = p.mac;
  fw::FrameSecurity& tx = p.tx;
  fw::FrameSecurity& rx = p.rx;

  // Chained so that no repetition can be folded away.
  can::AesBlock block{};
  std::uint64_t t0 = clock.counts();
  for (std::uint32_t i = 0; i < kRepeats; ++i) block = aes.encrypt(block);
  report("encrypt", kRepeats, clock.counts() - t0);

  t0 = clock.counts();
  for (std::uint32_t i = 0; i < kRepeats; ++i) block = mac.tag_block(block);
  report("tag_block", kRepeats, clock.counts() - t0);

  std::uint64_t seal_counts = 0;
  std::uint64_t open_counts = 0;
  std::uint64_t bad_counts = 0;
  std::uint32_t authentic = 0;
  for (std::uint32_t tick = 1; tick <= kRepeats; ++tick) {
    const can::Frame classic = pose_frame(tick);
    can::WireFrame sealed;
    std::uint64_t a = clock.counts();
    const fw::SealResult s = tx.seal(classic, tick, sealed);
    seal_counts += clock.counts() - a;
    if (s != fw::SealResult::Secured) return 3;

    can::WireFrame forged = sealed;
    forged.data[can::kSecuredMacByte] =
        static_cast<std::uint8_t>(forged.data[can::kSecuredMacByte] ^ 1u);
    can::Frame out;
    a = clock.counts();
    const fw::OpenResult bad = rx.open(forged, tick, out);
    bad_counts += clock.counts() - a;
    if (bad != fw::OpenResult::BadMac) return 3;

    a = clock.counts();
    const fw::OpenResult r = rx.open(sealed, tick, out);
    open_counts += clock.counts() - a;
    if (r != fw::OpenResult::Authentic || !(out == classic)) return 3;
    ++authentic;
  }
  report("seal", kRepeats, seal_counts);
  report("open", authentic, open_counts);
  report("open_bad", kRepeats, bad_counts);
  // Keeps the chained blocks alive.
  Line tail;
  tail << "frame_meter: check=" << static_cast<std::uint32_t>(block[0]) << "\n";
  tail.print();
  return 0;
}

}  // namespace swarm::frame_meter

extern "C" void HardFault_Handler() {
  swarm::hal::cortex_m::semihosting::write_console("swarm_frame_meter: HardFault\n");
  swarm::hal::cortex_m::semihosting::exit(70);
}

extern "C" int swarm_image_main() {
  using namespace swarm::frame_meter;
  swarm::hal::cortex_m::SysTickClock clock(SWARM_MCU_CORE_HZ, kMeterPeriodUs);
  if (!clock.start()) {
    sh::write_console("swarm_frame_meter: SysTick cannot run the meter period\n");
    sh::exit(2);
  }
  std::uint64_t empty = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::uint64_t t0 = clock.counts();
    empty += clock.counts() - t0;
  }
  Line head;
  head << "frame_meter: core_hz=" << static_cast<std::uint32_t>(SWARM_MCU_CORE_HZ)
       << " empty_counts_per_1000=" << static_cast<std::uint32_t>(empty) << "\n";
  head.print();
  const int status = run(clock);
  clock.stop();
  if (status != 0)
    sh::write_console("swarm_frame_meter: a sealed frame did not open as expected\n");
  sh::exit(static_cast<std::uint32_t>(status));
}
