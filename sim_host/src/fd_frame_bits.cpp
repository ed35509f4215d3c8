#include "sim_host/fd_frame_bits.hpp"

#include "can_protocol/bus_timing.hpp"

namespace swarm::sim {

namespace {

void push(std::vector<std::uint8_t>& b, std::uint32_t value, std::uint32_t count) {
  for (std::uint32_t i = count; i-- > 0;) b.push_back(static_cast<std::uint8_t>((value >> i) & 1u));
}

std::uint8_t fd_dlc(std::size_t bytes) {
  constexpr std::uint8_t kLen[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t d = 0; d < 16; ++d) {
    if (kLen[d] >= bytes) return d;
  }
  return 15;
}

}  // namespace

std::uint32_t dynamic_stuff_bits(std::span<const std::uint8_t> bits,
                                 std::vector<std::uint32_t>* at) {
  std::uint32_t stuffed = 0;
  std::uint8_t run_value = 2;
  std::uint32_t run_length = 0;
  for (std::uint32_t i = 0; i < bits.size(); ++i) {
    const std::uint8_t bit = bits[i];
    if (bit == run_value) {
      ++run_length;
    } else {
      run_value = bit;
      run_length = 1;
    }
    if (run_length == 5) {  // the stuff bit (complement) follows bit i and starts a run
      run_value = static_cast<std::uint8_t>(bit ^ 1u);
      run_length = 1;
      ++stuffed;
      if (at != nullptr) at->push_back(i + 1);
    }
  }
  return stuffed;
}

FdBits fd_frame_bits(std::uint32_t id, bool extended, std::span<const std::uint8_t> data,
                     bool brs) {
  std::vector<std::uint8_t> b;
  push(b, 0, 1);  // SOF
  if (extended) {
    push(b, id >> 18, 11);
    push(b, 1, 1);  // SRR
    push(b, 1, 1);  // IDE
    push(b, id & 0x3FFFFu, 18);
  } else {
    push(b, id & 0x7FFu, 11);
  }
  push(b, 0, 1);                 // RRS
  if (!extended) push(b, 0, 1);  // IDE, dominant
  push(b, 1, 1);                 // FDF
  push(b, 0, 1);                 // res
  push(b, brs ? 1u : 0u, 1);
  const auto brs_end = static_cast<std::uint32_t>(b.size());  // bits up to and with BRS
  push(b, 0, 1);                                              // ESI
  push(b, fd_dlc(data.size()), 4);
  for (const std::uint8_t byte : data) push(b, byte, 8);
  std::vector<std::uint32_t> at;
  FdBits r;
  r.stuff = dynamic_stuff_bits(b, &at);
  std::uint32_t stuff_in_arbitration = 0;
  for (const std::uint32_t pos : at) stuff_in_arbitration += pos < brs_end ? 1u : 0u;
  const auto bytes = static_cast<std::uint8_t>(data.size());
  r.arbitration = brs_end + stuff_in_arbitration;
  r.data_phase = static_cast<std::uint32_t>(b.size()) - brs_end + (r.stuff - stuff_in_arbitration) +
                 can::fd_crc_field_bits(bytes) + 1u;  // + CRC delimiter
  r.after_data = 12;  // ACK slot, ACK delimiter, EOF (7), interframe space (3)
  r.total = r.arbitration + r.data_phase + r.after_data;
  return r;
}

}  // namespace swarm::sim
