#pragma once
// AgentConfig as bytes: the one way a controller's configuration leaves the process that
// built it. The processor-in-the-loop trace header carries the block (the image builds its
// controller from it), the image's result names the block's digest, and a hosted node's Hello
// carries the digest of the block it built from its scenario (the simulator compares it with
// the digest of its own block for that node). Freestanding.
//
//   block    u16 kAgentConfigVersion, u16 n (bytes of fields that follow), then the fields,
//            each written value by value (byte_stream.hpp) in AgentConfig's declaration order:
//            id, agent_count, algorithm, V shape, speeds, route_length and that many route
//            points, gains, distances, periods (agent_config_codec.cpp)
//   digest   FNV-1a 64 of the whole block (version and length included)
#include <cstddef>
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "pil/byte_stream.hpp"

namespace swarm::pil {

// 1: the fields of trace format 5 (AgentConfig with the V slot reference and the [firmware]
//    tuning parameters), now with the block's own version and length.
inline constexpr std::uint16_t kAgentConfigVersion = 2;  // 2: link_loss_hold_s

void write_agent_config(Writer& w, const fw::AgentConfig& c);
// False on another block version, a length that does not match the fields, or a malformed
// field (bad enum, route longer than kMaxWaypoints, IDs out of range).
bool read_agent_config(Reader& r, fw::AgentConfig& c);
// Bytes of the block write_agent_config() writes for c.
std::size_t agent_config_bytes(const fw::AgentConfig& c);
// FNV-1a 64 of that block: the configuration's fingerprint.
std::uint64_t agent_config_digest(const fw::AgentConfig& c);

inline constexpr std::uint64_t kFnv1a64Seed = 0xcbf29ce484222325u;
std::uint64_t fnv1a64(const std::uint8_t* bytes, std::size_t n, std::uint64_t seed = kFnv1a64Seed);

}  // namespace swarm::pil
