#pragma once
// Host side of the processor-in-the-loop runs (docs/MCU.md): recording one agent's HAL
// inputs and outputs from the lockstep simulation into a trace, reading traces and the
// image's result files, comparing them, and replaying a trace on the host through the same
// runner the image uses. The format itself: pil/include/pil/trace_format.hpp.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pil/byte_stream.hpp"
#include "pil/trace_format.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim::pil {

// --- byte streams on the host ------------------------------------------------------------------

class MemorySink final : public swarm::pil::ByteSink {
 public:
  bool write(const std::uint8_t* src, std::size_t n) override {
    bytes.insert(bytes.end(), src, src + n);
    return true;
  }
  std::vector<std::uint8_t> bytes;
};

class MemorySource final : public swarm::pil::ByteSource {
 public:
  explicit MemorySource(const std::vector<std::uint8_t>& bytes) : bytes_(bytes) {}
  std::size_t read_some(std::uint8_t* dst, std::size_t max) override;

 private:
  const std::vector<std::uint8_t>& bytes_;
  std::size_t pos_ = 0;
};

// A binary file; throws std::runtime_error when it cannot be opened.
class FileSink final : public swarm::pil::ByteSink {
 public:
  explicit FileSink(const std::string& path);
  ~FileSink();
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;
  bool write(const std::uint8_t* src, std::size_t n) override;
  bool close();  // false if anything failed

 private:
  std::FILE* f_ = nullptr;
  bool ok_ = true;
};

class FileSource final : public swarm::pil::ByteSource {
 public:
  explicit FileSource(const std::string& path);
  ~FileSource();
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  std::size_t read_some(std::uint8_t* dst, std::size_t max) override;

 private:
  std::FILE* f_ = nullptr;
};

// --- recording -------------------------------------------------------------------------------

// Captures one node's HAL traffic around each controller step. Call before_step() after
// Simulation::prepare_tick() and after_step() after step_controllers(), before finish_tick()
// (the bus takes transmitted frames off the queues there).
//
// Inputs come from the node's mailboxes before the step; the received frames are those the
// controller took from its port during the step (the oldest `rx_frames` counter delta of the
// queue); the sent frames are those the step added to the transmit queue (the queue keeps
// identifier order, first come first among equal identifiers, and frames of earlier ticks still
// waiting for arbitration stay in their relative order, so the new ones are what remains after
// taking the old ones out in order). Throws std::runtime_error if the counters disagree.
class TraceRecorder {
 public:
  // agent_index: 0-based node index (agent ID - 1). Writes the trace header at once.
  TraceRecorder(const Simulation& sim, std::size_t agent_index, swarm::pil::ByteSink& sink);
  TraceRecorder(const TraceRecorder&) = delete;
  TraceRecorder& operator=(const TraceRecorder&) = delete;

  void before_step(const Simulation& sim);
  void after_step(const Simulation& sim);
  // Flushes; false if the sink failed. Throws if fewer ticks were recorded than announced.
  bool finish();

  std::uint32_t ticks() const { return ticks_; }
  std::uint64_t rx_frames() const { return rx_total_; }
  std::uint64_t tx_frames() const { return tx_total_; }

 private:
  std::size_t index_;
  std::uint8_t buf_[8192];
  swarm::pil::Writer writer_;
  std::uint32_t announced_ = 0;
  std::uint32_t ticks_ = 0;
  std::unique_ptr<swarm::pil::TickInputs> in_;
  std::unique_ptr<swarm::pil::TickOutputs> out_;
  std::vector<can::WireFrame> tx_before_;
  std::uint32_t commands_before_ = 0;
  std::uint64_t rx_total_ = 0;
  std::uint64_t tx_total_ = 0;
};

// Runs a whole scenario in order (SimulationOptions default) and records the given agents
// (1-based IDs) into the sinks, one per agent. Returns the ticks run.
std::uint64_t record_scenario(const Scenario& scenario, const std::vector<std::uint8_t>& agent_ids,
                              const std::vector<swarm::pil::ByteSink*>& sinks);

// --- reading ---------------------------------------------------------------------------------

struct TraceFile {
  swarm::pil::TraceHeader header;
  fw::AgentConfig config;
  std::vector<hal::Tick> ticks;
  std::vector<swarm::pil::TickOutputs> outputs;  // the recorded controller's, per tick
  std::uint64_t rx_frames = 0;
};

struct ResultFile {
  swarm::pil::ResultHeader header;
  std::vector<hal::Tick> ticks;
  std::vector<swarm::pil::TickOutputs> outputs;
  std::vector<std::uint32_t> step_counts;
  swarm::pil::ResultTrailer trailer;
};

// Throw std::runtime_error naming the file and the byte offset of a format error.
TraceFile read_trace(swarm::pil::ByteSource& source, const std::string& name);
TraceFile read_trace_file(const std::string& path);
ResultFile read_result(swarm::pil::ByteSource& source, const std::string& name);
ResultFile read_result_file(const std::string& path);

// --- comparing -------------------------------------------------------------------------------

struct Difference {
  std::string field;  // "setpoint.vx_mps", "tx[1].data[3]", "tx_count", ...
  std::string expected;
  std::string actual;
};

// The first field that differs bit for bit, or nothing.
std::optional<Difference> first_difference(const swarm::pil::TickOutputs& expected,
                                           const swarm::pil::TickOutputs& actual);

struct Comparison {
  std::size_t compared = 0;
  std::size_t differing = 0;
  std::optional<std::size_t> first_index;  // record index of the first differing tick
  hal::Tick first_tick = 0;
  Difference first;
  std::string problem;  // set when the files do not even line up (agent, tick count, ticks)
  bool identical() const { return problem.empty() && differing == 0; }
};

Comparison compare(const TraceFile& trace, const ResultFile& result);
std::string describe(const Comparison& c);

// The modes the agent broadcast (AgentMotion frames among its outputs), run-length encoded:
// what part of the mission a trace covers.
struct ModeSpan {
  can::Mode mode = can::Mode::Standby;
  hal::Tick first = 0;
  hal::Tick last = 0;
};
std::vector<ModeSpan> mode_spans(const TraceFile& trace);
std::string describe(const std::vector<ModeSpan>& spans);
// True if `names` (mode names as in the DBC: "formation", "turn_back", ...) occur in this
// order among the spans (not necessarily adjacent). Unknown names never match.
bool has_sequence(const std::vector<ModeSpan>& spans, const std::vector<std::string>& names);

// --- replay on the host ----------------------------------------------------------------------

// Replays a trace through PilRunner exactly as the image does (step meter: 0 counts).
ResultFile replay_on_host(const std::vector<std::uint8_t>& trace_bytes);

}  // namespace swarm::sim::pil
