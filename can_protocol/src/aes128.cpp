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

constexpr std::size_t kBlock = kAesBlockBytes;

void add_round_key(AesBlock& s, const std::uint8_t* key) {
  for (std::size_t i = 0; i < kBlock; ++i) s[i] = static_cast<std::uint8_t>(s[i] ^ key[i]);
}

void sub_bytes_shift_rows(AesBlock& s) {
  // State byte (row r, column c) is s[r + 4 c]; row r rotates left by r columns.
  AesBlock t{};
  for (std::size_t c = 0; c < 4; ++c) {
    for (std::size_t r = 0; r < 4; ++r) t[r + 4 * c] = kSbox[s[r + 4 * ((c + r) % 4)]];
  }
  s = t;
}

void mix_columns(AesBlock& s) {
  for (std::size_t c = 0; c < 4; ++c) {
    std::uint8_t* col = &s[4 * c];
    const std::uint8_t a0 = col[0], a1 = col[1], a2 = col[2], a3 = col[3];
    const std::uint8_t all = static_cast<std::uint8_t>(a0 ^ a1 ^ a2 ^ a3);
    // b_i = 2 a_i + 3 a_(i+1) + a_(i+2) + a_(i+3) = a_i + all + 2 (a_i + a_(i+1))
    col[0] = static_cast<std::uint8_t>(a0 ^ all ^ xtime(static_cast<std::uint8_t>(a0 ^ a1)));
    col[1] = static_cast<std::uint8_t>(a1 ^ all ^ xtime(static_cast<std::uint8_t>(a1 ^ a2)));
    col[2] = static_cast<std::uint8_t>(a2 ^ all ^ xtime(static_cast<std::uint8_t>(a2 ^ a3)));
    col[3] = static_cast<std::uint8_t>(a3 ^ all ^ xtime(static_cast<std::uint8_t>(a3 ^ a0)));
  }
}

}  // namespace

Aes128::Aes128(const AesKey& key) {
  // Key expansion (FIPS-197 5.2) on 4-byte words w[i] = round_keys_[4 i .. 4 i + 3].
  for (std::size_t i = 0; i < key.size(); ++i) round_keys_[i] = key[i];
  std::uint8_t rcon = 0x01;
  for (std::size_t i = 4; i < 4 * (kAes128Rounds + 1); ++i) {
    std::uint8_t w[4];
    for (std::size_t b = 0; b < 4; ++b) w[b] = round_keys_[4 * (i - 1) + b];
    if (i % 4 == 0) {
      const std::uint8_t first = w[0];
      w[0] = static_cast<std::uint8_t>(kSbox[w[1]] ^ rcon);
      w[1] = kSbox[w[2]];
      w[2] = kSbox[w[3]];
      w[3] = kSbox[first];
      rcon = xtime(rcon);
    }
    for (std::size_t b = 0; b < 4; ++b) {
      round_keys_[4 * i + b] = static_cast<std::uint8_t>(round_keys_[4 * (i - 4) + b] ^ w[b]);
    }
  }
}

AesBlock Aes128::encrypt(const AesBlock& plain) const {
  AesBlock s = plain;
  add_round_key(s, &round_keys_[0]);
  for (std::size_t round = 1; round < kAes128Rounds; ++round) {
    sub_bytes_shift_rows(s);
    mix_columns(s);
    add_round_key(s, &round_keys_[kBlock * round]);
  }
  sub_bytes_shift_rows(s);
  add_round_key(s, &round_keys_[kBlock * kAes128Rounds]);
  return s;
}

}  // namespace swarm::can
