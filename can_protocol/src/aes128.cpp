#include "can_protocol/aes128.hpp"

#include <cstddef>

namespace swarm::can {
namespace {

constexpr std::uint8_t rotl8(std::uint8_t x, unsigned s) {
  const unsigned v = x;
  return static_cast<std::uint8_t>((v << s) | (v >> (8u - s)));
}

// Multiplication by x in GF(2^8) modulo the AES polynomial x^8 + x^4 + x^3 + x + 1.
constexpr std::uint8_t xtime(std::uint8_t x) {
  const unsigned v = x;
  return static_cast<std::uint8_t>((v << 1u) ^ ((v & 0x80u) != 0 ? 0x1Bu : 0x00u));
}

// The S-box from its definition (FIPS-197 5.1.1): the multiplicative inverse in GF(2^8)
// followed by the affine map. p runs through the field's non-zero elements as powers of the
// generator 3 and q through their inverses, so no inverse has to be searched for.
constexpr std::array<std::uint8_t, 256> make_sbox() {
  std::array<std::uint8_t, 256> box{};
  std::uint8_t p = 1;
  std::uint8_t q = 1;
  do {
    p = static_cast<std::uint8_t>(p ^ xtime(p));  // p * 3
    q = static_cast<std::uint8_t>(q ^ (q << 1));  // q / 3: q * 0xF6 by three shifts
    q = static_cast<std::uint8_t>(q ^ (q << 2));
    q = static_cast<std::uint8_t>(q ^ (q << 4));
    if ((q & 0x80u) != 0) q = static_cast<std::uint8_t>(q ^ 0x09u);
    box[p] = static_cast<std::uint8_t>(q ^ rotl8(q, 1u) ^ rotl8(q, 2u) ^ rotl8(q, 3u) ^
                                       rotl8(q, 4u) ^ 0x63u);
  } while (p != 1);
  box[0] = 0x63;  // zero has no inverse; the affine map of 0
  return box;
}

constexpr std::array<std::uint8_t, 256> kSbox = make_sbox();
static_assert(kSbox[0x00] == 0x63 && kSbox[0x01] == 0x7C && kSbox[0x53] == 0xED &&
                  kSbox[0xFF] == 0x16,
              "S-box entries of FIPS-197 Figure 7");

// SubBytes and MixColumns of one state byte in row 0, as the column word it adds to the
// output column (little-endian: row 0 in the low byte): (2 S[x], S[x], S[x], 3 S[x]). A byte
// in row r adds the same word rotated left by 8 r bits (MixColumns is circulant).
constexpr std::array<std::uint32_t, 256> make_t0() {
  std::array<std::uint32_t, 256> t{};
  for (std::size_t x = 0; x < 256; ++x) {
    const std::uint32_t s1 = kSbox[x];
    const std::uint32_t s2 = xtime(kSbox[x]);
    t[x] = s2 | s1 << 8u | s1 << 16u | (s2 ^ s1) << 24u;
  }
  return t;
}

constexpr std::array<std::uint32_t, 256> kT0 = make_t0();
static_assert(kT0[0x00] == 0xA56363C6u && kT0[0x01] == 0x847C7CF8u,
              "T-table: 2 S[x] | S[x] << 8 | S[x] << 16 | 3 S[x] << 24");

// The helpers of the rounds are forced inline: the images are built for size (-Os), where a
// call per column would cost more than the column itself (docs/MCU.md "Keyed frames").
[[gnu::always_inline]] constexpr std::uint32_t rotl32(std::uint32_t x, unsigned s) {
  return (x << s) | (x >> (32u - s));
}

[[gnu::always_inline]] constexpr std::uint32_t byte_of(std::uint32_t w, unsigned row) {
  return (w >> (8u * row)) & 0xFFu;
}

// One output column of a middle round: SubBytes, ShiftRows (row r from column c + r),
// MixColumns and AddRoundKey.
[[gnu::always_inline]] inline std::uint32_t column(std::uint32_t a, std::uint32_t b,
                                                   std::uint32_t c, std::uint32_t d,
                                                   std::uint32_t k) {
  return kT0[byte_of(a, 0)] ^ rotl32(kT0[byte_of(b, 1)], 8u) ^ rotl32(kT0[byte_of(c, 2)], 16u) ^
         rotl32(kT0[byte_of(d, 3)], 24u) ^ k;
}

// One output column of the last round: SubBytes, ShiftRows, AddRoundKey (no MixColumns).
[[gnu::always_inline]] inline std::uint32_t last_column(std::uint32_t a, std::uint32_t b,
                                                        std::uint32_t c, std::uint32_t d,
                                                        std::uint32_t k) {
  return (static_cast<std::uint32_t>(kSbox[byte_of(a, 0)]) |
          static_cast<std::uint32_t>(kSbox[byte_of(b, 1)]) << 8u |
          static_cast<std::uint32_t>(kSbox[byte_of(c, 2)]) << 16u |
          static_cast<std::uint32_t>(kSbox[byte_of(d, 3)]) << 24u) ^
         k;
}

}  // namespace

Aes128::Aes128(const AesKey& key) {
  // Key expansion (FIPS-197 5.2) on 4-byte words w[i], bytes in column order.
  std::array<std::uint8_t, kAesBlockBytes*(kAes128Rounds + 1)> bytes{};
  for (std::size_t i = 0; i < key.size(); ++i) bytes[i] = key[i];
  std::uint8_t rcon = 0x01;
  for (std::size_t i = 4; i < 4 * (kAes128Rounds + 1); ++i) {
    std::uint8_t w[4];
    for (std::size_t b = 0; b < 4; ++b) w[b] = bytes[4 * (i - 1) + b];
    if (i % 4 == 0) {
      const std::uint8_t first = w[0];
      w[0] = static_cast<std::uint8_t>(kSbox[w[1]] ^ rcon);
      w[1] = kSbox[w[2]];
      w[2] = kSbox[w[3]];
      w[3] = kSbox[first];
      rcon = xtime(rcon);
    }
    for (std::size_t b = 0; b < 4; ++b) {
      bytes[4 * i + b] = static_cast<std::uint8_t>(bytes[4 * (i - 4) + b] ^ w[b]);
    }
  }
  for (std::size_t i = 0; i < round_keys_.size(); ++i) round_keys_[i] = le_word(&bytes[4 * i]);
  bytes.fill(0);
}

AesWords Aes128::encrypt_words(const AesWords& plain) const {
  // The state as four column words; ShiftRows picks row r of column c + r.
  const std::uint32_t* rk = round_keys_.data();
  std::uint32_t c0 = plain[0] ^ rk[0];
  std::uint32_t c1 = plain[1] ^ rk[1];
  std::uint32_t c2 = plain[2] ^ rk[2];
  std::uint32_t c3 = plain[3] ^ rk[3];
  // Unrolled even when built for size: no loop counter, no moves between rounds (about 1.7 KiB
  // of flash).
#pragma GCC unroll 9
  for (std::size_t round = 1; round < kAes128Rounds; ++round) {
    rk += 4;
    const std::uint32_t n0 = column(c0, c1, c2, c3, rk[0]);
    const std::uint32_t n1 = column(c1, c2, c3, c0, rk[1]);
    const std::uint32_t n2 = column(c2, c3, c0, c1, rk[2]);
    const std::uint32_t n3 = column(c3, c0, c1, c2, rk[3]);
    c0 = n0;
    c1 = n1;
    c2 = n2;
    c3 = n3;
  }
  rk += 4;
  return AesWords{last_column(c0, c1, c2, c3, rk[0]), last_column(c1, c2, c3, c0, rk[1]),
                  last_column(c2, c3, c0, c1, rk[2]), last_column(c3, c0, c1, c2, rk[3])};
}

AesWords aes_words_of(const AesBlock& block) {
  return AesWords{le_word(&block[0]), le_word(&block[4]), le_word(&block[8]), le_word(&block[12])};
}

AesBlock aes_block_of(const AesWords& words) {
  AesBlock b{};
  for (std::size_t i = 0; i < kAesBlockBytes; ++i) {
    b[i] = static_cast<std::uint8_t>(words[i / 4] >> (8u * (i % 4)));
  }
  return b;
}

AesBlock Aes128::encrypt(const AesBlock& plain) const {
  return aes_block_of(encrypt_words(aes_words_of(plain)));
}

}  // namespace swarm::can
