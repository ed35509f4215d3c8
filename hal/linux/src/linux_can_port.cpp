#include "hal/linux/linux_can_port.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>
#include <vector>

#include "can_protocol/identifier.hpp"

namespace swarm::hal::socketcan {
namespace {

std::string errno_text(int e) {
  return std::strerror(e);
}

bool set_opt(int fd, int level, int name, const void* value, socklen_t len, const char* what,
             const std::string& iface, std::string& error) {
  if (setsockopt(fd, level, name, value, len) == 0) return true;
  error = iface + ": setsockopt(" + what + "): " + errno_text(errno);
  return false;
}

// SO_RCVBUFFORCE needs CAP_NET_ADMIN; without it the plain option caps at rmem_max.
void set_buffer(int fd, int force_name, int plain_name, int bytes) {
  if (bytes <= 0) return;
  if (setsockopt(fd, SOL_SOCKET, force_name, &bytes, sizeof bytes) != 0) {
    setsockopt(fd, SOL_SOCKET, plain_name, &bytes, sizeof bytes);
  }
}

std::int64_t now_ms() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

void pause_briefly() {
  const timespec ts{0, 200'000};  // 0.2 ms: lets the receivers drain the interface queue
  nanosleep(&ts, nullptr);
}

}  // namespace

std::uint8_t fd_round_len(std::size_t n) {
  static constexpr std::uint8_t kLens[] = {8, 12, 16, 20, 24, 32, 48, 64};
  if (n <= 8) return static_cast<std::uint8_t>(n);
  for (const std::uint8_t l : kLens) {
    if (n <= l) return l;
  }
  return 64;
}

LinuxCanPort::~LinuxCanPort() {
  close();
}

LinuxCanPort::LinuxCanPort(LinuxCanPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      fd_frames_(other.fd_frames_),
      name_(std::move(other.name_)),
      counters_(other.counters_),
      stats_(other.stats_) {
  rx_ = other.rx_;
  rx_head_ = std::exchange(other.rx_head_, 0);
  rx_count_ = std::exchange(other.rx_count_, 0);
  edge_triggered_ = other.edge_triggered_;
  drained_ = other.drained_;
}

LinuxCanPort& LinuxCanPort::operator=(LinuxCanPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    fd_frames_ = other.fd_frames_;
    name_ = std::move(other.name_);
    counters_ = other.counters_;
    stats_ = other.stats_;
    rx_ = other.rx_;
    rx_head_ = std::exchange(other.rx_head_, 0);
    rx_count_ = std::exchange(other.rx_count_, 0);
    edge_triggered_ = other.edge_triggered_;
    drained_ = other.drained_;
  }
  return *this;
}

void LinuxCanPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  rx_head_ = 0;
  rx_count_ = 0;
}

bool LinuxCanPort::open(std::string_view iface, const PortOptions& options, std::string& error) {
  close();
  name_ = std::string(iface);
  counters_ = {};
  stats_ = {};
  fd_frames_ = false;
  edge_triggered_ = options.edge_triggered;
  drained_ = false;
  if (name_.empty() || name_.size() >= IFNAMSIZ) {
    error = "'" + name_ + "': not a valid interface name (1 to " + std::to_string(IFNAMSIZ - 1) +
            " characters)";
    return false;
  }
  const unsigned index = if_nametoindex(name_.c_str());
  if (index == 0) {
    error = name_ + ": no such interface (create it: ip link add dev " + name_ +
            " type vcan && ip link set up " + name_ +
            "; on a machine without CAN in its kernel "
            "run the command through tools/vcan_run)";
    return false;
  }
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    error = name_ + ": cannot open a raw CAN socket: " + errno_text(errno) +
            (errno == EAFNOSUPPORT ? " (the kernel has no CAN support: use tools/vcan_run)" : "");
    return false;
  }
  fd_ = fd;

  // MTU decides whether the interface carries CAN FD.
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, name_.c_str(), name_.size() + 1);
  if (ioctl(fd, SIOCGIFMTU, &ifr) != 0) {
    error = name_ + ": cannot read the MTU: " + errno_text(errno);
    close();
    return false;
  }
  const bool fd_capable = ifr.ifr_mtu == static_cast<int>(CANFD_MTU);
  if (options.fd == FdMode::Required && !fd_capable) {
    error = name_ + ": CAN FD needed but the interface's MTU is " + std::to_string(ifr.ifr_mtu) +
            " (set it: ip link set " + name_ + " down; ip link set " + name_ +
            " mtu 72; ip link set up " + name_ + ")";
    close();
    return false;
  }
  if (options.fd != FdMode::Off && fd_capable) {
    const int on = 1;
    if (!set_opt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on, "CAN_RAW_FD_FRAMES", name_,
                 error)) {
      close();
      return false;
    }
    fd_frames_ = true;
  }

  // Acceptance filters. Remote frames never match (CAN_RTR_FLAG is in every mask).
  std::vector<can_filter> filters;
  switch (options.filter) {
    case Filter::All:
      filters.push_back({0, CAN_RTR_FLAG});
      break;
    case Filter::Swarm:
      filters.push_back({CAN_EFF_FLAG, CAN_EFF_FLAG | CAN_RTR_FLAG | can::kReservedMask});
      break;
    case Filter::Exact:
      for (const std::uint32_t id : options.ids) {
        filters.push_back(
            {CAN_EFF_FLAG | (id & CAN_EFF_MASK), CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_EFF_MASK});
      }
      break;
  }
  if (filters.empty()) {
    error = name_ + ": an exact filter needs at least one identifier";
    close();
    return false;
  }
  if (!set_opt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
               static_cast<socklen_t>(filters.size() * sizeof(can_filter)), "CAN_RAW_FILTER", name_,
               error)) {
    close();
    return false;
  }
  const can_err_mask_t err_mask = options.error_frames ? CAN_ERR_MASK : 0;
  if (!set_opt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask,
               "CAN_RAW_ERR_FILTER", name_, error)) {
    close();
    return false;
  }
  const int on = 1;
  if (!set_opt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, "SO_RXQ_OVFL", name_, error)) {
    close();
    return false;
  }
  if (options.count_own_echoes && !set_opt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &on, sizeof on,
                                           "CAN_RAW_RECV_OWN_MSGS", name_, error)) {
    close();
    return false;
  }
  set_buffer(fd, SO_RCVBUFFORCE, SO_RCVBUF, options.rcvbuf_bytes);
  set_buffer(fd, SO_SNDBUFFORCE, SO_SNDBUF, options.sndbuf_bytes);

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    error = name_ + ": cannot bind: " + errno_text(errno);
    close();
    return false;
  }
  return true;
}

bool LinuxCanPort::write_raw(const void* buf, std::size_t len) {
  if (fd_ < 0) return false;
  const ssize_t n = ::write(fd_, buf, len);
  if (n == static_cast<ssize_t>(len)) return true;
  stats_.last_errno = n < 0 ? errno : EIO;
  return false;
}

bool LinuxCanPort::send(const can::WireFrame& frame) {
  if (!frame.fd) return send_classic(frame.classic());
  FdFrame f;
  f.id = frame.id;
  f.extended = frame.extended;
  f.brs = true;  // the swarm's FD frames switch to the data rate (can::kDataBitrateBps)
  f.len = frame.len > kFdMaxData ? static_cast<std::uint8_t>(kFdMaxData) : frame.len;
  std::memcpy(f.data.data(), frame.data.data(), f.len);
  return send_fd(f);
}

bool LinuxCanPort::receive(can::WireFrame& frame) {
  FdFrame raw;
  for (;;) {
    const Got g = read_one(raw);
    if (g == Got::Nothing) return false;
    if (g == Got::Fd && !fd_frames_) {
      ++stats_.ignored_rx;
      continue;
    }
    frame = can::WireFrame{};
    frame.id = raw.id;
    frame.extended = raw.extended;
    frame.fd = g == Got::Fd;
    frame.len = !frame.fd && raw.len > can::kMaxDlc ? can::kMaxDlc : raw.len;
    std::memcpy(frame.data.data(), raw.data.data(), frame.len);
    ++counters_.rx_frames;
    return true;
  }
}

bool LinuxCanPort::send_classic(const can::Frame& frame) {
  can_frame f{};
  f.can_id =
      frame.extended ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  f.len = frame.dlc > can::kMaxDlc ? can::kMaxDlc : frame.dlc;
  std::memcpy(f.data, frame.data.data(), f.len);
  if (!write_raw(&f, sizeof f)) {
    ++counters_.tx_dropped;
    return false;
  }
  ++counters_.tx_frames;
  return true;
}

bool LinuxCanPort::send_fd(const FdFrame& frame) {
  if (!fd_frames_) {
    stats_.last_errno = EPROTONOSUPPORT;
    ++counters_.tx_dropped;
    return false;
  }
  canfd_frame f{};
  f.can_id =
      frame.extended ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  f.len = fd_round_len(frame.len > kFdMaxData ? kFdMaxData : frame.len);
  f.flags = static_cast<__u8>(CANFD_FDF | (frame.brs ? CANFD_BRS : 0));
  std::memcpy(f.data, frame.data.data(), frame.len > kFdMaxData ? kFdMaxData : frame.len);
  if (!write_raw(&f, sizeof f)) {
    ++counters_.tx_dropped;
    return false;
  }
  ++counters_.tx_frames;
  ++stats_.fd_tx;
  return true;
}

bool LinuxCanPort::send_wait(const can::Frame& frame, int timeout_ms) {
  const std::int64_t deadline = now_ms() + timeout_ms;
  for (;;) {
    const std::uint32_t dropped = counters_.tx_dropped;
    if (send_classic(frame)) return true;
    const int e = stats_.last_errno;
    if ((e != ENOBUFS && e != EAGAIN) || now_ms() >= deadline) return false;
    counters_.tx_dropped = dropped;  // a retry, not a loss
    ++stats_.tx_retries;
    pause_briefly();
  }
}

bool LinuxCanPort::send_fd_wait(const FdFrame& frame, int timeout_ms) {
  const std::int64_t deadline = now_ms() + timeout_ms;
  for (;;) {
    const std::uint32_t dropped = counters_.tx_dropped;
    if (send_fd(frame)) return true;
    const int e = stats_.last_errno;
    if ((e != ENOBUFS && e != EAGAIN) || now_ms() >= deadline) return false;
    counters_.tx_dropped = dropped;
    ++stats_.tx_retries;
    pause_briefly();
  }
}

void LinuxCanPort::refill() {
  rx_head_ = 0;
  rx_count_ = 0;
  if (fd_ < 0 || (edge_triggered_ && drained_)) return;
  std::array<canfd_frame, kRxBatch> frames{};
  std::array<iovec, kRxBatch> iov{};
  std::array<mmsghdr, kRxBatch> msgs{};
  struct alignas(cmsghdr) Control {
    char bytes[CMSG_SPACE(sizeof(std::uint32_t))];
  };
  std::array<Control, kRxBatch> control{};
  for (std::size_t i = 0; i < kRxBatch; ++i) {
    iov[i] = {&frames[i], sizeof(canfd_frame)};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
    msgs[i].msg_hdr.msg_control = control[i].bytes;
    msgs[i].msg_hdr.msg_controllen = sizeof control[i].bytes;
  }
  int n = 0;
  for (;;) {
    n = recvmmsg(fd_, msgs.data(), kRxBatch, MSG_DONTWAIT, nullptr);
    if (n >= 0) break;
    if (errno == EINTR) continue;
    drained_ = true;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      stats_.last_errno = errno;
      ++stats_.read_errors;
    }
    return;
  }
  if (n < static_cast<int>(kRxBatch)) drained_ = true;
  for (int k = 0; k < n; ++k) {
    msghdr& msg = msgs[static_cast<std::size_t>(k)].msg_hdr;
    const canfd_frame& f = frames[static_cast<std::size_t>(k)];
    const unsigned len = msgs[static_cast<std::size_t>(k)].msg_len;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        counters_.rx_dropped = dropped;  // the kernel's running count for this socket
      }
    }
    if ((msg.msg_flags & MSG_CONFIRM) != 0) {  // our own frame, looped back
      ++stats_.own_echoes;
      continue;
    }
    if ((f.can_id & CAN_ERR_FLAG) != 0) {
      ++counters_.bus_errors;
      stats_.error_classes |= f.can_id & CAN_ERR_MASK;
      continue;
    }
    if ((f.can_id & CAN_RTR_FLAG) != 0) {
      ++stats_.ignored_rx;
      continue;
    }
    const bool is_fd = len == CANFD_MTU;
    if (!is_fd && len != CAN_MTU) {
      ++stats_.read_errors;
      continue;
    }
    Rx& r = rx_[rx_count_++];
    FdFrame& raw = r.frame;
    r.fd = is_fd;
    raw.extended = (f.can_id & CAN_EFF_FLAG) != 0;
    raw.id = f.can_id & (raw.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    raw.brs = is_fd && (f.flags & CANFD_BRS) != 0;
    raw.len = f.len > kFdMaxData ? static_cast<std::uint8_t>(kFdMaxData) : f.len;
    raw.data = {};
    std::memcpy(raw.data.data(), f.data, raw.len);
    if (is_fd) ++stats_.fd_rx;
  }
}

LinuxCanPort::Got LinuxCanPort::read_one(FdFrame& raw) {
  if (rx_count_ == 0) refill();
  if (rx_count_ == 0) return Got::Nothing;
  const Rx& r = rx_[rx_head_++];
  --rx_count_;
  raw = r.frame;
  return r.fd ? Got::Fd : Got::Classic;
}

template <typename Raw>
std::size_t LinuxCanPort::write_batch(const Raw* frames, std::size_t n, int timeout_ms) {
  if (fd_ < 0) return 0;
  const std::int64_t deadline = now_ms() + timeout_ms;
  constexpr std::size_t kChunk = 64;
  std::array<iovec, kChunk> iov{};
  std::array<mmsghdr, kChunk> msgs{};
  std::size_t sent = 0;
  while (sent < n) {
    const std::size_t m = std::min(kChunk, n - sent);
    for (std::size_t i = 0; i < m; ++i) {
      iov[i] = {const_cast<Raw*>(&frames[sent + i]), sizeof(Raw)};
      msgs[i] = {};
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1;
    }
    const int r = sendmmsg(fd_, msgs.data(), static_cast<unsigned>(m), MSG_DONTWAIT);
    if (r > 0) {
      sent += static_cast<std::size_t>(r);
      continue;
    }
    const int e = r < 0 ? errno : EAGAIN;
    if (e == EINTR) continue;
    stats_.last_errno = e;
    if ((e != ENOBUFS && e != EAGAIN) || now_ms() >= deadline) break;
    ++stats_.tx_retries;
    pause_briefly();
  }
  return sent;
}

std::size_t LinuxCanPort::send_fd_batch(std::span<const FdFrame> frames, int timeout_ms) {
  if (!fd_frames_) {
    stats_.last_errno = EPROTONOSUPPORT;
    counters_.tx_dropped += static_cast<std::uint32_t>(frames.size());
    return 0;
  }
  std::vector<canfd_frame> raw(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const FdFrame& in = frames[i];
    canfd_frame& f = raw[i];
    f.can_id = in.extended ? ((in.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (in.id & CAN_SFF_MASK);
    const std::size_t len = in.len > kFdMaxData ? kFdMaxData : in.len;
    f.len = fd_round_len(len);
    f.flags = static_cast<__u8>(CANFD_FDF | (in.brs ? CANFD_BRS : 0));
    std::memcpy(f.data, in.data.data(), len);
  }
  const std::size_t sent = write_batch(raw.data(), raw.size(), timeout_ms);
  counters_.tx_frames += static_cast<std::uint32_t>(sent);
  counters_.tx_dropped += static_cast<std::uint32_t>(frames.size() - sent);
  stats_.fd_tx += sent;
  return sent;
}

std::size_t LinuxCanPort::send_batch(std::span<const can::Frame> frames, int timeout_ms) {
  std::vector<can_frame> raw(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const can::Frame& in = frames[i];
    can_frame& f = raw[i];
    f.can_id = in.extended ? ((in.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (in.id & CAN_SFF_MASK);
    f.len = in.dlc > can::kMaxDlc ? can::kMaxDlc : in.dlc;
    std::memcpy(f.data, in.data.data(), f.len);
  }
  const std::size_t sent = write_batch(raw.data(), raw.size(), timeout_ms);
  counters_.tx_frames += static_cast<std::uint32_t>(sent);
  counters_.tx_dropped += static_cast<std::uint32_t>(frames.size() - sent);
  return sent;
}

bool LinuxCanPort::receive_classic(can::Frame& frame) {
  FdFrame raw;
  for (;;) {
    const Got g = read_one(raw);
    if (g == Got::Nothing) return false;
    if (g == Got::Fd) {
      ++stats_.ignored_rx;
      continue;
    }
    frame.id = raw.id;
    frame.extended = raw.extended;
    frame.dlc = raw.len > can::kMaxDlc ? can::kMaxDlc : raw.len;
    frame.data = {};
    std::memcpy(frame.data.data(), raw.data.data(), frame.dlc);
    ++counters_.rx_frames;
    return true;
  }
}

bool LinuxCanPort::receive_fd(FdFrame& frame) {
  for (;;) {
    const Got g = read_one(frame);
    if (g == Got::Nothing) return false;
    if (g == Got::Classic) {
      ++stats_.ignored_rx;
      continue;
    }
    ++counters_.rx_frames;
    return true;
  }
}

bool LinuxCanPort::wait_readable(int timeout_ms) const {
  if (fd_ < 0) return false;
  if (rx_count_ > 0) return true;
  drained_ = false;
  pollfd p{fd_, POLLIN, 0};
  for (;;) {
    const int r = poll(&p, 1, timeout_ms);
    if (r < 0 && errno == EINTR) continue;
    return r > 0 && (p.revents & POLLIN) != 0;
  }
}

}  // namespace swarm::hal::socketcan
