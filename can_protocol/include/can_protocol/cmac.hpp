#pragma once
// AES-128-CMAC (NIST SP 800-38B, RFC 4493): the message authentication code of the swarm's
// secured frames. The full tag is 16 bytes; frames carry its most significant bytes, as
// AUTOSAR SecOC truncates it. The key schedule and both subkeys are computed once per key
// (208 bytes per Cmac object); a tag costs ceil(len / 16) block encryptions (one for a frame
// of up to 16 authenticated bytes). No heap; usable on the target.
#include <cstddef>
#include <cstdint>

#include "can_protocol/aes128.hpp"

namespace swarm::can {

using CmacTag = AesBlock;

class Cmac {
 public:
  explicit Cmac(const AesKey& key);

  // The full 16-byte tag of `bytes[0 .. n)`.
  CmacTag tag(const std::uint8_t* bytes, std::size_t n) const;
  // The tag of a message of exactly one block (a secured frame's authenticated data): the
  // same value as tag(block, 16), one XOR with K1 and one encryption.
  CmacTag tag_block(const AesBlock& block) const;
  // The same on the block's column words (aes128.hpp: AesWords), the tag's words out: what a
  // secured frame uses, with no byte conversion.
  AesWords tag_words(const AesWords& block) const;

  // True when `truncated[0 .. tag_bytes)` equals the first tag_bytes of the tag of the
  // message. Compares every byte whatever the first difference (no early exit on a mismatch).
  // tag_bytes outside 1..16 never verifies.
  bool verify(const std::uint8_t* bytes, std::size_t n, const std::uint8_t* truncated,
              std::size_t tag_bytes) const;

  // The subkeys K1 and K2 (SP 800-38B 6.1), exposed for the standard's test vectors.
  const AesBlock& k1() const { return k1_; }
  const AesBlock& k2() const { return k2_; }

 private:
  Aes128 cipher_;
  AesBlock k1_{};
  AesBlock k2_{};
  AesWords k1_words_{};  // K1 as column words, for tag_words
};

}  // namespace swarm::can
