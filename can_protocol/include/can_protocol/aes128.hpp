#pragma once
// AES-128 block encryption (FIPS-197), the block cipher under the frames' CMAC. Encryption only:
// CMAC never decrypts. Byte-oriented and table-light (one 256-byte S-box, built at compile
// time) so it runs unchanged on a Cortex-M4F; no heap, 176 bytes of round keys per key.
#include <array>
#include <cstddef>
#include <cstdint>

namespace swarm::can {

inline constexpr std::size_t kAesBlockBytes = 16;
inline constexpr std::size_t kAesKeyBytes = 16;
inline constexpr std::size_t kAes128Rounds = 10;

using AesBlock = std::array<std::uint8_t, kAesBlockBytes>;
using AesKey = std::array<std::uint8_t, kAesKeyBytes>;

class Aes128 {
 public:
  explicit Aes128(const AesKey& key);
  AesBlock encrypt(const AesBlock& plain) const;

 private:
  // Round key r is round_keys_[16 r .. 16 r + 15], in the state's column-major byte order.
  std::array<std::uint8_t, kAesBlockBytes*(kAes128Rounds + 1)> round_keys_{};
};

}  // namespace swarm::can
