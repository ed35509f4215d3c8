#include "hal/cortex_m/semihosting.hpp"

namespace swarm::hal::cortex_m::semihosting {
namespace {

// Operation numbers (Arm "Semihosting for AArch32 and AArch64", version 2).
constexpr std::uint32_t kSysOpen = 0x01;
constexpr std::uint32_t kSysClose = 0x02;
constexpr std::uint32_t kSysWrite0 = 0x04;
constexpr std::uint32_t kSysWrite = 0x05;
constexpr std::uint32_t kSysRead = 0x06;
constexpr std::uint32_t kSysGetCmdline = 0x15;
constexpr std::uint32_t kSysExit = 0x18;
constexpr std::uint32_t kSysExitExtended = 0x20;
constexpr std::uint32_t kApplicationExit = 0x20026;  // ADP_Stopped_ApplicationExit
constexpr std::uint32_t kRunTimeErrorUnknown = 0x20023;

// The host reads and writes the parameter block and the buffers it points to: "memory".
std::uint32_t call(std::uint32_t operation, const void* parameters) {
  std::uint32_t result = 0;
  asm volatile(
      "mov r0, %1\n\t"
      "mov r1, %2\n\t"
      "bkpt 0xAB\n\t"
      "mov %0, r0"
      : "=r"(result)
      : "r"(operation), "r"(parameters)
      : "r0", "r1", "memory");
  return result;
}

std::uint32_t word(const void* p) {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(p));
}

}  // namespace

int open(const char* path, OpenMode mode) {
  std::uint32_t length = 0;
  while (path[length] != '\0') ++length;
  const std::uint32_t block[3] = {word(path), static_cast<std::uint32_t>(mode), length};
  return static_cast<int>(call(kSysOpen, block));
}

std::size_t read(int handle, std::uint8_t* dst, std::size_t n) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), word(dst),
                                  static_cast<std::uint32_t>(n)};
  const std::uint32_t not_read = call(kSysRead, block);  // bytes NOT read
  return not_read > n ? 0 : n - not_read;
}

bool write(int handle, const std::uint8_t* src, std::size_t n) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), word(src),
                                  static_cast<std::uint32_t>(n)};
  return call(kSysWrite, block) == 0;  // bytes NOT written
}

void close(int handle) {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  (void)call(kSysClose, block);
}

void write_console(const char* text) {
  (void)call(kSysWrite0, text);
}

std::size_t command_line(char* buf, std::size_t capacity) {
  if (capacity == 0) return 0;
  std::uint32_t block[2] = {word(buf), static_cast<std::uint32_t>(capacity)};
  if (call(kSysGetCmdline, block) != 0) {
    buf[0] = '\0';
    return 0;
  }
  const std::size_t n = block[1] < capacity ? block[1] : capacity - 1;
  buf[n] = '\0';
  return n;
}

void exit(std::uint32_t status) {
  const std::uint32_t block[2] = {kApplicationExit, status};
  (void)call(kSysExitExtended, block);
  // Not understood by this host: the 32-bit SYS_EXIT takes the reason itself, not a block.
  (void)call(kSysExit, reinterpret_cast<const void*>(static_cast<std::uintptr_t>(
                           status == 0 ? kApplicationExit : kRunTimeErrorUnknown)));
  for (;;) asm volatile("bkpt 0" ::: "memory");
}

}  // namespace swarm::hal::cortex_m::semihosting
