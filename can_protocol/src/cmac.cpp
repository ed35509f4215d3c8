#include "can_protocol/cmac.hpp"

namespace swarm::can {
namespace {

// Doubling in GF(2^128) (shift left by one bit, reduce by R_128 = 0x87): SP 800-38B 6.1.
AesBlock dbl(const AesBlock& in) {
  AesBlock out{};
  for (std::size_t i = 0; i < kAesBlockBytes; ++i) {
    const unsigned next = i + 1 < kAesBlockBytes ? (in[i + 1] >> 7u) : 0u;
    out[i] = static_cast<std::uint8_t>((static_cast<unsigned>(in[i]) << 1u) | next);
  }
  if ((in[0] & 0x80u) != 0) out[kAesBlockBytes - 1] = static_cast<std::uint8_t>(out[15] ^ 0x87u);
  return out;
}

}  // namespace

Cmac::Cmac(const AesKey& key) : cipher_(key) {
  k1_ = dbl(cipher_.encrypt(AesBlock{}));
  k2_ = dbl(k1_);
  k1_words_ = aes_words_of(k1_);
}

CmacTag Cmac::tag(const std::uint8_t* bytes, std::size_t n) const {
  // Every block but the last is chained as is; the last is XORed with K1 when it is complete,
  // padded with 10...0 and XORed with K2 when it is not (or when the message is empty).
  const std::size_t blocks = n == 0 ? 1 : (n + kAesBlockBytes - 1) / kAesBlockBytes;
  const std::size_t last_start = (blocks - 1) * kAesBlockBytes;
  AesBlock x{};
  for (std::size_t b = 0; b + 1 < blocks; ++b) {
    for (std::size_t i = 0; i < kAesBlockBytes; ++i) {
      x[i] = static_cast<std::uint8_t>(x[i] ^ bytes[b * kAesBlockBytes + i]);
    }
    x = cipher_.encrypt(x);
  }
  const std::size_t tail = n - last_start;
  const bool complete = n != 0 && tail == kAesBlockBytes;
  const AesBlock& subkey = complete ? k1_ : k2_;
  for (std::size_t i = 0; i < kAesBlockBytes; ++i) {
    std::uint8_t m = 0;
    if (i < tail) {
      m = bytes[last_start + i];
    } else if (i == tail) {
      m = 0x80;
    }
    x[i] = static_cast<std::uint8_t>(x[i] ^ m ^ subkey[i]);
  }
  return cipher_.encrypt(x);
}

CmacTag Cmac::tag_block(const AesBlock& block) const {
  return aes_block_of(tag_words(aes_words_of(block)));
}

AesWords Cmac::tag_words(const AesWords& block) const {
  // The last (and only) block is complete: XOR with K1, one encryption (SP 800-38B 6.2).
  return cipher_.encrypt_words(AesWords{block[0] ^ k1_words_[0], block[1] ^ k1_words_[1],
                                        block[2] ^ k1_words_[2], block[3] ^ k1_words_[3]});
}

bool Cmac::verify(const std::uint8_t* bytes, std::size_t n, const std::uint8_t* truncated,
                  std::size_t tag_bytes) const {
  if (tag_bytes == 0 || tag_bytes > kAesBlockBytes) return false;
  CmacTag full;
  if (n == kAesBlockBytes) {
    AesBlock block;
    for (std::size_t i = 0; i < kAesBlockBytes; ++i) block[i] = bytes[i];
    full = tag_block(block);
  } else {
    full = tag(bytes, n);
  }
  unsigned diff = 0;
  for (std::size_t i = 0; i < tag_bytes; ++i) diff |= static_cast<unsigned>(full[i] ^ truncated[i]);
  return diff == 0;
}

}  // namespace swarm::can
