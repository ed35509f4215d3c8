#pragma once
// AES-128 block encryption (FIPS-197), the block cipher under the frames' CMAC. Encryption only:
// CMAC never decrypts. 32-bit "T-table" rounds (one 1 KiB table of SubBytes + MixColumns per
// byte, rotated for the other rows, and the 256-byte S-box for the last round and the key
// schedule, all built at compile time into flash): a round is 16 lookups and XORs on whole
// columns. On the Cortex-M4F this is about a tenth of the byte-oriented rounds' instructions,
// which a keyed swarm of 64 needs (every received frame costs one block: docs/MCU.md "Keyed
// frames"). Not constant-time where a data cache sits in front of the table (the STM32F4's
// flash accelerator caches data lines): see docs/PROTOCOL.md "Threat model" for why a bus
// attacker cannot time it. No heap; 176 bytes of round keys per key.
#include <array>
#include <cstddef>
#include <cstdint>

namespace swarm::can {

inline constexpr std::size_t kAesBlockBytes = 16;
inline constexpr std::size_t kAesKeyBytes = 16;
inline constexpr std::size_t kAes128Rounds = 10;

using AesBlock = std::array<std::uint8_t, kAesBlockBytes>;
using AesKey = std::array<std::uint8_t, kAesKeyBytes>;
// A block as the rounds hold it: four column words, bytes 4 c .. 4 c + 3 of the block as the
// little-endian word c (row 0 in the low byte).
using AesWords = std::array<std::uint32_t, 4>;

// Bytes b[0..3] as a little-endian word.
[[gnu::always_inline]] constexpr std::uint32_t le_word(const std::uint8_t* b) {
  return static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8u |
         static_cast<std::uint32_t>(b[2]) << 16u | static_cast<std::uint32_t>(b[3]) << 24u;
}
AesWords aes_words_of(const AesBlock& block);
AesBlock aes_block_of(const AesWords& words);

class Aes128 {
 public:
  explicit Aes128(const AesKey& key);
  AesBlock encrypt(const AesBlock& plain) const;
  // The same encryption on the column words (aes_words_of / aes_block_of convert): what a
  // frame's CMAC uses, without converting to bytes and back.
  AesWords encrypt_words(const AesWords& plain) const;

 private:
  // Round key r, column c is round_keys_[4 r + c]: the column's 4 bytes (rows 0..3) as a
  // little-endian word, as the rounds hold the state.
  std::array<std::uint32_t, 4 * (kAes128Rounds + 1)> round_keys_{};
};

}  // namespace swarm::can
