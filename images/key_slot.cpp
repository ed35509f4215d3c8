#include "key_slot.hpp"

namespace swarm::image {

// In flash with the other constants. `used` keeps it in the object; the reads below go through
// a volatile pointer, so the compiler cannot fold the build-time zeros into the code that the
// provisioning step's bytes would then never reach.
extern "C" {
[[gnu::used]] const KeySlot swarm_key_slot = {
    {'S', 'W', 'A', 'R', 'M', '-', 'K', 'E', 'Y', '-', 'S', 'L', 'O', 'T', '-', '1'}, {}};
}

bool swarm_key_from_slot(can::AesKey& key) {
  const volatile std::uint8_t* bytes = swarm_key_slot.key;
  bool any = false;
  for (std::size_t i = 0; i < key.size(); ++i) {
    key[i] = bytes[i];
    any = any || key[i] != 0;
  }
  if (!any) key.fill(0);
  return any;
}

}  // namespace swarm::image
