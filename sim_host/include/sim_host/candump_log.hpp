#pragma once
// Writes the frames the simulated bus delivered as a candump log (`candump -L` format), so
// that can-utils, python-can and tools/swarm_decode read a simulation like a real capture:
//
//   (0000000001.234567) vcan0 0C400005#0102030405060708
//
// The timestamp is the simulated end of the frame, t_end_ns, truncated to whole microseconds:
// 10-digit zero-padded seconds, 6-digit microseconds. Identifiers are 8 uppercase hex digits
// when extended, 3 when standard; data bytes are uppercase hex, DLC 0 gives "ID#", a DLC of
// 9..15 prints 8 bytes and "_X". A CAN FD frame (the secured frames of a scenario with a
// swarm key) prints in candump's FD form, "0C400005##1" then its 12 data bytes: flags 1 is
// BRS, as the bus model times it (data phase at can::kDataBitrateBps). The line is
// tools/candump_format.hpp's format_candump_line(), the one formatter of the project, whose parser
// its readers use.
#include <cstdint>
#include <fstream>
#include <memory>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "can_protocol/frame.hpp"
#include "sim_host/can_bus.hpp"

namespace swarm::sim {

class CandumpLogWriter {
 public:
  // Creates (truncates) the file, written through a 64 KiB buffer. Throws std::runtime_error
  // when it cannot be opened, std::invalid_argument for an interface name a candump log cannot
  // hold (tools::iface_problem: empty, blanks, control characters, '#', not UTF-8).
  CandumpLogWriter(const std::string& path, std::string iface);
  // Writes to a stream the caller keeps alive.
  CandumpLogWriter(std::ostream& out, std::string iface);

  // Appends one line; throws std::runtime_error when the stream has failed.
  void write(const can::WireFrame& frame, std::uint64_t t_ns);
  void write(const DeliveredFrame& d) { write(d.frame, d.t_end_ns); }
  void write(std::span<const DeliveredFrame> frames);
  // Pushes buffered lines to the file (or the caller's stream); throws when that fails.
  void flush();

  std::uint64_t lines_written() const { return lines_; }
  const std::string& interface_name() const { return iface_; }

 private:
  void check() const;

  std::vector<char> buffer_;
  std::unique_ptr<std::ofstream> file_;
  std::ostream* out_ = nullptr;
  std::string iface_;
  std::string line_;  // reused for every line
  std::uint64_t lines_ = 0;
};

}  // namespace swarm::sim
