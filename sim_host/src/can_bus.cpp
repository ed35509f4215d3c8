#include "sim_host/can_bus.hpp"

#include <algorithm>
#include <functional>
#include <stdexcept>

#include "can_protocol/identifier.hpp"
#include "sim_host/fd_frame_bits.hpp"

namespace swarm::sim {

namespace {

constexpr std::uint32_t kStandardIdMask = (1u << 11) - 1u;
constexpr std::uint32_t kExtendedIdMask = (1u << 29) - 1u;

// Bits after the CRC sequence that are never stuffed: CRC delimiter, ACK slot, ACK delimiter,
// end of frame, interframe space.
constexpr char kTrailer[] = "1011111111111";
constexpr std::uint32_t kTrailerBits = sizeof(kTrailer) - 1;
static_assert(kTrailerBits == 13);

// Fixed-capacity bit sequence: the longest unstuffed stream (extended ID, 8 bytes) is
// 54 + 64 = 118 bits, the longest stuffed one 118 + 29 = 147.
class Bits {
 public:
  void push(std::uint32_t value, std::uint32_t count) {
    for (std::uint32_t i = count; i-- > 0;)
      bits_[size_++] = static_cast<std::uint8_t>((value >> i) & 1u);
  }
  std::span<const std::uint8_t> view() const { return {bits_.data(), size_}; }
  std::size_t size() const { return size_; }

 private:
  std::array<std::uint8_t, 160> bits_{};
  std::size_t size_ = 0;
};

template <typename F>
std::uint32_t masked_id(const F& f) {
  return f.id & (f.extended ? kExtendedIdMask : kStandardIdMask);
}

std::uint32_t data_bytes(const can::Frame& f) {
  return std::min<std::uint32_t>(f.dlc, can::kMaxDlc);
}

// SOF .. CRC sequence, unstuffed.
Bits stuffable_bits(const can::Frame& f) {
  Bits b;
  const std::uint32_t id = masked_id(f);
  b.push(0, 1);  // SOF
  if (f.extended) {
    b.push(id >> 18, 11);       // base identifier
    b.push(1, 1);               // SRR, recessive
    b.push(1, 1);               // IDE, recessive: extended format
    b.push(id & 0x3FFFFu, 18);  // identifier extension
    b.push(0, 1);               // RTR, dominant: data frame
    b.push(0, 2);               // r1, r0
  } else {
    b.push(id, 11);
    b.push(0, 1);  // RTR, dominant: data frame
    b.push(0, 1);  // IDE, dominant: standard format
    b.push(0, 1);  // r0
  }
  b.push(f.dlc & 0xFu, 4);
  for (std::uint32_t i = 0; i < data_bytes(f); ++i) b.push(f.data[i], 8);
  b.push(can_crc15(b.view()), 15);
  return b;
}

// Walks the stuffed stream: calls emit(bit) for every bit on the wire, returns the stuff count.
template <typename Emit>
std::uint32_t stuff(std::span<const std::uint8_t> bits, Emit&& emit) {
  std::uint32_t stuffed = 0;
  std::uint8_t run_value = 2;  // none yet
  std::uint32_t run_length = 0;
  for (const std::uint8_t bit : bits) {
    emit(bit);
    if (bit == run_value) {
      ++run_length;
    } else {
      run_value = bit;
      run_length = 1;
    }
    if (run_length == 5) {  // five equal bits: a complementary one follows, and starts a run
      run_value = static_cast<std::uint8_t>(bit ^ 1u);
      run_length = 1;
      emit(run_value);
      ++stuffed;
    }
  }
  return stuffed;
}

// The same stream as stuffable_bits(), packed into one integer, first bit highest: what the
// bus model needs for every frame it carries (frame_bits()), without a byte per bit.
// frame_wire_bits() keeps the bit-by-bit form, and the tests compare the two.
__extension__ typedef unsigned __int128 Packed;

struct PackedBits {
  Packed value = 0;
  std::uint32_t size = 0;
  void push(std::uint32_t v, std::uint32_t count) {
    value = (value << count) | (v & ((std::uint64_t{1} << count) - 1u));
    size += count;
  }
};

// CRC-15/CAN eight bits at a time: entry b is the register after feeding byte b, first bit
// highest, into a zero register; the same polynomial as can_crc15().
constexpr std::array<std::uint16_t, 256> make_crc15_table() {
  std::array<std::uint16_t, 256> table{};
  for (std::uint32_t b = 0; b < 256; ++b) {
    std::uint32_t crc = b << 7;
    for (int k = 0; k < 8; ++k) {
      crc = (crc & 0x4000u) != 0 ? ((crc << 1) ^ 0x4599u) : (crc << 1);
      crc &= 0x7FFFu;
    }
    table[b] = static_cast<std::uint16_t>(crc);
  }
  return table;
}
constexpr std::array<std::uint16_t, 256> kCrc15Table = make_crc15_table();

std::uint32_t crc15_packed(const PackedBits& b) {
  std::uint32_t crc = 0;
  std::uint32_t left = b.size;
  for (; left % 8 != 0; --left) {  // the leading bits one by one, then whole bytes
    const auto bit = static_cast<std::uint32_t>(b.value >> (left - 1)) & 1u;
    const std::uint32_t next = bit ^ ((crc >> 14) & 1u);
    crc = (crc << 1) & 0x7FFFu;
    if (next != 0) crc ^= 0x4599u;
  }
  for (; left > 0; left -= 8) {
    const auto byte = static_cast<std::uint32_t>(b.value >> (left - 8)) & 0xFFu;
    crc = ((crc << 8) & 0x7FFFu) ^ kCrc15Table[((crc >> 7) ^ byte) & 0xFFu];
  }
  return crc;
}

PackedBits stuffable_packed(const can::Frame& f) {
  PackedBits b;
  const std::uint32_t id = masked_id(f);
  if (f.extended) {  // SOF, base ID, SRR, IDE, ID extension, RTR, r1, r0 (see stuffable_bits)
    b.push(0, 1);
    b.push(id >> 18, 11);
    b.push(0b11, 2);
    b.push(id & 0x3FFFFu, 18);
    b.push(0, 3);
  } else {  // SOF, ID, RTR, IDE, r0
    b.push(id, 12);
    b.push(0, 3);
  }
  b.push(f.dlc & 0xFu, 4);
  for (std::uint32_t i = 0; i < data_bytes(f); ++i) b.push(f.data[i], 8);
  b.push(crc15_packed(b), 15);
  return b;
}

// stuff() counting only, on the packed stream, eight bits per step: the stuffing state is the
// value and length of the current run (none yet, or 1 to 4 equal bits: a fifth is followed
// by a stuff bit that starts a new run), and a table gives, for each state and byte, the
// state after it and the stuff bits inserted inside it, exactly as the bit loop would.
struct StuffState {
  std::uint8_t run_value = 2;  // 2: none yet
  std::uint8_t run_length = 0;
};

constexpr std::uint32_t stuff_step(StuffState& st, std::uint32_t bit) {
  if (bit == st.run_value) {
    ++st.run_length;
  } else {
    st.run_value = static_cast<std::uint8_t>(bit);
    st.run_length = 1;
  }
  if (st.run_length == 5) {
    st.run_value = static_cast<std::uint8_t>(bit ^ 1u);
    st.run_length = 1;
    return 1;
  }
  return 0;
}

constexpr std::size_t kStuffStates = 15;  // run_value (0, 1, 2) x run_length (0 .. 4)
constexpr std::size_t state_index(StuffState st) {
  return st.run_value * 5u + st.run_length;
}

struct StuffEntry {
  std::uint8_t next = 0;     // state index after the byte
  std::uint8_t stuffed = 0;  // stuff bits inserted
};

constexpr std::array<std::array<StuffEntry, 256>, kStuffStates> make_stuff_table() {
  std::array<std::array<StuffEntry, 256>, kStuffStates> table{};
  for (std::uint8_t v = 0; v < 3; ++v) {
    for (std::uint8_t len = 0; len < 5; ++len) {
      for (std::uint32_t byte = 0; byte < 256; ++byte) {
        StuffState st{v, len};
        std::uint32_t stuffed = 0;
        for (int k = 7; k >= 0; --k) stuffed += stuff_step(st, (byte >> k) & 1u);
        table[state_index({v, len})][byte] = {static_cast<std::uint8_t>(state_index(st)),
                                              static_cast<std::uint8_t>(stuffed)};
      }
    }
  }
  return table;
}
constexpr auto kStuffTable = make_stuff_table();

std::uint32_t stuff_count(const PackedBits& b) {
  StuffState st;
  std::uint32_t stuffed = 0;
  std::uint32_t left = b.size;
  for (; left % 8 != 0; --left) {
    stuffed += stuff_step(st, static_cast<std::uint32_t>(b.value >> (left - 1)) & 1u);
  }
  std::size_t state = state_index(st);
  for (; left > 0; left -= 8) {
    const StuffEntry e =
        kStuffTable[state][static_cast<std::uint32_t>(b.value >> (left - 8)) & 0xFFu];
    stuffed += e.stuffed;
    state = e.next;
  }
  return stuffed;
}

// The first 13 bits of the arbitration field, the same place in both formats: ID[10:0] (or
// ID[28:18]), then RTR (or SRR) and IDE. Dominant is 0, so of two differing fields the
// numerically lower wins; a standard frame has 0 0 where an extended one has 1 1.
std::uint32_t arbitration_head(const can::WireFrame& f) {
  const std::uint32_t id = masked_id(f);
  return f.extended ? (((id >> 18) << 2) | 0b11u) : (id << 2);
}

// The arbitration order as one number: of two frames, the one with the lower key wins
// (wins_arbitration()), equal keys tie. The head's 13 bits first, then an extended frame's
// ID[17:0] (equal heads mean the same format; a standard frame has nothing after its head).
std::uint64_t arbitration_key(const can::WireFrame& f) {
  const std::uint64_t head = arbitration_head(f);
  return (head << 18) | (f.extended ? (masked_id(f) & 0x3FFFFu) : 0u);
}

}  // namespace

std::uint16_t can_crc15(std::span<const std::uint8_t> bits) {
  std::uint32_t crc = 0;
  for (const std::uint8_t bit : bits) {
    const std::uint32_t next = (bit & 1u) ^ ((crc >> 14) & 1u);
    crc = (crc << 1) & 0x7FFFu;
    if (next != 0) crc ^= 0x4599u;
  }
  return static_cast<std::uint16_t>(crc);
}

std::uint32_t frame_bits(const can::Frame& frame, std::uint32_t* stuff_bits) {
  const PackedBits b = stuffable_packed(frame);
  const std::uint32_t stuffed = stuff_count(b);
  if (stuff_bits != nullptr) *stuff_bits = stuffed;
  return b.size + stuffed + kTrailerBits;
}

std::string frame_wire_bits(const can::Frame& frame) {
  const Bits b = stuffable_bits(frame);
  std::string out;
  out.reserve(b.size() + 32 + kTrailerBits);
  stuff(b.view(), [&out](std::uint8_t bit) { out.push_back(bit != 0 ? '1' : '0'); });
  out += kTrailer;
  return out;
}

std::uint64_t bits_to_ns(std::uint64_t bits, std::uint32_t bitrate_bps) {
  return (bits * 1'000'000'000ull + bitrate_bps / 2) / bitrate_bps;
}

WireTiming wire_timing(const can::WireFrame& frame, std::uint32_t nominal_bps,
                       std::uint32_t data_bps) {
  WireTiming t;
  if (!frame.fd) {
    t.bits = frame_bits(frame.classic(), &t.stuff_bits);
    t.ns = bits_to_ns(t.bits, nominal_bps);
    return t;
  }
  const FdBits b = fd_frame_bits(frame.id, frame.extended, std::span(frame.data.data(), frame.len),
                                 /*brs=*/true);
  t.bits = b.total;
  t.stuff_bits = b.stuff;
  t.ns = bits_to_ns(b.arbitration + b.after_data, nominal_bps) + bits_to_ns(b.data_phase, data_bps);
  return t;
}

bool wins_arbitration(const can::WireFrame& a, const can::WireFrame& b) {
  const std::uint32_t x = arbitration_head(a);
  const std::uint32_t y = arbitration_head(b);
  if (x != y) return x < y;
  // Equal heads mean the same format (IDE differs otherwise) and the same leading ID bits:
  // a standard pair ties; an extended pair goes on with ID[17:0] (RTR is 0 in both).
  if (!a.extended) return false;
  return (masked_id(a) & 0x3FFFFu) < (masked_id(b) & 0x3FFFFu);
}

CanBus::CanBus(CanBusConfig config) : config_(config) {
  if (config_.bitrate_bps == 0 || config_.data_bitrate_bps == 0) {
    throw std::invalid_argument("CanBus: bitrate must be positive");
  }
}

void CanBus::time_queue(const hal::sim::SimCanPort& port, std::size_t i) {
  if (i >= timings_.size()) return;
  NodeTimings& t = timings_[i];
  for (std::size_t k = 0; k < port.tx_depth() && k < kTimedPerNode; ++k) {
    const can::WireFrame& f = port.tx_frame(k);
    bool known = false;
    for (const TimedFrame& e : t.entry) known = known || (e.valid && e.frame == f);
    if (known) continue;
    t.entry[t.next] = {f, wire_timing(f, config_.bitrate_bps, config_.data_bitrate_bps), true};
    t.next = (t.next + 1) % kTimedPerNode;
  }
}

WireTiming CanBus::timing_of(const can::WireFrame& frame, std::size_t sender) const {
  if (sender < timings_.size()) {
    for (const TimedFrame& e : timings_[sender].entry) {
      if (e.valid && e.frame == frame) return e.timing;
    }
  }
  return wire_timing(frame, config_.bitrate_bps, config_.data_bitrate_bps);
}

bool CanBus::inject(const can::WireFrame& frame) {
  if (external_.size() >= config_.external_queue_capacity) {
    ++stats_.external_dropped;
    return false;
  }
  // After every queued frame that this one does not beat: FIFO among equals.
  auto pos = std::find_if(external_.begin(), external_.end(), [&frame](const ExternalEntry& e) {
    return wins_arbitration(frame, e.frame);
  });
  external_.insert(pos, ExternalEntry{frame, std::nullopt});
  ++stats_.external_frames;
  return true;
}

void CanBus::track_new_frames(std::span<hal::sim::SimCanPort* const> ports,
                              std::uint64_t window_start) {
  if (port_state_.size() < ports.size()) port_state_.resize(ports.size());
  for (std::size_t i = 0; i < ports.size(); ++i) {
    PortState& s = port_state_[i];
    if (s.port != ports[i]) s = PortState{ports[i], {}, 0};
    if (s.port == nullptr) continue;
    const std::size_t depth = s.port->tx_depth();
    if (depth > s.tracked) {
      s.batches.push_back(Batch{window_start, depth - s.tracked});
      s.tracked = depth;
    }
    while (s.tracked > depth) {  // someone else drained the queue: forget the oldest
      Batch& front = s.batches.front();
      const std::size_t n = std::min(front.count, s.tracked - depth);
      front.count -= n;
      s.tracked -= n;
      if (front.count == 0) s.batches.pop_front();
    }
  }
  for (ExternalEntry& e : external_) {
    if (!e.seen_ns) e.seen_ns = window_start;
  }
}

bool CanBus::off_bus(std::size_t node, std::uint64_t t_ns) {
  if (errors_.size() <= node) errors_.resize(node + 1);
  NodeErrorState& e = errors_[node];
  const bool forced = faults_->forced_bus_off(node, t_ns);
  if (forced && !e.forced) {
    if (e.bus_off && !bus_off_.empty()) {  // already off through errors: the fault takes over
      for (BusOffEpisode& ep : bus_off_) {
        if (ep.node == node && ep.until_ns == 0) ep.until_ns = t_ns;
      }
    }
    e.forced = true;
    e.bus_off = true;
    e.bus_off_since_ns = t_ns;
    ++e.bus_off_entries;
    bus_off_.push_back(BusOffEpisode{node, t_ns, 0, true});
  }
  const bool restart = e.bus_off && !e.forced && e.recover_at_ns != 0 && t_ns >= e.recover_at_ns;
  if ((e.forced && !forced) || restart) {
    for (BusOffEpisode& ep : bus_off_) {
      if (ep.node == node && ep.until_ns == 0) ep.until_ns = restart ? e.recover_at_ns : t_ns;
    }
    e.forced = false;
    e.bus_off = false;
    e.tec = 0;
    e.rec = 0;
    e.recover_at_ns = 0;
  }
  return e.bus_off;
}

void CanBus::count_error(const InFlight& f, std::span<hal::sim::SimCanPort* const> ports) {
  // ISO 11898-1 fault confinement: the transmitter's TEC rises by 8, every receiver's REC by
  // 1; each node's controller sees the error frame.
  ++stats_.error_frames;
  stats_.error_bits += f.bits;
  if (errors_.size() < ports.size()) errors_.resize(ports.size());
  for (std::size_t i = 0; i < ports.size(); ++i) {
    if (ports[i] == nullptr || errors_[i].bus_off) continue;
    ports[i]->count_bus_error();
    if (i != f.sender && errors_[i].rec < 255) ++errors_[i].rec;
  }
  NodeErrorState& e = errors_[f.sender];
  ++e.error_frames;
  e.tec += 8;
  if (e.tec > 255 && !e.bus_off) {
    e.bus_off = true;
    e.bus_off_since_ns = f.end_ns;
    ++e.bus_off_entries;
    // The controller restarts after the driver's delay and 128 occurrences of 11 recessive
    // bits (ISO 11898-1), here taken as the bus being idle that long.
    const std::uint64_t delay = faults_->restart_ns(f.sender, f.end_ns);
    e.recover_at_ns =
        delay == 0 ? 0 : f.end_ns + delay + bits_to_ns(128u * 11u, config_.bitrate_bps);
    bus_off_.push_back(BusOffEpisode{f.sender, f.end_ns, 0, false});
  }
}

void CanBus::complete(const InFlight& f, std::span<hal::sim::SimCanPort* const> ports,
                      std::vector<DeliveredFrame>& delivered) {
  if (faults_ != nullptr) {
    if (f.corrupted) {
      count_error(f, ports);
      return;
    }
    if (errors_.size() < ports.size()) errors_.resize(ports.size());
    if (f.sender < errors_.size() && errors_[f.sender].tec > 0) --errors_[f.sender].tec;
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (i == f.sender || ports[i] == nullptr || off_bus(i, f.end_ns)) continue;
      NodeErrorState& e = errors_[i];
      if (e.rec > 127) {
        e.rec = 119;
      } else if (e.rec > 0) {
        --e.rec;
      }
      if (faults_->lost(i, f.sender, f.end_ns)) {
        ++stats_.fault_lost;
        continue;
      }
      ports[i]->deliver(f.frame);
    }
    if (f.babble) ++stats_.babble_frames;
  } else if (!defer_delivery_) {
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (i != f.sender && ports[i] != nullptr) ports[i]->deliver(f.frame);
    }
  }
  delivered.push_back(DeliveredFrame{f.frame, f.sender, f.end_ns});
  ++stats_.frames;
  stats_.bits += f.bits;
  stats_.stuff_bits += f.stuff_bits;
  ++stats_.frames_by_type[can::type_code_of(f.frame.id)];
}

void CanBus::transfer(std::span<hal::sim::SimCanPort* const> ports, std::uint64_t window_start_ns,
                      std::uint64_t window_end_ns, std::vector<DeliveredFrame>& delivered) {
  if (window_end_ns < window_start_ns) {
    throw std::invalid_argument("CanBus::transfer: window ends before it starts");
  }
  if (window_start_ns < last_window_end_) {
    throw std::invalid_argument("CanBus::transfer: window overlaps the previous one");
  }
  last_window_end_ = window_end_ns;
  track_new_frames(ports, window_start_ns);
  if (faults_ != nullptr) {  // bus-off entered or left since the last window, on time
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (ports[i] != nullptr) off_bus(i, window_start_ns);
    }
  }

  std::uint64_t busy = 0;
  std::uint64_t t = window_start_ns;

  // The frame left on the wire by the previous window.
  if (in_flight_) {
    const InFlight f = *in_flight_;
    if (f.end_ns > window_start_ns) busy += std::min(f.end_ns, window_end_ns) - window_start_ns;
    if (f.end_ns > window_end_ns) {
      t = window_end_ns;  // still on the wire: nothing else can start in this window
    } else {
      in_flight_.reset();
      complete(f, ports, delivered);
      t = std::max(t, f.end_ns);
    }
  }

  // Without faults every port with a queued frame contends until its queue is empty, and only
  // the winner's head changes: the heads are kept in a heap ordered as the loop below orders
  // them (arbitration, then the lower index), so a frame costs O(log N) instead of O(N).
  const bool ideal = faults_ == nullptr;
  if (ideal) {
    contenders_.clear();
    for (std::size_t i = 0; i < ports.size(); ++i) {
      if (ports[i] != nullptr && ports[i]->tx_pending())
        contenders_.push_back({arbitration_key(ports[i]->tx_head()), i});
    }
    std::make_heap(contenders_.begin(), contenders_.end(), std::greater<>{});
  }

  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max() - 1;
  while (!in_flight_ && t < window_end_ns) {
    // Arbitration between the heads of all queues; index order breaks ties, external last.
    std::size_t winner = kNone;
    const can::WireFrame* best = nullptr;
    bool babble = false;
    if (faults_ != nullptr && babble_.size() < ports.size()) babble_.resize(ports.size());
    if (ideal && !contenders_.empty()) {
      winner = contenders_.front().node;
      best = &ports[winner]->tx_head();
    }
    for (std::size_t i = 0; !ideal && i < ports.size(); ++i) {
      if (ports[i] == nullptr) continue;
      if (faults_ != nullptr) {
        if (off_bus(i, t) || !faults_->may_transmit(i, t)) continue;
        // A babbling node's flood frame is always ready first, ahead of its own queue.
        can::Frame flood;
        if (faults_->babble(i, t, flood) && (babble_[i] = flood, true) &&
            (!ports[i]->tx_pending() || !wins_arbitration(ports[i]->tx_head(), babble_[i]))) {
          if (best == nullptr || wins_arbitration(babble_[i], *best)) {
            best = &babble_[i];
            winner = i;
            babble = true;
          }
          continue;
        }
      }
      if (!ports[i]->tx_pending()) continue;
      const can::WireFrame& head = ports[i]->tx_head();
      if (best == nullptr || wins_arbitration(head, *best)) {
        best = &head;
        winner = i;
        babble = false;
      }
    }
    if (!external_.empty() &&
        (best == nullptr || wins_arbitration(external_.front().frame, *best))) {
      best = &external_.front().frame;
      winner = kExternalSender;
      babble = false;
    }
    if (best == nullptr) {
      if (faults_ != nullptr) {  // a babble frame due later in the window starts then
        std::uint64_t next = std::numeric_limits<std::uint64_t>::max();
        for (std::size_t i = 0; i < ports.size(); ++i) {
          if (ports[i] != nullptr) next = std::min(next, faults_->next_babble_ns(i, t));
        }
        if (next > t && next < window_end_ns) {
          t = next;
          continue;
        }
      }
      break;  // idle until the next window
    }

    InFlight f{*best, winner, t, 0, 0, 0};
    const WireTiming timing = timing_of(f.frame, winner);
    f.bits = timing.bits;
    f.stuff_bits = timing.stuff_bits;
    std::uint64_t on_wire_ns = timing.ns;
    if (faults_ != nullptr && winner != kExternalSender) {
      f.babble = babble;
      if (babble) faults_->babbled(winner, t);
      f.corrupted = faults_->corrupted(winner, t);
      // Detected at the end of the CRC field at the latest (a CRC or ACK error): the frame up
      // to its ACK delimiter, a 6-bit error flag, the 8-bit error delimiter, the interframe
      // space. The frame stays queued: the controller sends it again.
      if (f.corrupted) {
        f.bits = f.bits - 10u + 6u + 8u + 3u;
        on_wire_ns = on_wire_ns - bits_to_ns(10u, config_.bitrate_bps) +
                     bits_to_ns(6u + 8u + 3u, config_.bitrate_bps);
      }
    }
    if (!f.frame.fd) on_wire_ns = bits_to_ns(f.bits, config_.bitrate_bps);  // one rate throughout
    f.end_ns = t + on_wire_ns;

    std::uint64_t pending_since = window_start_ns;
    if (f.babble || f.corrupted) {
      pending_since = t;  // nothing leaves the sender's queue
    } else if (winner == kExternalSender) {
      pending_since = external_.front().seen_ns.value_or(window_start_ns);
      external_.pop_front();
    } else {
      PortState& s = port_state_[winner];
      if (!s.batches.empty()) {
        pending_since = s.batches.front().seen_ns;
        if (--s.batches.front().count == 0) s.batches.pop_front();
        --s.tracked;
      }
      ports[winner]->pop_tx_head();
      if (ideal) {
        std::pop_heap(contenders_.begin(), contenders_.end(), std::greater<>{});
        contenders_.pop_back();
        if (ports[winner]->tx_pending()) {
          contenders_.push_back({arbitration_key(ports[winner]->tx_head()), winner});
          std::push_heap(contenders_.begin(), contenders_.end(), std::greater<>{});
        }
      }
    }
    stats_.max_queue_wait_ns = std::max(stats_.max_queue_wait_ns, t - pending_since);

    busy += std::min(f.end_ns, window_end_ns) - t;
    if (f.end_ns <= window_end_ns) {
      complete(f, ports, delivered);
      t = f.end_ns;
    } else {
      in_flight_ = f;
    }
  }

  const std::uint64_t length = window_end_ns - window_start_ns;
  stats_.busy_ns += busy;
  stats_.elapsed_ns += length;
  ++stats_.windows;
  stats_.last_window_load =
      length == 0 ? 0.0 : static_cast<double>(busy) / static_cast<double>(length);
  stats_.max_window_load = std::max(stats_.max_window_load, stats_.last_window_load);
  finish_delivery(ports);
}

bool CanBus::transfer_deferred(std::span<hal::sim::SimCanPort* const> ports,
                               std::uint64_t window_start_ns, std::uint64_t window_end_ns,
                               std::vector<DeliveredFrame>& delivered) {
  defer_delivery_ = faults_ == nullptr;
  try {
    transfer(ports, window_start_ns, window_end_ns, delivered);
  } catch (...) {
    defer_delivery_ = false;
    throw;
  }
  const bool deferred = defer_delivery_;
  defer_delivery_ = false;
  return deferred;
}

void CanBus::deliver(std::span<hal::sim::SimCanPort* const> ports, std::size_t i,
                     const std::vector<DeliveredFrame>& delivered, std::size_t from) {
  hal::sim::SimCanPort* const port = ports[i];
  if (port == nullptr) return;
  for (std::size_t k = from; k < delivered.size(); ++k) {
    if (delivered[k].sender != i) port->deliver(delivered[k].frame);
  }
}

void CanBus::finish_delivery(std::span<hal::sim::SimCanPort* const> ports) {
  stats_.tx_dropped = 0;
  stats_.rx_dropped = 0;
  for (hal::sim::SimCanPort* p : ports) {
    if (p == nullptr) continue;
    const hal::CanCounters c = p->counters();
    stats_.tx_dropped += c.tx_dropped;
    stats_.rx_dropped += c.rx_dropped;
  }
}

}  // namespace swarm::sim
