#pragma once
// The live modes' transports over SocketCAN (hal/linux), and the node processes swarm_sim
// starts itself (--spawn).
#include <sys/types.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hal/linux/linux_can_port.hpp"
#include "sim_host/lockstep.hpp"

namespace swarm::sim {

inline constexpr int kLinkSendTimeoutMs = 1000;  // a frame the kernel cannot take this long: error

// Plant-link frame <-> SocketCAN FD frame.
hal::socketcan::FdFrame to_fd(const plant::PlantFrame& f);
bool from_fd(const hal::socketcan::FdFrame& f, plant::PlantFrame& out);

// The swarm bus interface (vcan0).
class SocketCanGateway final : public BusGateway {
 public:
  // filter: All (every data frame joins the simulated bus, as every frame on a real bus
  // occupies it) or Swarm (only the swarm's identifier space). keyed: the swarm's frames are
  // secured (CAN FD), so the interface must carry CAN FD (MTU 72).
  bool open(const std::string& iface, hal::socketcan::Filter filter, bool keyed,
            std::string& error);
  bool send(std::span<const can::WireFrame> frames) override;
  void receive(std::vector<can::WireFrame>& out, std::size_t max) override;
  hal::CanCounters counters() const override { return port_.counters(); }
  std::string error() const override { return error_; }
  std::uint64_t echoed() const override { return port_.stats().own_echoes; }
  std::uint64_t write_retries() const override { return port_.stats().tx_retries; }
  void settle(int timeout_ms) override;
  hal::socketcan::LinuxCanPort& port() { return port_; }

  // What the kernel counted since open(): the interface's packets and drops
  // (/sys/class/net/IFACE/statistics) and the input backlog's drops of every CPU
  // (/proc/net/softnet_stat, machine-wide: also other interfaces' traffic).
  nlohmann::json kernel_json() const;

 private:
  std::vector<can::Frame> classic_;  // send()'s classic batch, reused
  struct KernelCounters {
    std::uint64_t tx_packets = 0, tx_dropped = 0, rx_packets = 0, rx_dropped = 0;
    std::uint64_t backlog_drops = 0;
  };
  KernelCounters read_kernel() const;

  hal::socketcan::LinuxCanPort port_;
  std::string error_;
  KernelCounters at_open_;
};

// Node processes started by swarm_sim: one per agent, output to LOG_DIR/node_<id>.log.
class NodeProcesses {
 public:
  NodeProcesses() = default;
  ~NodeProcesses();
  NodeProcesses(const NodeProcesses&) = delete;
  NodeProcesses& operator=(const NodeProcesses&) = delete;

  // Runs `program ARGS... --id <id> --diagnostics LOG_DIR/node_<id>.json` for id 1..agents.
  bool spawn(const std::string& program, const std::vector<std::string>& args, std::size_t agents,
             const std::string& log_dir, std::string& error);
  // True once node `id` has ended (reaped), with how: "exited with status 3",
  // "was killed by signal 9".
  bool exited(can::NodeId id, std::string& how);
  // Waits up to grace_ms for every node to end, then SIGKILLs the rest.
  void stop(int grace_ms);
  std::size_t count() const { return pids_.size(); }
  // "exited with status 0" etc. per node, after stop().
  std::vector<std::string> outcomes();
  std::string log_path(can::NodeId id) const;

 private:
  std::vector<pid_t> pids_;
  std::vector<std::string> how_;  // empty while running
  std::string log_dir_;
};

// The plant link (vcan1, CAN FD). SYNC goes out through the swarm-bus gateway, so send_sync()
// has nothing to do here.
class SocketCanNodeLink final : public NodeLink {
 public:
  // `processes` (may be null) tells exits of spawned nodes.
  bool open(const std::string& plant_iface, std::size_t agents, NodeProcesses* processes,
            std::string& error);
  bool send(std::span<const plant::PlantFrame> frames) override;
  void receive(std::vector<plant::PlantFrame>& out, int timeout_ms) override;
  bool send_sync(const can::Frame& frame) override {
    (void)frame;
    return true;
  }
  bool exited(can::NodeId id, std::string& how) override;
  std::string error() const override { return error_; }

 private:
  hal::socketcan::LinuxCanPort plant_;
  NodeProcesses* processes_ = nullptr;
  std::vector<hal::socketcan::FdFrame> out_;
  std::string error_;
};

}  // namespace swarm::sim
