#pragma once
// The swarm key slot of a firmware image (issue 12; docs/MCU.md "Key slot"): a constant
// struct in flash that the provisioning step (tools/provision_key.py) overwrites in the
// linked image, after the build and before flashing, so one image serves every drone of a
// swarm and the key never enters the source tree or the build. The slot starts with a
// 16-byte marker the tool finds; an unprovisioned slot holds the all-zero key, which
// swarm_key_from_slot() refuses.
#include <cstdint>

#include "can_protocol/aes128.hpp"

namespace swarm::image {

struct KeySlot {
  char magic[16];  // "SWARM-KEY-SLOT-1", no terminator (spelled only in key_slot.cpp: the
                   // provisioning tool needs it exactly once in the image)
  std::uint8_t key[16];
};

// The key in the image's slot; false (and `key` zeroed) when the slot was never provisioned.
bool swarm_key_from_slot(can::AesKey& key);

}  // namespace swarm::image
