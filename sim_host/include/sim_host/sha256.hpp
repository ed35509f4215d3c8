#pragma once
// SHA-256 (FIPS 180-4), for the run manifest: each output file's digest, the scenario file's
// digest and the run identity. Host only: OpenSSL's libcrypto underneath; checked against the
// FIPS 180-4 examples and Python's hashlib (tests/sim_host/run_outputs_test.cpp,
// tests/tooling/run_identity_test.py).
#include <cstddef>
#include <string>
#include <string_view>

struct evp_md_ctx_st;  // OpenSSL's EVP_MD_CTX

namespace swarm::sim {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* data, std::size_t n);
  void update(std::string_view s) { update(s.data(), s.size()); }
  // The digest as 64 lower-case hex digits; the object is spent afterwards.
  std::string hex();

 private:
  ::evp_md_ctx_st* ctx_;
};

std::string sha256_hex(std::string_view bytes);

}  // namespace swarm::sim
