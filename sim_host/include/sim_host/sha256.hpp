#pragma once
// SHA-256 (FIPS 180-4), for the run manifest: each output file's digest, the scenario file's
// digest and the run identity. Host only; checked against the FIPS 180-4 examples and
// Python's hashlib (tests/sim_host/run_outputs_test.cpp, tests/tooling/run_identity_test.py).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace swarm::sim {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t n);
  void update(std::string_view s) { update(s.data(), s.size()); }
  // The digest as 64 lower-case hex digits; the object is spent afterwards.
  std::string hex();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buf_{};
  std::size_t used_ = 0;
  std::uint64_t bytes_ = 0;
};

std::string sha256_hex(std::string_view bytes);

}  // namespace swarm::sim
