#pragma once
// The plant link of hosted-nodes mode (docs/HOSTED_NODES.md): the wiring between the simulator
// and each node process that stands for the vehicle's own sensors, actuators and CAN
// controller. It is NOT swarm traffic; it runs on its own interface (vcan1 by default) as
// 64-byte CAN FD frames, and this header is the one definition of its layout.
//
// Identifiers (29-bit extended, with bits among 15..12 set: they fall in the swarm identifier's
// reserved bits and no swarm decoder or filter ever takes them for swarm frames):
//
//   0x0000A000 | node   node -> simulator   Hello: here I am, with my configuration digest
//   0x0000C000 | node   node -> simulator   Done: my step of tick k
//   0x0000D000 | node   simulator -> node   Tick: the inputs of tick k / End: stop
//
// A message is a byte string cut into fragments, one per FD frame, each with a 12-byte header:
//
//   bytes 0..3    tick the message belongs to (u32; Hello: 0)
//   byte  4       kind (Kind below)
//   byte  5       format version (kFormatVersion)
//   bytes 6..7    fragment index, 0 first (u16)
//   bytes 8..11   message length in bytes, all fragments together (u32)
//   bytes 12..63  up to 52 message bytes; the last fragment is zero-padded to an FD length
//
// The message's last 4 bytes are a CRC-32 (IEEE 802.3) of the bytes before them. All numbers
// are little-endian; floats are IEEE-754 binary32 bit patterns, so values cross unchanged.
//
// Message bodies (before the CRC):
//
//   Hello  u8 node, u8 agent_count, u16 step_ms, u32 pid, u16 AgentConfig block version and
//          u64 digest of the node's AgentConfig block (pil/agent_config_codec.hpp: the one
//          serialisation of the configuration, also the PIL trace's), u16 x4
//          sizeof(ControllerStatus, Diagnostics, SlotTable, FrameSecurityReport) (the report
//          blocks of Done), u8 keyed (1: the node seals and opens its frames with a swarm key),
//          u32 the key's check value (hosted::key_check_value(), 0 without a key)
//   Tick   the inputs of the tick record (pil/tick_record.hpp, the PIL trace's record too):
//          the clock's tick (equal to the header's), fix, range scan, the node's port as the
//          simulator's copy has it before the step (counters, free transmit mailboxes, the
//          frames waiting in its receive queue)
//   End    u8 reason (EndReason)
//   Done   the outputs of the tick record (frames taken, motion commands and setpoint, the
//          frames the port accepted in transmit order, sends refused), then four blocks
//          u16 length + bytes: ControllerStatus, Diagnostics, SlotTable, FrameSecurityReport
//          (counters and ID-conflict state, no key material) as they are in memory
//          (both ends are the same build: Hello checks sizes); length 0 = unchanged since
//          this node's previous Done
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "can_protocol/frame.hpp"
#include "can_protocol/identifier.hpp"
#include "hal/can_port.hpp"
#include "hal/clock.hpp"
#include "hal/localization.hpp"
#include "hal/motion.hpp"
#include "hal/range_sensor.hpp"
#include "pil/tick_record.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim::plant {

inline constexpr std::uint32_t kHelloBase = 0x0000A000u;
inline constexpr std::uint32_t kDoneBase = 0x0000C000u;
inline constexpr std::uint32_t kDownBase = 0x0000D000u;
inline constexpr std::uint32_t kBaseMask = 0x1FFFFF80u;  // everything but the node ID

constexpr std::uint32_t hello_id(can::NodeId n) {
  return kHelloBase | (n & can::kNodeIdMask);
}
constexpr std::uint32_t done_id(can::NodeId n) {
  return kDoneBase | (n & can::kNodeIdMask);
}
constexpr std::uint32_t down_id(can::NodeId n) {
  return kDownBase | (n & can::kNodeIdMask);
}
constexpr can::NodeId node_of(std::uint32_t id) {
  return can::sender_of(id);
}

// 2: Hello carries the digest of the node's AgentConfig block instead of a digest of the
//    scenario file and sizeof(AgentConfig).
// 3: Tick and Done carry the tick record of pil/tick_record.hpp (the node's port is the
//    simulator's, sent each tick, instead of a replica kept in step by bus-side events).
// 4: Hello says whether the node is keyed and with which key (its check value); Done carries
//    the node's FrameSecurityReport (issue 12: hosted nodes keyed).
inline constexpr std::uint8_t kFormatVersion = 4;
inline constexpr std::size_t kFrameBytes = 64;
inline constexpr std::size_t kHeaderBytes = 12;
inline constexpr std::size_t kFragmentPayload = kFrameBytes - kHeaderBytes;  // 52
inline constexpr std::size_t kMaxMessageBytes = 1u << 20;  // far above any real message

enum class Kind : std::uint8_t { Hello = 1, Tick = 2, End = 3, Done = 4 };

enum class EndReason : std::uint8_t {
  Complete = 0,  // the run reached its end
  Aborted = 1,   // the simulator stopped early (an error, or interrupted)
  Lost = 2,      // the simulator gave this node up (it answered too late)
};
const char* to_string(EndReason r);

// One frame on the plant interface (the socket layer converts to SocketCAN's canfd_frame).
struct PlantFrame {
  std::uint32_t id = 0;  // 29-bit extended
  std::uint8_t len = 0;  // valid CAN FD length
  std::array<std::uint8_t, kFrameBytes> data{};
};

// sizeof of the structures Done carries as memory images: the build fingerprint Hello checks.
struct Layout {
  std::uint16_t status = 0, diagnostics = 0, slots = 0, security = 0;
  friend bool operator==(const Layout&, const Layout&) = default;
};
Layout this_build_layout();

struct Hello {
  can::NodeId node = 0;
  std::uint8_t agent_count = 0;
  std::uint16_t step_ms = 0;
  std::uint32_t pid = 0;
  std::uint16_t config_version = 0;  // pil::kAgentConfigVersion of the node's build
  std::uint64_t config_digest = 0;   // pil::agent_config_digest() of the node's AgentConfig
  Layout layout;
  bool keyed = false;           // the node secures its frames with a swarm key
  std::uint32_t key_check = 0;  // hosted::key_check_value() of that key (0 without)
};

struct End {
  hal::Tick tick = 0;
  EndReason reason = EndReason::Complete;
};

struct Done {
  hal::Tick tick = 0;
  ::swarm::pil::TickOutputs outputs;  // what the step did through the HAL
  AgentReport report;
  // Report blocks left out because they equal the previous Done's (kSame* bits).
  std::uint8_t unchanged = 0;
};
inline constexpr std::uint8_t kSameStatus = 1u << 0;
inline constexpr std::uint8_t kSameDiagnostics = 1u << 1;
inline constexpr std::uint8_t kSameSlots = 1u << 2;
inline constexpr std::uint8_t kSameSecurity = 1u << 3;

// Any decoded message.
struct Message {
  Kind kind = Kind::Hello;
  hal::Tick tick = 0;
  Hello hello;
  ::swarm::pil::TickInputs input;
  End end;
  Done done;
};

// --- encoding ----------------------------------------------------------------------------------

// Appends the fragments of one message to `out`.
void encode(const Hello& m, std::vector<PlantFrame>& out);
void encode(can::NodeId node, const ::swarm::pil::TickInputs& m, std::vector<PlantFrame>& out);
void encode(can::NodeId node, const End& m, std::vector<PlantFrame>& out);
void encode(can::NodeId node, const Done& m, std::vector<PlantFrame>& out);

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

// --- reassembly --------------------------------------------------------------------------------

// Collects the fragments of one sender's messages (one reassembler per sender and direction:
// fragments of one message arrive in order, the link never interleaves two messages of one
// sender). Malformed or out-of-order fragments drop the partial message and are counted.
class Reassembler {
 public:
  enum class Result : std::uint8_t { Incomplete, Complete, Rejected };

  Result add(const PlantFrame& frame);
  // After Complete: the decoded message.
  const Message& message() const { return message_; }
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t completed() const { return completed_; }
  const std::string& last_error() const { return last_error_; }

 private:
  Result reject(const char* why);

  std::vector<std::uint8_t> bytes_;
  std::uint32_t expected_len_ = 0;
  std::uint16_t next_index_ = 0;
  hal::Tick tick_ = 0;
  Kind kind_ = Kind::Hello;
  bool active_ = false;
  Message message_;
  std::uint64_t rejected_ = 0;
  std::uint64_t completed_ = 0;
  std::string last_error_;
};

// Decodes a complete message body (CRC already checked); false with `error` set.
bool decode_body(Kind kind, hal::Tick tick, std::span<const std::uint8_t> body, Message& out,
                 std::string& error);

}  // namespace swarm::sim::plant
