#pragma once
// One tick of one controller as the HAL saw it, and its one byte codec: the record the
// processor-in-the-loop trace holds per tick (trace_format.hpp) and the hosted nodes' plant
// link carries as its Tick and Done messages (sim_host/plant_link.hpp). TickRunner
// (tick_runner.hpp) feeds a record's inputs to an AgentController and fills its outputs.
// Freestanding.
//
//   inputs   u32 tick (the clock during the step);
//            LocalizationFix: f32 x, y, vx, vy, heading, u8 valid;
//            RangeScan: f32 max_range, u8 valid, u16 beams (kRangeBeams), then the beams
//              run-length coded without loss (write_beams);
//            CanCounters before the step: u32 tx_frames, rx_frames, tx_dropped, rx_dropped,
//              bus_errors;
//            u8 tx_free: sends the port accepts in this step (free transmit mailboxes);
//            u16 rx_count, then rx_count frames: the frames waiting in the port's receive
//              queue, oldest first (a trace keeps those the controller took)
//   outputs  u16 rx_taken: frames the controller took from the port (receive() calls that
//              returned one);
//            u8 motion_commands (MotionCommand::command() calls in the step), then the last
//              MotionSetpoint commanded: f32 vx, vy, heading;
//            u16 tx_count, then tx_count frames: every frame the port accepted in the step,
//              in the order the transmit mailboxes present them to arbitration (identifier
//              order, first come first among equal identifiers);
//            u16 tx_refused: sends refused (no free mailbox)
//   frame    u32 identifier (bit 31 set = extended, bit 30 set = CAN FD), u8 length (classic:
//            the DLC, then 8 data bytes, all 8; CAN FD: 0..64 data bytes, then that many)
//   beams    tokens until kRangeBeams beams are told: u16 (0x8000 | n) then one f32 for a run
//            of n >= 3 bit-identical beams, or u16 n then n f32 (an open sky is one token)
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "can_protocol/frame.hpp"
#include "hal/can_port.hpp"
#include "hal/clock.hpp"
#include "hal/localization.hpp"
#include "hal/motion.hpp"
#include "hal/range_sensor.hpp"
#include "pil/byte_stream.hpp"

namespace swarm::pil {

// Per-step bounds of a record: the simulator's mailbox capacities (hal/sim), which a
// recorder must not exceed (sim_host/src/pil.cpp checks at compile time).
inline constexpr std::size_t kMaxRxFramesPerTick = 256;
inline constexpr std::size_t kMaxTxFramesPerTick = 32;
inline constexpr std::size_t kFrameBytes = 13;  // a classic frame; a CAN FD frame 5 + length

struct TickInputs {
  hal::Tick tick = 0;
  hal::LocalizationFix fix{};
  hal::RangeScan scan{};
  hal::CanCounters counters{};
  std::uint8_t tx_free = 0;
  std::uint16_t rx_count = 0;
  std::array<can::WireFrame, kMaxRxFramesPerTick> rx{};
};

struct TickOutputs {
  std::uint16_t rx_taken = 0;
  std::uint8_t motion_commands = 0;
  hal::MotionSetpoint setpoint{};
  std::uint16_t tx_count = 0;
  std::array<can::WireFrame, kMaxTxFramesPerTick> tx{};
  std::uint16_t tx_refused = 0;
};

void write_frame(Writer& w, const can::WireFrame& f);
bool read_frame(Reader& r, can::WireFrame& f);
void write_beams(Writer& w, std::span<const float> beams);
// Reads exactly beams.size() beams; false when the tokens are malformed or too short.
bool read_beams(Reader& r, std::span<float> beams);
void write_inputs(Writer& w, const TickInputs& in);
// False on a malformed record (counts beyond the bounds above, another beam count, bad flags).
bool read_inputs(Reader& r, TickInputs& in);
void write_outputs(Writer& w, const TickOutputs& out);
bool read_outputs(Reader& r, TickOutputs& out);

// Bitwise equality (floats by their bit patterns, frames by all 8 data bytes, only the
// first tx_count frames).
bool same_outputs(const TickOutputs& a, const TickOutputs& b);

}  // namespace swarm::pil
