#pragma once
// SocketCAN backend of hal::CanPort (host only: Linux, a hosted C++ library).
//
// One raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to a named interface, non-blocking.
// Kernel acceptance filters keep foreign traffic out of the process; error frames are
// received (CAN_RAW_ERR_FILTER) and counted as bus_errors, never handed on; frames the kernel
// dropped because the socket's receive buffer was full are counted as rx_dropped (SO_RXQ_OVFL:
// the kernel attaches its running count to each frame it queues, so drops show with the next
// frame received).
// Classic frames always; CAN FD frames (up to 64 bytes) when asked for and the interface's MTU
// allows them (CAN_RAW_FD_FRAMES).
//
// Errors from open() are returned as text that names the interface and says what to do, for
// the executables to print before exiting nonzero.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "can_protocol/frame.hpp"
#include "hal/can_port.hpp"

namespace swarm::hal::socketcan {

inline constexpr std::size_t kFdMaxData = 64;

// A CAN FD frame: 11- or 29-bit identifier, 0..64 data bytes (len is rounded up to the next
// valid FD length, 0..8, 12, 16, 20, 24, 32, 48, 64, when sent).
struct FdFrame {
  std::uint32_t id = 0;
  bool extended = true;
  bool brs = false;  // bit-rate switch (meaningless on vcan, kept for real interfaces)
  std::uint8_t len = 0;
  std::array<std::uint8_t, kFdMaxData> data{};
};

// Smallest valid CAN FD data length >= n (n <= 64).
std::uint8_t fd_round_len(std::size_t n);

// Which frames the kernel lets through to this socket.
enum class Filter : std::uint8_t {
  All,    // every data frame, standard or extended
  Swarm,  // extended data frames whose reserved identifier bits (can_protocol/identifier.hpp)
          // are clear: the swarm's identifier space, unknown message types included
  Exact,  // extended data frames with exactly one of PortOptions::ids
};

enum class FdMode : std::uint8_t {
  Off,          // classic frames only
  IfAvailable,  // FD frames too when the interface's MTU is CANFD_MTU
  Required,     // open() fails unless the interface carries CAN FD
};

struct PortOptions {
  Filter filter = Filter::Swarm;
  std::span<const std::uint32_t> ids{};  // Filter::Exact: 29-bit identifiers
  FdMode fd = FdMode::Off;
  bool error_frames = true;  // receive error frames (counted as bus_errors)
  int rcvbuf_bytes = 0;      // SO_RCVBUF(FORCE) when > 0
  int sndbuf_bytes = 0;      // SO_SNDBUF(FORCE) when > 0
  // Hear this socket's own frames back from the kernel (CAN_RAW_RECV_OWN_MSGS): they are
  // counted as PortStats::own_echoes, never handed on. The kernel loops a frame back to its
  // sender the way it delivers it to every other socket on the interface, so the count says
  // how many of the frames sent reached the interface's readers (mirror mode, §8 of issue 9).
  bool count_own_echoes = false;
  // Saves a system call per wake-up: after a read that found the socket drained, receive()
  // reports "nothing" without asking the kernel again until wait_readable() or readable()
  // (call it when your own poll() saw POLLIN). For event loops only; a port polled by
  // receive() alone (the firmware's way) must leave this off.
  bool edge_triggered = false;
};

// What the port saw beyond hal::CanCounters.
struct PortStats {
  std::uint64_t fd_rx = 0;          // FD frames received
  std::uint64_t fd_tx = 0;          // FD frames sent
  std::uint64_t ignored_rx = 0;     // frames of a kind the reader did not ask for (FD frame in
                                    // receive(), classic frame in receive_fd(), remote frames)
  std::uint64_t tx_retries = 0;     // send_wait() and the batches: times the kernel had no
                                    // buffer space and the port waited
  std::uint64_t own_echoes = 0;     // own frames heard back (PortOptions::count_own_echoes)
  std::uint64_t read_errors = 0;    // recvmsg() failures other than "nothing pending"
  std::uint64_t error_classes = 0;  // OR of the error classes seen (CAN_ERR_* bits)
  int last_errno = 0;
};

class LinuxCanPort final : public CanPort {
 public:
  LinuxCanPort() = default;
  ~LinuxCanPort();
  LinuxCanPort(LinuxCanPort&& other) noexcept;
  LinuxCanPort& operator=(LinuxCanPort&& other) noexcept;
  LinuxCanPort(const LinuxCanPort&) = delete;
  LinuxCanPort& operator=(const LinuxCanPort&) = delete;

  // Opens and binds the socket; false with a message in `error` ("vcan1: no such interface
  // (create it: ip link add dev vcan1 type vcan && ip link set up vcan1)").
  bool open(std::string_view iface, const PortOptions& options, std::string& error);
  void close();
  bool is_open() const { return fd_ >= 0; }
  bool fd_enabled() const { return fd_frames_; }
  int native_handle() const { return fd_; }
  const std::string& name() const { return name_; }

  // hal::CanPort. send() never blocks: false (tx_dropped counted) when the kernel has no
  // buffer space or the interface is down. A CAN FD frame goes as CAN FD (refused and counted
  // when the port was opened without FD). receive() hands on classic data frames, and CAN FD
  // data frames when the port was opened with FD enabled.
  bool send(const can::WireFrame& frame) override;
  bool receive(can::WireFrame& frame) override;
  CanCounters counters() const override { return counters_; }
  // Classic frames only (FD frames are skipped and counted as ignored_rx).
  bool send_classic(const can::Frame& frame);
  bool receive_classic(can::Frame& frame);

  // For links that must not lose a frame (the lockstep's SYNC and plant link): retries while
  // the kernel reports no buffer space, up to timeout_ms; false on timeout or a hard error.
  bool send_wait(const can::Frame& frame, int timeout_ms);
  bool send_fd_wait(const FdFrame& frame, int timeout_ms);
  // FD data frames only (the port must have been opened with FD enabled).
  bool send_fd(const FdFrame& frame);
  bool receive_fd(FdFrame& frame);
  // Sends all frames with as few system calls as the kernel allows (sendmmsg), waiting for
  // buffer space up to timeout_ms; returns how many were sent (all of them on success).
  std::size_t send_fd_batch(std::span<const FdFrame> frames, int timeout_ms);
  std::size_t send_batch(std::span<const can::Frame> frames, int timeout_ms);

  // Waits until a frame (or error frame) is pending or timeout_ms passes (-1: forever).
  // Frames are read from the kernel in batches: poll() native_handle() yourself only after
  // receive()/receive_fd() returned false (nothing left in the batch).
  bool wait_readable(int timeout_ms) const;
  bool buffered() const { return rx_count_ > 0; }
  // Edge-triggered ports: the caller's poll() saw the socket readable.
  void readable() { drained_ = false; }

  const PortStats& stats() const { return stats_; }

 private:
  enum class Got : std::uint8_t { Nothing, Classic, Fd };
  Got read_one(FdFrame& raw);
  void refill();
  bool write_raw(const void* buf, std::size_t len);
  template <typename Raw>
  std::size_t write_batch(const Raw* frames, std::size_t n, int timeout_ms);

  // Frames read from the kernel ahead (recvmmsg), handed out one by one.
  static constexpr std::size_t kRxBatch = 32;
  struct Rx {
    FdFrame frame;
    bool fd = false;
  };
  std::array<Rx, kRxBatch> rx_{};
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  bool edge_triggered_ = false;
  mutable bool drained_ = false;

  int fd_ = -1;
  bool fd_frames_ = false;
  std::string name_;
  CanCounters counters_{};
  PortStats stats_{};
};

}  // namespace swarm::hal::socketcan
