#pragma once
// The processor-in-the-loop trace format: the one definition, used by the host recorder
// (swarm_pil_record), the host replay test, the Cortex-M image (swarm_fw_pil.elf) and the
// comparison tool (swarm_pil_check). Freestanding.
//
// Two files, both little-endian, every value written field by field (byte_stream.hpp):
//
// TRACE (host -> target): what one agent's controller saw and did, tick by tick.
//   header   magic "SWPILTRC", u16 version, u32 tick_period_us, u32 tick_count, u16 range
//            beams (kRangeBeams), u8 the recorder's SWARM_MAX_AGENTS, then the agent's
//            AgentConfig block (agent_config_codec.hpp: its own version and length, the
//            fields one by one).
//   tick_count records, each the tick record of tick_record.hpp (inputs, then outputs), as
//            the recorder saw it: the received frames are those the controller took during
//            the step (rx_count == rx_taken).
//
// RESULT (target -> host): what the image's controller did with the same inputs.
//   header   magic "SWPILRES", u16 version, u8 agent id, u64 digest of the AgentConfig block
//            the image built its controller from (agent_config_digest()), u32 tick_count and
//            u32 tick_period_us (of the trace), u32 meter_hz (rate of the step meter's counts:
//            the processor clock on the image).
//   one record per tick replayed (tick_count unless the run stopped early): u32 tick,
//            outputs (as above), u32 step_counts (meter counts spent in AgentController::step()).
//   trailer  u32 ticks replayed, u32 max step_counts, u32 stack bytes used (0: not measured),
//            u32 ticks whose outputs differ from the trace's (the image's own check; the host
//            compares independently), u32 first such tick, u8 status (RunStatus).
#include <array>
#include <cstdint>

#include "firmware/agent_config.hpp"
#include "hal/clock.hpp"
#include "hal/range_sensor.hpp"
#include "pil/agent_config_codec.hpp"
#include "pil/byte_stream.hpp"
#include "pil/tick_record.hpp"

namespace swarm::pil {

inline constexpr std::array<std::uint8_t, 8> kTraceMagic = {'S', 'W', 'P', 'I', 'L', 'T', 'R', 'C'};
inline constexpr std::array<std::uint8_t, 8> kResultMagic = {'S', 'W', 'P', 'I',
                                                             'L', 'R', 'E', 'S'};
// 5: AgentConfig carries the V slot reference (VShape::reference) and the [firmware]
//    tuning parameters (4 had one or the other, on two branches).
// 6: the AgentConfig block of agent_config_codec.hpp (the one serialisation, with its own
//    version), the result header names the digest of the block the image flew.
// 7: the tick record of tick_record.hpp, the hosted nodes' plant link's too (13-byte frames,
//    run-length coded beams, the frames the controller took among the outputs).
inline constexpr std::uint16_t kFormatVersion = 8;  // 8: frames may be CAN FD (tick_record.hpp)

struct TraceHeader {
  std::uint32_t tick_period_us = 0;
  std::uint32_t tick_count = 0;
  std::uint16_t range_beams = static_cast<std::uint16_t>(hal::kRangeBeams);
  std::uint8_t host_max_agents = 0;
};

enum class RunStatus : std::uint8_t {
  Ok = 0,
  BadTrace = 1,          // trace file unreadable, truncated, or not this format or version
  UnsupportedTrace = 2,  // valid, but beyond this build (beams, agents, waypoints)
  WriteFailed = 3,       // result file could not be written
};

struct ResultHeader {
  std::uint8_t agent_id = 0;
  std::uint64_t config_digest = 0;
  std::uint32_t tick_count = 0;
  std::uint32_t tick_period_us = 0;
  std::uint32_t meter_hz = 0;
};

struct ResultTrailer {
  std::uint32_t ticks = 0;
  std::uint32_t max_step_counts = 0;
  std::uint32_t stack_used_bytes = 0;
  std::uint32_t mismatched_ticks = 0;
  std::uint32_t first_mismatch_tick = 0;
  RunStatus status = RunStatus::Ok;
};

// --- trace -----------------------------------------------------------------------------------
void write_trace_header(Writer& w, const TraceHeader& h, const fw::AgentConfig& c);
// Reads and checks magic and version; false on any format error. Checks against this build's
// capacities (beams, agents) are the caller's: see supported().
bool read_trace_header(Reader& r, TraceHeader& h, fw::AgentConfig& c);
bool supported(const TraceHeader& h, const fw::AgentConfig& c);

// --- result ----------------------------------------------------------------------------------
void write_result_header(Writer& w, const ResultHeader& h);
bool read_result_header(Reader& r, ResultHeader& h);
void write_result_record(Writer& w, hal::Tick tick, const TickOutputs& out,
                         std::uint32_t step_counts);
bool read_result_record(Reader& r, hal::Tick& tick, TickOutputs& out, std::uint32_t& step_counts);
void write_result_trailer(Writer& w, const ResultTrailer& t);
bool read_result_trailer(Reader& r, ResultTrailer& t);

}  // namespace swarm::pil
