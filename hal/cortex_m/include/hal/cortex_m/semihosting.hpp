#pragma once
// ARM semihosting (the debugger, here QEMU, services `bkpt 0xAB` with r0 = operation and
// r1 = parameter block): host files, the console, the command line and the exit status.
// Only what the processor-in-the-loop image needs; no newlib (its rdimon stdio brings malloc).
//
//   qemu-system-arm ... -semihosting-config enable=on,target=native -kernel IMAGE -append ARGS
//
// QEMU answers SYS_GET_CMDLINE with "IMAGE ARGS".
#include <cstddef>
#include <cstdint>

namespace swarm::hal::cortex_m::semihosting {

enum class OpenMode : std::uint32_t { ReadBinary = 1, WriteBinary = 5 };

// A host file handle, or -1.
int open(const char* path, OpenMode mode);
// Bytes read into dst (fewer than n at the end of the file), 0 on error or at the end.
std::size_t read(int handle, std::uint8_t* dst, std::size_t n);
// True when all n bytes were written.
bool write(int handle, const std::uint8_t* src, std::size_t n);
void close(int handle);

// A NUL-terminated text on the host's console (QEMU: its standard error or output).
void write_console(const char* text);
// The command line into buf (NUL-terminated); its length, or 0 when there is none.
std::size_t command_line(char* buf, std::size_t capacity);

// Ends the emulation with this exit status (SYS_EXIT_EXTENDED; plain SYS_EXIT, which can only
// say success or failure, when the host does not know the extended call).
[[noreturn]] void exit(std::uint32_t status);

}  // namespace swarm::hal::cortex_m::semihosting
