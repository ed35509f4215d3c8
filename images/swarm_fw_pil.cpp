// swarm_fw_pil: the processor-in-the-loop image. It runs the real AgentController (the same
// firmware library a flight image links) on its Cortex-M, fed tick by tick with the HAL inputs
// the host simulator recorded for one agent, and writes what the controller did plus the
// SysTick counts of every step to a result file on the host (docs/MCU.md, trace_format.hpp).
//
//   qemu-system-arm -M mps2-an386 -nographic -icount shift=0
//       -semihosting-config enable=on,target=native -kernel swarm_fw_pil.elf
//       -append "TRACE RESULT"
//
// The swarm key comes from the image's key slot (key_slot.hpp, docs/MCU.md "Key slot"): a
// provisioned image seals and opens frames as a keyed agent (the trace must be of a keyed
// run); an unprovisioned slot (all zeros) is refused as a key and the image flies classic
// frames, which a keyed trace then shows as differing ticks (exit 1). The console line says
// which.
//
// File names must not contain spaces. Exit status: 0 outputs identical to the trace's,
// 1 replayed but some tick differs (swarm_pil_check compare says where), 2 usage or a file
// that cannot be opened, 3 bad trace, 4 trace beyond this build's capacities, 5 result not
// written, 70 hard fault.
#include <cstddef>
#include <cstdint>

#include "hal/cortex_m/console_line.hpp"
#include "hal/cortex_m/semihosting.hpp"
#include "hal/cortex_m/startup.hpp"
#include "hal/cortex_m/static_slot.hpp"
#include "hal/cortex_m/systick_clock.hpp"
#include "key_slot.hpp"
#include "pil/pil_runner.hpp"

#ifndef SWARM_MCU_CORE_HZ
#error "SWARM_MCU_CORE_HZ (the processor clock of the board) must be defined by the build"
#endif

namespace swarm::pil_image {

namespace sh = hal::cortex_m::semihosting;
using swarm::pil::RunStatus;

// The period of the meter's SysTick: long, so that its interrupt rarely falls into a step.
inline constexpr std::uint32_t kMeterPeriodUs = 100000;

class HostFile final : public swarm::pil::ByteSource, public swarm::pil::ByteSink {
 public:
  explicit HostFile(int handle) : handle_(handle) {}
  std::size_t read_some(std::uint8_t* dst, std::size_t max) override {
    return sh::read(handle_, dst, max);
  }
  bool write(const std::uint8_t* src, std::size_t n) override { return sh::write(handle_, src, n); }

 private:
  int handle_;
};

class ImagePlatform final : public swarm::pil::Platform {
 public:
  explicit ImagePlatform(hal::cortex_m::SysTickClock& clock) : clock_(clock) {}
  void begin_step() override { start_ = clock_.counts(); }
  std::uint32_t end_step() override { return static_cast<std::uint32_t>(clock_.counts() - start_); }
  std::uint32_t meter_hz() const override { return clock_.core_hz(); }
  std::uint32_t stack_used_bytes() const override { return hal::cortex_m::stack_used_bytes(); }

 private:
  hal::cortex_m::SysTickClock& clock_;
  std::uint64_t start_ = 0;
};

using Line = hal::cortex_m::ConsoleLine;

// Splits the command line in place into words; returns how many (at most max).
std::size_t split(char* s, const char** words, std::size_t max) {
  std::size_t n = 0;
  while (*s != '\0' && n < max) {
    while (*s == ' ') *s++ = '\0';
    if (*s == '\0') break;
    words[n++] = s;
    while (*s != '\0' && *s != ' ') ++s;
  }
  return n;
}

[[noreturn]] void fail(const char* what, const char* detail, std::uint32_t status) {
  Line line;
  line << "swarm_fw_pil: " << what << detail << "\n";
  line.print();
  sh::exit(status);
}

template <typename T>
using Slot = hal::cortex_m::StaticSlot<T>;

// The image's one runner and one controller.
using Runner = Slot<swarm::pil::PilRunner>;
using Storage = swarm::pil::ControllerStorage;
constinit Runner runner_slot{};          // freestanding-allow(mutable-global): image state
constinit Storage controller_storage{};  // freestanding-allow(mutable-global): image state

}  // namespace swarm::pil_image

extern "C" void HardFault_Handler() {
  swarm::hal::cortex_m::semihosting::write_console("swarm_fw_pil: HardFault\n");
  swarm::hal::cortex_m::semihosting::exit(70);
}

extern "C" int swarm_image_main() {
  using namespace swarm::pil_image;
  char cmdline[512];
  const char* words[4] = {};
  if (sh::command_line(cmdline, sizeof cmdline) == 0 || split(cmdline, words, 4) != 3) {
    fail("usage: -append \"TRACE RESULT\"", "", 2);
  }
  const int in = sh::open(words[1], sh::OpenMode::ReadBinary);
  if (in < 0) fail("cannot open the trace ", words[1], 2);
  const int out = sh::open(words[2], sh::OpenMode::WriteBinary);
  if (out < 0) fail("cannot create the result ", words[2], 2);

  swarm::hal::cortex_m::SysTickClock meter(SWARM_MCU_CORE_HZ, kMeterPeriodUs);
  if (!meter.start()) fail("SysTick cannot run the meter period", "", 2);
  ImagePlatform platform(meter);
  HostFile trace(in);
  HostFile result(out);
  swarm::pil::PilRunner& runner = runner_slot.make();
  swarm::can::AesKey key{};
  const bool keyed = swarm::image::swarm_key_from_slot(key);
  const RunStatus status =
      runner.run(trace, result, platform, controller_storage, keyed ? &key : nullptr);
  key.fill(0);  // the runner keeps only the schedule
  meter.stop();
  sh::close(in);
  sh::close(out);

  const swarm::pil::ResultTrailer& t = runner.trailer();
  Line line;
  line << "swarm_fw_pil: agent " << static_cast<std::uint32_t>(runner.config().id) << ", "
       << t.ticks << " ticks, max step " << t.max_step_counts << " SysTick counts, stack "
       << t.stack_used_bytes << " of " << swarm::hal::cortex_m::stack_size_bytes() << " bytes, "
       << t.mismatched_ticks << " ticks differ from the trace, "
       << (keyed ? "frames secured (key slot provisioned)" : "classic frames (key slot empty)");
  if (t.mismatched_ticks > 0) line << " (first: tick " << t.first_mismatch_tick << ")";
  line << ", status " << static_cast<std::uint32_t>(status) << "\n";
  line.print();
  switch (status) {
    case RunStatus::Ok:
      sh::exit(t.mismatched_ticks == 0 ? 0u : 1u);
    case RunStatus::BadTrace:
      sh::exit(3);
    case RunStatus::UnsupportedTrace:
      sh::exit(4);
    case RunStatus::WriteFailed:
      sh::exit(5);
  }
  sh::exit(5);
}
