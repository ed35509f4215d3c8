// Host probe of the image key slot (images/key_slot.cpp): exit 0 when the slot holds the key
// given in hex, 3 when it is unprovisioned, 4 when it holds another key. Never prints the key.
#include <cstdio>
#include <cstring>

#include "key_slot.hpp"

int main(int argc, char** argv) {
  if (argc != 2 || std::strlen(argv[1]) != 32) return 2;
  swarm::can::AesKey want{};
  for (std::size_t i = 0; i < want.size(); ++i) {
    unsigned v = 0;
    if (std::sscanf(argv[1] + 2 * i, "%2x", &v) != 1) return 2;
    want[i] = static_cast<std::uint8_t>(v);
  }
  swarm::can::AesKey key{};
  if (!swarm::image::swarm_key_from_slot(key)) return 3;
  return key == want ? 0 : 4;
}
