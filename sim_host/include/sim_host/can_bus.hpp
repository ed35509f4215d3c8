#pragma once
// The simulated CAN bus of the lockstep host.
//
// Lockstep contract (determinism by construction): during tick k every node's firmware step
// queues frames in its own hal::sim::SimCanPort; afterwards the host calls
// CanBus::transfer() for the window [window_start, window_end) of that tick. The bus then
// replays classic CAN: whenever it is idle it arbitrates between the heads of all transmit
// queues (lowest arbitration field wins, compared bit by bit as on the wire), and the winner
// occupies the bus for its exact stuffed length including the interframe space. A frame
// completing at t_end <= window_end is delivered to every other port in this window; one
// still on the wire at window_end is "in flight" and is delivered by the next transfer().
// So a frame queued at tick k reaches the other nodes no earlier than their step at k+1.
//
// Nothing depends on the order in which nodes queued their frames, on wall-clock time or on
// container iteration order: the result is a function of the queue contents alone.
#include <array>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "can_protocol/bus_timing.hpp"
#include "can_protocol/frame.hpp"
#include "hal/sim/sim_can_port.hpp"

namespace swarm::sim {

// --- the bitstream of one frame (ISO 11898-1 classic data frame) ------------------------------

// CRC-15/CAN (polynomial 0x4599, initial value 0) over a sequence of bits, one per element
// (0 or 1), first bit on the wire first.
std::uint16_t can_crc15(std::span<const std::uint8_t> bits);

// Exact number of bit times the frame occupies the bus: SOF, arbitration and control fields,
// data, CRC sequence with every stuff bit inserted, then CRC delimiter, ACK slot, ACK
// delimiter, 7-bit EOF and the 3-bit interframe space. The number of stuff bits goes to
// *stuff_bits when given. The identifier is masked to 11 or 29 bits; a DLC above 8 is sent
// as is and carries 8 data bytes, as ISO 11898-1 specifies.
std::uint32_t frame_bits(const can::Frame& frame, std::uint32_t* stuff_bits = nullptr);

// The same frame as the bus levels of its bit times, '0' dominant and '1' recessive, stuff
// bits included, the ACK slot as acknowledged by a receiver ('0'), interframe space last.
// size() == frame_bits(frame).
std::string frame_wire_bits(const can::Frame& frame);

// Duration of `bits` bit times in ns, rounded to the nearest ns (halves up).
std::uint64_t bits_to_ns(std::uint64_t bits, std::uint32_t bitrate_bps);

// A frame as the bus carries it: classic (frame_bits above) or CAN FD (fd_frame_bits.hpp,
// with the bit-rate switch: arbitration and the bits after the data phase at the nominal
// rate, ESI to the CRC delimiter at the data rate).
struct WireTiming {
  std::uint32_t bits = 0;        // every bit time, interframe space included
  std::uint32_t stuff_bits = 0;  // dynamic stuff bits among them
  std::uint64_t ns = 0;          // time on the bus
};
WireTiming wire_timing(const can::WireFrame& frame, std::uint32_t nominal_bps,
                       std::uint32_t data_bps);

// True when `a` wins arbitration against `b`: the first differing bit of the arbitration
// fields (identifier, RTR or SRR, IDE, extended identifier, RTR) is dominant in `a`. So a
// standard frame beats an extended frame with the same 11 leading identifier bits. Identical
// arbitration fields (same ID and format) are a tie: false both ways.
// A CAN FD frame's RRS sits where a classic data frame's RTR does (both dominant), so the rule
// is the same for both kinds.
bool wins_arbitration(const can::WireFrame& a, const can::WireFrame& b);

// --- the bus ----------------------------------------------------------------------------------

struct CanBusConfig {
  std::uint32_t bitrate_bps = can::kNominalBitrateBps;    // nominal (arbitration) rate
  std::size_t external_queue_capacity = 256;              // frames inject()ed but not yet sent
  std::uint32_t data_bitrate_bps = can::kDataBitrateBps;  // CAN FD data phase (BRS)
};

// Faults the bus model applies (sim_host/fault_injector.hpp implements them from the
// scenario). Without one the bus is ideal: every frame reaches every other node. Nodes are
// indices into the ports of transfer(); times are bus time in ns.
class BusFaults {
 public:
  virtual ~BusFaults() = default;
  // False while the node's transmitter is silent: its frames wait in its queue.
  virtual bool may_transmit(std::size_t node, std::uint64_t t_ns) = 0;
  // True, with the frame, while the node babbles and a babble frame is due at t_ns; it then
  // competes in arbitration ahead of the node's own queue. babbled() reports that one started.
  virtual bool babble(std::size_t node, std::uint64_t t_ns, can::Frame& frame) = 0;
  virtual void babbled(std::size_t node, std::uint64_t t_ns) = 0;
  // True when the node's transmission attempt starting at t_ns is destroyed by a bus error.
  virtual bool corrupted(std::size_t sender, std::uint64_t t_ns) = 0;
  // True when the receiver misses a frame of `sender` completed at t_ns (lost after its
  // controller: receive FIFO, driver, software; every other receiver still gets it).
  virtual bool lost(std::size_t receiver, std::size_t sender, std::uint64_t t_ns) = 0;
  // True while the node is held off the bus (bus-off imposed by the scenario).
  virtual bool forced_bus_off(std::size_t node, std::uint64_t t_ns) = 0;
  // The earliest time >= t_ns at which the node has a babble frame due (UINT64_MAX: none), so
  // that an otherwise idle bus starts it then rather than at the next window.
  virtual std::uint64_t next_babble_ns(std::size_t node, std::uint64_t t_ns) = 0;
  // How long after entering bus-off at t_ns the node's controller is restarted (SocketCAN's
  // restart-ms), 0 = never.
  virtual std::uint64_t restart_ns(std::size_t node, std::uint64_t t_ns) = 0;
};

// A node's fault confinement state (ISO 11898-1 section 12): transmit and receive error
// counters; error passive from 128, bus-off above 255.
struct NodeErrorState {
  std::uint32_t tec = 0;
  std::uint32_t rec = 0;
  bool bus_off = false;
  std::uint64_t bus_off_since_ns = 0;
  std::uint64_t recover_at_ns = 0;  // 0 = stays off (no restart)
  bool forced = false;              // held off by a bus_off fault
  std::uint64_t error_frames = 0;   // its transmissions destroyed
  std::uint64_t bus_off_entries = 0;
  bool error_passive() const { return !bus_off && (tec >= 128 || rec >= 128); }
};

// One stay of a node in bus-off (recorded for metrics.json's events).
struct BusOffEpisode {
  std::size_t node = 0;
  std::uint64_t from_ns = 0;
  std::uint64_t until_ns = 0;  // 0 while it lasts
  bool forced = false;         // imposed by a bus_off fault, not reached through errors
};

// Sender index of a frame that came in through CanBus::inject().
inline constexpr std::size_t kExternalSender = std::numeric_limits<std::size_t>::max();

// One frame as the bus completed it, in bus order: what the candump log records.
struct DeliveredFrame {
  can::WireFrame frame;
  std::size_t sender = 0;      // index into the ports of transfer(), or kExternalSender
  std::uint64_t t_end_ns = 0;  // end of its interframe space

  friend bool operator==(const DeliveredFrame&, const DeliveredFrame&) = default;
};

struct BusStats {
  std::uint64_t frames = 0;      // transmissions completed
  std::uint64_t bits = 0;        // their bit times, stuff bits and interframe space included
  std::uint64_t stuff_bits = 0;  // stuff bits among them
  std::uint64_t busy_ns = 0;     // time the bus was occupied inside the simulated windows
  std::uint64_t elapsed_ns = 0;  // total length of the simulated windows
  std::uint64_t windows = 0;     // transfer() calls
  double max_window_load = 0.0;  // highest busy fraction of one window
  double last_window_load = 0.0;
  // Longest time from the window start of the transfer() in which a frame was first seen
  // queued to the start of its transmission. The bus sees only the head of a port's queue, so
  // a node's frames are matched to the windows they appeared in first-in first-out: exact
  // unless a node's newer frame overtakes an older frame of the same node that is still
  // waiting, where the figure is a lower bound. Injected frames are tracked exactly.
  std::uint64_t max_queue_wait_ns = 0;
  std::array<std::uint64_t, 256> frames_by_type{};  // by can::type_code_of(id); standard IDs at 0
  // Sums of the ports' own counters as of the end of the last transfer().
  std::uint64_t tx_dropped = 0;
  std::uint64_t rx_dropped = 0;
  std::uint64_t external_frames = 0;   // inject() calls accepted
  std::uint64_t external_dropped = 0;  // inject() calls refused: external queue full
  // Faults (BusFaults): only ever non-zero with a fault model installed.
  std::uint64_t error_frames = 0;   // transmissions destroyed by a bus error
  std::uint64_t error_bits = 0;     // bit times they and their error frames took
  std::uint64_t fault_lost = 0;     // (frame, receiver) pairs a receiver missed
  std::uint64_t babble_frames = 0;  // frames a babbling node put on the bus

  // Busy fraction over all simulated windows.
  double load() const {
    return elapsed_ns == 0 ? 0.0 : static_cast<double>(busy_ns) / static_cast<double>(elapsed_ns);
  }
};

class CanBus {
 public:
  // Throws std::invalid_argument for a zero bitrate.
  explicit CanBus(CanBusConfig config);

  // Simulates the bus over [window_start_ns, window_end_ns). ports[i] is node i's port
  // (nullptr entries take no part); pass the same ports in the same order every call.
  // A frame may start only before window_end_ns. Completed frames are popped from their
  // sender, delivered to every other port (the sender does not receive its own frame) and
  // appended to `delivered`. Windows must not overlap or go backwards (std::invalid_argument).
  //
  // A frame that wins arbitration leaves its port's queue then: it is in the controller's
  // shift register, so a frame still in flight at window_end no longer counts in its
  // sender's tx_depth() during the next firmware step.
  void transfer(std::span<hal::sim::SimCanPort* const> ports, std::uint64_t window_start_ns,
                std::uint64_t window_end_ns, std::vector<DeliveredFrame>& delivered);

  // Queues a frame of an external node (e.g. a SocketCAN mirror). It competes in arbitration
  // like a port, from the next transfer() on; among identical arbitration fields the ports
  // go first. False (and counted) when the external queue is full.
  bool inject(const can::WireFrame& frame);

  // The same window with the receive side left to the caller, so that it can be spread over
  // threads (a receiver's port is touched only by its own delivery): every completed frame is
  // popped and appended to `delivered` as above, but reaches the receivers only through
  // deliver() below, which the caller must run for every receiver before the ports are read
  // again, and then finish_delivery(). Only without faults (a fault decides per receiver, in
  // bus order, whether a frame arrives): with faults installed this is transfer() itself.
  // Returns true when the delivery is left to the caller.
  bool transfer_deferred(std::span<hal::sim::SimCanPort* const> ports,
                         std::uint64_t window_start_ns, std::uint64_t window_end_ns,
                         std::vector<DeliveredFrame>& delivered);
  // Delivers delivered[from, end) to the port of receiver i, in bus order, exactly as
  // transfer() would have (not to the frame's sender, not to a nullptr port).
  static void deliver(std::span<hal::sim::SimCanPort* const> ports, std::size_t i,
                      const std::vector<DeliveredFrame>& delivered, std::size_t from);
  // After the deferred deliveries: the ports' drop counters summed into stats().
  void finish_delivery(std::span<hal::sim::SimCanPort* const> ports);

  // Installs the faults the bus applies from the next transfer() on (nullptr: none); the
  // caller keeps the object alive.
  void set_faults(BusFaults* faults) { faults_ = faults; }
  // Node i's error counters (all zero for a node that never saw an error).
  NodeErrorState error_state(std::size_t i) const {
    return i < errors_.size() ? errors_[i] : NodeErrorState{};
  }
  const std::vector<BusOffEpisode>& bus_off_episodes() const { return bus_off_; }

  // The stuffed length of every frame (wire_timing()) is most of the arbitration's work, and
  // transfer() runs on one thread. A caller that steps the nodes on several threads can time
  // the first frames of node i's transmit queue there, right after its step: transfer() then
  // finds them done. reserve_timing(n) makes room for nodes 0 .. n-1 first (on one thread);
  // time_queue(port, i) touches node i's entry alone. A frame's timing is a function of the
  // frame alone and looked up by the whole frame, so the bus does the same with or without.
  void reserve_timing(std::size_t nodes) { timings_.resize(nodes); }
  void time_queue(const hal::sim::SimCanPort& port, std::size_t i);

  const BusStats& stats() const { return stats_; }
  const CanBusConfig& config() const { return config_; }
  bool in_flight() const { return in_flight_.has_value(); }
  std::size_t external_depth() const { return external_.size(); }

 private:
  struct Batch {
    std::uint64_t seen_ns;
    std::size_t count;
  };
  // First in, first out, with room for a batch per queued frame (a batch holds at least one):
  // no allocation as the queues fill and drain.
  class BatchQueue {
   public:
    bool empty() const { return size_ == 0; }
    Batch& front() { return items_[head_]; }
    void push_back(Batch b) {
      if (size_ == items_.size()) throw std::logic_error("CanBus: more batches than queued frames");
      items_[(head_ + size_) % items_.size()] = b;
      ++size_;
    }
    void pop_front() {
      head_ = (head_ + 1) % items_.size();
      --size_;
    }

   private:
    std::array<Batch, hal::sim::kTxQueueCapacity> items_{};
    std::size_t head_ = 0;
    std::size_t size_ = 0;
  };
  struct PortState {
    hal::sim::SimCanPort* port = nullptr;
    BatchQueue batches;       // frames of the port's queue by the window they appeared in
    std::size_t tracked = 0;  // sum of batches[].count
  };
  struct ExternalEntry {
    can::WireFrame frame;
    std::optional<std::uint64_t> seen_ns;
  };
  struct InFlight {
    can::WireFrame frame;
    std::size_t sender;
    std::uint64_t start_ns;
    std::uint64_t end_ns;
    std::uint32_t bits;
    std::uint32_t stuff_bits;
    bool babble = false;     // a babbling node's frame: nothing leaves its queue
    bool corrupted = false;  // destroyed by a bus error: an error frame, no delivery
  };

  struct TimedFrame {
    can::WireFrame frame;
    WireTiming timing;
    bool valid = false;
  };
  static constexpr std::size_t kTimedPerNode = 4;
  struct NodeTimings {
    std::array<TimedFrame, kTimedPerNode> entry{};
    std::size_t next = 0;  // the entry replaced next
  };
  // time_queue()'s timing of the frame when it has one for this sender, else wire_timing().
  WireTiming timing_of(const can::WireFrame& frame, std::size_t sender) const;

  void track_new_frames(std::span<hal::sim::SimCanPort* const> ports, std::uint64_t window_start);
  void complete(const InFlight& f, std::span<hal::sim::SimCanPort* const> ports,
                std::vector<DeliveredFrame>& delivered);
  // Fault handling (only with faults_): bus-off state at time t, error counting.
  bool off_bus(std::size_t node, std::uint64_t t_ns);
  void count_error(const InFlight& f, std::span<hal::sim::SimCanPort* const> ports);

  CanBusConfig config_;
  std::vector<PortState> port_state_;
  std::deque<ExternalEntry> external_;  // kept in arbitration order, FIFO among equals
  std::optional<InFlight> in_flight_;
  std::uint64_t last_window_end_ = 0;
  BusStats stats_;
  BusFaults* faults_ = nullptr;
  bool defer_delivery_ = false;  // inside transfer_deferred()
  std::vector<NodeErrorState> errors_;
  std::vector<BusOffEpisode> bus_off_;
  std::vector<can::WireFrame> babble_;  // each node's babble frame of the current arbitration
  std::vector<NodeTimings> timings_;    // by node: time_queue()'s frames and their timing
  // A port's queue head in the fault-free arbitration heap of transfer(): the lowest
  // (arbitration key, node) wins, as the linear search's first best does.
  struct Contender {
    std::uint64_t key;
    std::size_t node;
    friend auto operator<=>(const Contender&, const Contender&) = default;
  };
  std::vector<Contender> contenders_;
};

}  // namespace swarm::sim
