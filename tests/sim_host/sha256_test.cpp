// SHA-256 (sim_host/sha256.hpp) on both its engines, the processor's SHA instructions and the
// portable code: the FIPS 180-4 examples, and OpenSSL's libcrypto (an independent
// implementation) on every length around the block and padding boundaries, fed whole and in
// pieces of random sizes.
#include <openssl/sha.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "sim_host/sha256.hpp"

namespace {

using swarm::sim::Sha256;

std::string openssl_hex(const std::string& bytes) {
  unsigned char md[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), md);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : md) {
    out.push_back(kHex[c >> 4]);
    out.push_back(kHex[c & 0xF]);
  }
  return out;
}

std::string digest(Sha256::Engine engine, const std::string& bytes) {
  Sha256 h(engine);
  h.update(bytes);
  return h.hex();
}

constexpr Sha256::Engine kEngines[] = {Sha256::Engine::Automatic, Sha256::Engine::Portable};

TEST(Sha256Engines, FipsExamples) {
  for (const Sha256::Engine e : kEngines) {
    EXPECT_EQ(digest(e, ""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(digest(e, "abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_EQ(digest(e, "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
              "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    EXPECT_EQ(digest(e, std::string(1000000, 'a')),
              "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  }
}

TEST(Sha256Engines, EveryLengthAgainstOpenSsl) {
  std::mt19937 rng(13);
  std::string bytes;
  for (std::size_t n = 0; n <= 1100; ++n) {
    const std::string expect = openssl_hex(bytes);
    for (const Sha256::Engine e : kEngines) {
      ASSERT_EQ(digest(e, bytes), expect) << "length " << n;
      // The same bytes in pieces of 0 .. 150 bytes.
      Sha256 h(e);
      for (std::size_t at = 0; at < bytes.size();) {
        const std::size_t k = std::min<std::size_t>(rng() % 151, bytes.size() - at);
        h.update(bytes.data() + at, k);
        at += k;
      }
      ASSERT_EQ(h.hex(), expect) << "length " << n << " in pieces";
    }
    bytes.push_back(static_cast<char>(rng()));
  }
}

TEST(Sha256Engines, SaysWhichEngineRuns) {
  // Informational: the CI machines' processors may or may not have the SHA extensions; the
  // tests above check whichever Automatic picks against the portable code and OpenSSL.
  std::printf("SHA-256 on the processor's SHA instructions: %s\n",
              Sha256::cpu_instructions() ? "yes" : "no");
  SUCCEED();
}

}  // namespace
