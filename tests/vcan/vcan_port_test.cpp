// LinuxCanPort on real SocketCAN interfaces: vcan0 (classic, MTU 16) and vcan1 (CAN FD,
// MTU 72), as tools/vcan_run makes them. Run by the vcan suite inside user-mode Linux.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "can_protocol/identifier.hpp"
#include "can_protocol/messages.hpp"
#include "hal/linux/linux_can_port.hpp"

namespace swarm::hal::socketcan {
namespace {

// A plain raw socket, independent of LinuxCanPort, to put frames of any kind on the bus.
class RawSocket {
 public:
  explicit RawSocket(const char* iface, bool fd = false) {
    s_ = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd) {
      const int on = 1;
      setsockopt(s_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on);
    }
    sockaddr_can a{};
    a.can_family = AF_CAN;
    a.can_ifindex = static_cast<int>(if_nametoindex(iface));
    ok_ = s_ >= 0 && bind(s_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawSocket() {
    if (s_ >= 0) close(s_);
  }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  bool ok() const { return ok_; }
  bool send(canid_t id, std::initializer_list<std::uint8_t> data) {
    can_frame f{};
    f.can_id = id;
    f.len = static_cast<std::uint8_t>(data.size());
    std::copy(data.begin(), data.end(), f.data);
    return write(s_, &f, sizeof f) == static_cast<ssize_t>(sizeof f);
  }
  bool send_fd(canid_t id, std::size_t len) {
    canfd_frame f{};
    f.can_id = id;
    f.len = static_cast<std::uint8_t>(len);
    f.flags = CANFD_FDF;
    for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(i);
    return write(s_, &f, sizeof f) == static_cast<ssize_t>(sizeof f);
  }

 private:
  int s_ = -1;
  bool ok_ = false;
};

LinuxCanPort open_port(const char* iface, PortOptions o) {
  LinuxCanPort p;
  std::string error;
  EXPECT_TRUE(p.open(iface, o, error)) << error;
  return p;
}

std::vector<can::Frame> drain(LinuxCanPort& p) {
  std::vector<can::Frame> out;
  can::Frame f;
  while (p.wait_readable(100)) {
    while (p.receive_classic(f)) out.push_back(f);
  }
  return out;
}

TEST(VcanPort, ClassicFramesBothWaysWithCounters) {
  LinuxCanPort a = open_port("vcan0", {Filter::All});
  LinuxCanPort b = open_port("vcan0", {Filter::All});
  can::Frame f;
  ASSERT_EQ(can::encode(can::Heartbeat{12, 3, can::Mode::Formation, 0}, 4, 5, f), can::Status::Ok);
  ASSERT_TRUE(a.send(f));
  can::Frame std_frame;
  std_frame.id = 0x123;
  std_frame.extended = false;
  std_frame.dlc = 2;
  std_frame.data = {0xAB, 0xCD};
  ASSERT_TRUE(a.send(std_frame));
  const auto got = drain(b);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], f);
  EXPECT_EQ(got[1], std_frame);
  EXPECT_EQ(a.counters().tx_frames, 2u);
  EXPECT_EQ(b.counters().rx_frames, 2u);
  EXPECT_TRUE(drain(a).empty());  // a socket does not hear its own frames
}

TEST(VcanPort, SwarmFilterKeepsForeignIdentifierSpacesOut) {
  LinuxCanPort swarm = open_port("vcan0", {Filter::Swarm});
  RawSocket raw("vcan0");
  ASSERT_TRUE(raw.ok());
  const canid_t ours = CAN_EFF_FLAG | can::make_id(3, can::MessageType::AgentPose, 2);
  const canid_t unknown_type = CAN_EFF_FLAG | (0x3Fu << can::kTypeShift) | 2u;
  const canid_t reserved =
      CAN_EFF_FLAG | can::make_id(3, can::MessageType::AgentPose, 2) | (1u << 10);
  ASSERT_TRUE(raw.send(0x123, {1, 2}));                   // standard: out
  ASSERT_TRUE(raw.send(reserved, {1}));                   // reserved bits set: out
  ASSERT_TRUE(raw.send(ours | CAN_RTR_FLAG, {}));         // remote frame: out
  ASSERT_TRUE(raw.send(unknown_type, {1, 2, 3}));         // our space, unknown type: in
  ASSERT_TRUE(raw.send(ours, {1, 2, 3, 4, 5, 6, 7, 8}));  // in
  const auto got = drain(swarm);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].id, unknown_type & CAN_EFF_MASK);
  EXPECT_EQ(got[1].id, ours & CAN_EFF_MASK);
  EXPECT_EQ(got[1].dlc, 8);
}

TEST(VcanPort, ExactFilterTakesOnlyItsIdentifiers) {
  const std::uint32_t ids[] = {0x0000D003u, 0x00040000u};
  PortOptions o{Filter::Exact};
  o.ids = ids;
  LinuxCanPort p = open_port("vcan0", o);
  RawSocket raw("vcan0");
  ASSERT_TRUE(raw.send(CAN_EFF_FLAG | 0x0000D004u, {1}));
  ASSERT_TRUE(raw.send(CAN_EFF_FLAG | 0x00040000u, {2}));
  ASSERT_TRUE(raw.send(0x003, {3}));  // standard 0x003: not the extended one
  ASSERT_TRUE(raw.send(CAN_EFF_FLAG | 0x0000D003u, {4}));
  const auto got = drain(p);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].data[0], 2);
  EXPECT_EQ(got[1].data[0], 4);
}

TEST(VcanPort, ErrorFramesAreCountedNotHandedOn) {
  LinuxCanPort p = open_port("vcan0", {Filter::Swarm});
  RawSocket raw("vcan0");
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_CRTL, {0, 4, 0, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(drain(p).empty());
  EXPECT_EQ(p.counters().bus_errors, 2u);
  EXPECT_EQ(p.stats().error_classes, CAN_ERR_BUSOFF | CAN_ERR_CRTL);

  PortOptions quiet{Filter::Swarm};
  quiet.error_frames = false;
  LinuxCanPort q = open_port("vcan0", quiet);
  ASSERT_TRUE(raw.send(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(drain(q).empty());
  EXPECT_EQ(q.counters().bus_errors, 0u);
}

TEST(VcanPort, KernelDropsAreCounted) {
  PortOptions small{Filter::All};
  small.rcvbuf_bytes = 1;  // the kernel's minimum: a few frames
  LinuxCanPort slow = open_port("vcan0", small);
  LinuxCanPort fast = open_port("vcan0", {Filter::All});
  std::vector<can::Frame> frames(200);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    frames[i].id = static_cast<std::uint32_t>(0x100 + i);
    frames[i].dlc = 8;
  }
  ASSERT_EQ(fast.send_batch(frames, 1000), frames.size());
  const auto got = drain(slow);
  EXPECT_LT(got.size(), frames.size());
  // The kernel tells the drop count with the next frame it queues.
  ASSERT_TRUE(fast.send(frames[0]));
  EXPECT_EQ(drain(slow).size(), 1u);
  EXPECT_EQ(slow.counters().rx_dropped, frames.size() - got.size());
  EXPECT_GT(slow.counters().rx_dropped, 0u);
}

// The kernel loops a socket's own frames back when asked: counted, never handed on, and
// counted alike however the frames were sent.
TEST(VcanPort, OwnEchoesAreCountedNotHandedOn) {
  PortOptions o{Filter::All};
  o.count_own_echoes = true;
  o.rcvbuf_bytes = 1 << 20;
  LinuxCanPort a = open_port("vcan0", o);
  PortOptions big{Filter::All};
  big.rcvbuf_bytes = 1 << 20;  // the default (212992 bytes) holds about 278 frames
  LinuxCanPort b = open_port("vcan0", big);
  std::vector<can::Frame> frames(300);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    frames[i].id = static_cast<std::uint32_t>(0x100 + i % 0x500);
    frames[i].dlc = 8;
  }
  ASSERT_EQ(a.send_batch(frames, 1000), frames.size());
  ASSERT_TRUE(a.send(frames[0]));
  RawSocket raw("vcan0");
  ASSERT_TRUE(raw.send(0x321, {9}));  // someone else's frame: handed on as usual
  const auto got = drain(a);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x321u);
  EXPECT_EQ(a.stats().own_echoes, frames.size() + 1);
  EXPECT_EQ(drain(b).size(), frames.size() + 2);
  EXPECT_EQ(b.stats().own_echoes, 0u);
}

TEST(VcanPort, BatchesKeepTheirOrder) {
  LinuxCanPort a = open_port("vcan0", {Filter::All});
  LinuxCanPort b = open_port("vcan0", {Filter::All});
  std::vector<can::Frame> frames(150);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    frames[i].id = static_cast<std::uint32_t>(0x1000 + i);
    frames[i].dlc = static_cast<std::uint8_t>(i % 9);
    frames[i].data[0] = static_cast<std::uint8_t>(i);
  }
  ASSERT_EQ(a.send_batch(frames, 1000), frames.size());
  auto got = drain(b);
  ASSERT_EQ(got.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    can::Frame expect = frames[i];
    for (std::size_t k = expect.dlc; k < 8; ++k) expect.data[k] = 0;
    EXPECT_EQ(got[i], expect) << i;
  }
}

TEST(VcanPort, CanFdWhereTheInterfaceAllowsIt) {
  PortOptions fd{Filter::All};
  fd.fd = FdMode::Required;
  LinuxCanPort a = open_port("vcan1", fd);
  LinuxCanPort b = open_port("vcan1", fd);
  EXPECT_TRUE(a.fd_enabled());
  FdFrame f;
  f.id = 0x0000D001;
  f.len = 64;
  for (std::size_t i = 0; i < 64; ++i) f.data[i] = static_cast<std::uint8_t>(255 - i);
  ASSERT_TRUE(a.send_fd(f));
  ASSERT_TRUE(b.wait_readable(1000));
  FdFrame g;
  ASSERT_TRUE(b.receive_fd(g));
  EXPECT_EQ(g.id, f.id);
  EXPECT_EQ(g.len, 64);
  EXPECT_EQ(g.data, f.data);

  // 40 bytes go out as 48, the next valid length.
  f.len = 40;
  ASSERT_TRUE(a.send_fd(f));
  ASSERT_TRUE(b.wait_readable(1000));
  ASSERT_TRUE(b.receive_fd(g));
  EXPECT_EQ(g.len, 48);

  // vcan0 is classic: FD required fails clearly; "if available" falls back to classic.
  LinuxCanPort c;
  std::string error;
  EXPECT_FALSE(c.open("vcan0", fd, error));
  EXPECT_NE(error.find("vcan0: CAN FD needed but the interface's MTU is 16"), std::string::npos)
      << error;
  PortOptions maybe{Filter::All};
  maybe.fd = FdMode::IfAvailable;
  LinuxCanPort d = open_port("vcan0", maybe);
  EXPECT_FALSE(d.fd_enabled());
  EXPECT_FALSE(d.send_fd(f));
}

TEST(VcanPort, ClassicReaderSkipsFdFramesAndCountsThem) {
  PortOptions fd{Filter::All};
  fd.fd = FdMode::Required;
  LinuxCanPort reader = open_port("vcan1", fd);
  RawSocket raw("vcan1", true);
  ASSERT_TRUE(raw.send_fd(CAN_EFF_FLAG | 0x10, 32));
  ASSERT_TRUE(raw.send(CAN_EFF_FLAG | 0x11, {1, 2}));
  ASSERT_TRUE(reader.wait_readable(1000));
  can::Frame f;
  ASSERT_TRUE(reader.receive_classic(f));
  EXPECT_EQ(f.id, 0x11u);
  EXPECT_EQ(reader.stats().ignored_rx, 1u);
}

TEST(VcanPort, EdgeTriggeredReadsOnlyAfterReadiness) {
  PortOptions o{Filter::All};
  o.edge_triggered = true;
  LinuxCanPort p = open_port("vcan0", o);
  LinuxCanPort s = open_port("vcan0", {Filter::All});
  can::Frame f;
  f.id = 0x42;
  ASSERT_TRUE(p.wait_readable(0) == false);
  EXPECT_FALSE(p.receive_classic(f));  // drained
  ASSERT_TRUE(s.send(f));
  EXPECT_FALSE(p.receive_classic(f));  // not asked again until readiness is seen
  ASSERT_TRUE(p.wait_readable(1000));
  EXPECT_TRUE(p.receive_classic(f));
  EXPECT_EQ(f.id, 0x42u);
}

}  // namespace
}  // namespace swarm::hal::socketcan
