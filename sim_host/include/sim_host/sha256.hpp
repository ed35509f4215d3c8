#pragma once
// SHA-256 (FIPS 180-4), for the run manifest: each output file's digest, the scenario file's
// digest and the run identity. Host only, no library: the x86 SHA instructions where the
// processor has them (as fast as OpenSSL's libcrypto, without its start-up: loading and
// initialising libcrypto was a third of a short run's instructions), else portable C++.
// Checked against the FIPS 180-4 examples, OpenSSL and Python's hashlib, on both engines
// (tests/sim_host/sha256_test.cpp, tests/sim_host/run_outputs_test.cpp,
// tests/tooling/run_identity_test.py).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace swarm::sim {

class Sha256 {
 public:
  // Automatic: the SHA instructions when the processor has them. Portable: never (the tests
  // compare the two).
  enum class Engine : std::uint8_t { Automatic, Portable };
  explicit Sha256(Engine engine = Engine::Automatic);
  void update(const void* data, std::size_t n);
  void update(std::string_view s) { update(s.data(), s.size()); }
  // The digest as 64 lower-case hex digits; the object is spent afterwards.
  std::string hex();

  // True when Engine::Automatic runs on the processor's SHA instructions.
  static bool cpu_instructions();

 private:
  void blocks(const std::uint8_t* p, std::size_t count);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buf_{};
  std::size_t used_ = 0;
  std::uint64_t bytes_ = 0;
  bool accelerated_;
};

std::string sha256_hex(std::string_view bytes);

}  // namespace swarm::sim
