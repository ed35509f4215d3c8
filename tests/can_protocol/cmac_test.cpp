// AES-128 and AES-128-CMAC (aes128.hpp, cmac.hpp) against the standards' test vectors
// (FIPS-197 Appendix C.1, NIST SP 800-38B Appendix D.1 = RFC 4493 section 4) and against
// OpenSSL's CMAC (an independent implementation from Debian's libssl) on random inputs.
#include <gtest/gtest.h>
#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <openssl/params.h>

#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "can_protocol/cmac.hpp"

namespace swarm::can {
namespace {

std::vector<std::uint8_t> hex(const std::string& text) {
  std::vector<std::uint8_t> out;
  std::string digits;
  for (const char c : text) {
    if (c != ' ') digits.push_back(c);
  }
  for (std::size_t i = 0; i + 1 < digits.size(); i += 2) {
    out.push_back(static_cast<std::uint8_t>(std::stoul(digits.substr(i, 2), nullptr, 16)));
  }
  return out;
}

template <std::size_t N>
std::array<std::uint8_t, N> arr(const std::string& text) {
  const auto v = hex(text);
  EXPECT_EQ(v.size(), N);
  std::array<std::uint8_t, N> a{};
  for (std::size_t i = 0; i < N && i < v.size(); ++i) a[i] = v[i];
  return a;
}

// A key or block of uniformly random bytes, drawn in index order.
template <typename Bytes>
Bytes random_bytes(std::mt19937& rng) {
  std::uniform_int_distribution<int> byte(0, 255);
  Bytes out{};
  for (auto& b : out) b = static_cast<std::uint8_t>(byte(rng));
  return out;
}

const AesKey kRfcKey = arr<16>("2b7e1516 28aed2a6 abf71588 09cf4f3c");
const std::vector<std::uint8_t> kRfcMessage =
    hex("6bc1bee2 2e409f96 e93d7e11 7393172a ae2d8a57 1e03ac9c 9eb76fac 45af8e51"
        "30c81c46 a35ce411 e5fbc119 1a0a52ef f69f2445 df4f9b17 ad2b417b e66c3710");

TEST(Aes128, Fips197AppendixC1) {
  const Aes128 aes(arr<16>("00010203 04050607 08090a0b 0c0d0e0f"));
  EXPECT_EQ(aes.encrypt(arr<16>("00112233 44556677 8899aabb ccddeeff")),
            arr<16>("69c4e0d8 6a7b0430 d8cdb780 70b4c55a"));
}

TEST(Aes128, Sp80038bSubkeyInput) {
  // L = AES(K, 0^128) of SP 800-38B D.1.
  EXPECT_EQ(Aes128(kRfcKey).encrypt(AesBlock{}), arr<16>("7df76b0c 1ab899b3 3e42f047 b91b546f"));
}

TEST(Cmac, Sp80038bSubkeys) {
  const Cmac mac(kRfcKey);
  EXPECT_EQ(mac.k1(), arr<16>("fbeed618 35713366 7c85e08f 7236a8de"));
  EXPECT_EQ(mac.k2(), arr<16>("f7ddac30 6ae266cc f90bc11e e46d513b"));
}

TEST(Cmac, Rfc4493Examples) {
  const Cmac mac(kRfcKey);
  // Examples 1 to 4: empty, one complete block, 40 bytes (padded last block), four blocks.
  EXPECT_EQ(mac.tag(kRfcMessage.data(), 0), arr<16>("bb1d6929 e9593728 7fa37d12 9b756746"));
  EXPECT_EQ(mac.tag(kRfcMessage.data(), 16), arr<16>("070a16b4 6b4d4144 f79bdd9d d04a287c"));
  EXPECT_EQ(mac.tag(kRfcMessage.data(), 40), arr<16>("dfa66747 de9ae630 30ca3261 1497c827"));
  EXPECT_EQ(mac.tag(kRfcMessage.data(), 64), arr<16>("51f0bebf 7e3b9d92 fc497417 79363cfe"));
}

// OpenSSL 3's EVP_MAC "CMAC" with AES-128-CBC: the independent implementation.
CmacTag openssl_cmac(const AesKey& key, const std::uint8_t* bytes, std::size_t n) {
  CmacTag out{};
  EVP_MAC* mac = EVP_MAC_fetch(nullptr, "CMAC", nullptr);
  EVP_MAC_CTX* ctx = mac != nullptr ? EVP_MAC_CTX_new(mac) : nullptr;
  char cipher[] = "AES-128-CBC";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_CIPHER, cipher, 0),
                               OSSL_PARAM_construct_end()};
  std::size_t len = 0;
  const bool ok = ctx != nullptr && EVP_MAC_init(ctx, key.data(), key.size(), params) == 1 &&
                  EVP_MAC_update(ctx, bytes, n) == 1 &&
                  EVP_MAC_final(ctx, out.data(), &len, out.size()) == 1 && len == out.size();
  EXPECT_TRUE(ok) << "OpenSSL CMAC failed";
  EVP_MAC_CTX_free(ctx);
  EVP_MAC_free(mac);
  return out;
}

TEST(Cmac, MatchesOpenSslOnRandomInputs) {
  std::mt19937 rng(20261216u);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 2000; ++trial) {
    AesKey key{};
    for (auto& b : key) b = static_cast<std::uint8_t>(byte(rng));
    // Every length 0..80 (block boundaries and both padding branches), then frame-sized ones.
    const std::size_t n =
        trial < 81 ? static_cast<std::size_t>(trial) : static_cast<std::size_t>(byte(rng) % 72);
    std::vector<std::uint8_t> message(n + 1);
    for (auto& b : message) b = static_cast<std::uint8_t>(byte(rng));
    ASSERT_EQ(Cmac(key).tag(message.data(), n), openssl_cmac(key, message.data(), n))
        << "trial " << trial << ", " << n << " bytes";
  }
}

// The one-block path the secured frames use (tag_block, and verify of 16 bytes): RFC 4493
// example 2 and OpenSSL on random keys and blocks; AES-128 itself against OpenSSL's ECB on
// random keys and blocks (the T-table rounds, every byte value through every table row).
TEST(Cmac, OneBlockPathMatchesRfcAndOpenSsl) {
  const Cmac rfc(kRfcKey);
  AesBlock first{};
  std::copy(kRfcMessage.begin(), kRfcMessage.begin() + 16, first.begin());
  EXPECT_EQ(rfc.tag_block(first), arr<16>("070a16b4 6b4d4144 f79bdd9d d04a287c"));
  std::mt19937 rng(20261217u);
  for (int trial = 0; trial < 2000; ++trial) {
    const AesKey key = random_bytes<AesKey>(rng);
    const AesBlock block = random_bytes<AesBlock>(rng);
    const CmacTag want = openssl_cmac(key, block.data(), block.size());
    const Cmac mac(key);
    ASSERT_EQ(mac.tag_block(block), want) << "trial " << trial;
    ASSERT_TRUE(mac.verify(block.data(), block.size(), want.data(), 3)) << "trial " << trial;
    CmacTag wrong = want;
    wrong[trial % 3] = static_cast<std::uint8_t>(wrong[trial % 3] ^ (1u << (trial % 8)));
    ASSERT_FALSE(mac.verify(block.data(), block.size(), wrong.data(), 3)) << "trial " << trial;
  }
}

TEST(Aes128, MatchesOpenSslEcbOnRandomKeysAndBlocks) {
  std::mt19937 rng(12122026u);
  for (int trial = 0; trial < 2000; ++trial) {
    const AesKey key = random_bytes<AesKey>(rng);
    const AesBlock block = random_bytes<AesBlock>(rng);
    AesBlock want{};
    EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
    int len = 0;
    const bool ok = ctx != nullptr &&
                    EVP_EncryptInit_ex(ctx, EVP_aes_128_ecb(), nullptr, key.data(), nullptr) == 1 &&
                    EVP_CIPHER_CTX_set_padding(ctx, 0) == 1 &&
                    EVP_EncryptUpdate(ctx, want.data(), &len, block.data(), 16) == 1 && len == 16;
    EVP_CIPHER_CTX_free(ctx);
    ASSERT_TRUE(ok) << "OpenSSL AES-128-ECB failed";
    ASSERT_EQ(Aes128(key).encrypt(block), want) << "trial " << trial;
  }
}

TEST(Cmac, TruncatedVerify) {
  const Cmac mac(kRfcKey);
  const CmacTag full = mac.tag(kRfcMessage.data(), 40);
  for (std::size_t len = 1; len <= 16; ++len) {
    EXPECT_TRUE(mac.verify(kRfcMessage.data(), 40, full.data(), len)) << len;
  }
  EXPECT_FALSE(mac.verify(kRfcMessage.data(), 40, full.data(), 0));
  EXPECT_FALSE(mac.verify(kRfcMessage.data(), 40, full.data(), 17));
  // Any one flipped bit in the message or in the truncated tag fails.
  std::vector<std::uint8_t> m(kRfcMessage.begin(), kRfcMessage.begin() + 40);
  for (std::size_t bit = 0; bit < m.size() * 8; ++bit) {
    m[bit / 8] = static_cast<std::uint8_t>(m[bit / 8] ^ (1u << (bit % 8)));
    EXPECT_FALSE(mac.verify(m.data(), m.size(), full.data(), 4)) << "message bit " << bit;
    m[bit / 8] = static_cast<std::uint8_t>(m[bit / 8] ^ (1u << (bit % 8)));
  }
  for (std::size_t bit = 0; bit < 32; ++bit) {
    CmacTag t = full;
    t[bit / 8] = static_cast<std::uint8_t>(t[bit / 8] ^ (1u << (bit % 8)));
    EXPECT_FALSE(mac.verify(m.data(), m.size(), t.data(), 4)) << "tag bit " << bit;
  }
  // Another key does not verify.
  AesKey other = kRfcKey;
  other[0] ^= 1;
  EXPECT_FALSE(Cmac(other).verify(m.data(), m.size(), full.data(), 4));
}

}  // namespace
}  // namespace swarm::can
