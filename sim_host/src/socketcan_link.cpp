#include "sim_host/socketcan_link.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

namespace swarm::sim {

namespace sc = hal::socketcan;

hal::socketcan::FdFrame to_fd(const plant::PlantFrame& f) {
  sc::FdFrame out;
  out.id = f.id;
  out.extended = true;
  out.len = f.len;
  std::memcpy(out.data.data(), f.data.data(), f.len);
  return out;
}

bool from_fd(const hal::socketcan::FdFrame& f, plant::PlantFrame& out) {
  if (!f.extended) return false;
  out.id = f.id;
  out.len = f.len;
  out.data = {};
  std::memcpy(out.data.data(), f.data.data(), f.len);
  return true;
}

// --- gateway ---------------------------------------------------------------------------------

bool SocketCanGateway::open(const std::string& iface, sc::Filter filter, bool keyed,
                            std::string& error) {
  sc::PortOptions o;
  o.filter = filter;
  // A keyed swarm's secured frames are CAN FD: a classic interface is refused at the start,
  // not at the first secured frame.
  o.fd = keyed ? sc::FdMode::Required : sc::FdMode::IfAvailable;
  o.error_frames = true;
  o.rcvbuf_bytes = 4 << 20;  // a flood from outside is counted, not lost, as far as possible
  o.sndbuf_bytes = 1 << 20;
  o.count_own_echoes = true;  // did every frame written reach the interface's readers?
  if (!port_.open(iface, o, error)) {
    if (keyed && error.find("CAN FD needed") != std::string::npos) {
      error =
          "the scenario has a swarm key ([security] key_file), so its frames are CAN FD: " + error;
    }
    return false;
  }
  at_open_ = read_kernel();
  return true;
}

void SocketCanGateway::settle(int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  can::WireFrame f;
  for (;;) {
    while (port_.receive(f)) {
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0 || !port_.wait_readable(static_cast<int>(left))) return;
  }
}

namespace {

std::uint64_t read_counter(const std::string& path) {
  std::ifstream in(path);
  std::uint64_t v = 0;
  in >> v;
  return in ? v : 0;
}

}  // namespace

SocketCanGateway::KernelCounters SocketCanGateway::read_kernel() const {
  KernelCounters k;
  const std::string dir = "/sys/class/net/" + port_.name() + "/statistics/";
  k.tx_packets = read_counter(dir + "tx_packets");
  k.tx_dropped = read_counter(dir + "tx_dropped");
  k.rx_packets = read_counter(dir + "rx_packets");
  k.rx_dropped = read_counter(dir + "rx_dropped");
  // One line per CPU, hexadecimal: processed, dropped (the backlog was full), ...
  std::ifstream softnet("/proc/net/softnet_stat");
  std::string processed, dropped, rest;
  while (softnet >> processed >> dropped && std::getline(softnet, rest)) {
    k.backlog_drops += std::stoull(dropped, nullptr, 16);
  }
  return k;
}

nlohmann::json SocketCanGateway::kernel_json() const {
  const KernelCounters now = read_kernel();
  return {{"interface_tx_packets", now.tx_packets - at_open_.tx_packets},
          {"interface_tx_dropped", now.tx_dropped - at_open_.tx_dropped},
          {"interface_rx_packets", now.rx_packets - at_open_.rx_packets},
          {"interface_rx_dropped", now.rx_dropped - at_open_.rx_dropped},
          {"backlog_drops_all_interfaces", now.backlog_drops - at_open_.backlog_drops}};
}

bool SocketCanGateway::send(std::span<const can::WireFrame> frames) {
  bool any_fd = false;
  for (const can::WireFrame& w : frames) any_fd = any_fd || w.fd;
  if (!any_fd) {  // classic only: one batch (sendmmsg)
    classic_.clear();
    for (const can::WireFrame& w : frames) classic_.push_back(w.classic());
    if (port_.send_batch(classic_, kLinkSendTimeoutMs) == frames.size()) return true;
  } else {
    bool ok = port_.fd_enabled();
    for (std::size_t i = 0; ok && i < frames.size(); ++i) {
      const can::WireFrame& w = frames[i];
      if (!w.fd) {
        ok = port_.send_wait(w.classic(), kLinkSendTimeoutMs);
        continue;
      }
      sc::FdFrame f;
      f.id = w.id;
      f.extended = w.extended;
      f.brs = true;
      f.len = w.len;
      std::memcpy(f.data.data(), w.data.data(), w.len);
      ok = port_.send_fd_wait(f, kLinkSendTimeoutMs);
    }
    if (ok) return true;
    if (!port_.fd_enabled()) {
      error_ = port_.name() +
               ": CAN FD frames to mirror (a swarm key is set) but the interface is classic "
               "(ip link set " +
               port_.name() + " mtu 72)";
      return false;
    }
  }
  error_ = port_.name() + ": cannot send a frame: " + std::strerror(port_.stats().last_errno);
  return false;
}

void SocketCanGateway::receive(std::vector<can::WireFrame>& out, std::size_t max) {
  can::WireFrame f;
  for (std::size_t n = 0; n < max && port_.receive(f); ++n) out.push_back(f);
}

// --- node processes --------------------------------------------------------------------------

NodeProcesses::~NodeProcesses() {
  stop(500);
}

std::string NodeProcesses::log_path(can::NodeId id) const {
  return (std::filesystem::path(log_dir_) / ("node_" + std::to_string(id) + ".log")).string();
}

bool NodeProcesses::spawn(const std::string& program, const std::vector<std::string>& args,
                          std::size_t agents, const std::string& log_dir, std::string& error) {
  if (access(program.c_str(), X_OK) != 0) {
    error = program + ": cannot run it: " + std::strerror(errno);
    return false;
  }
  log_dir_ = log_dir;
  std::error_code ec;
  std::filesystem::create_directories(log_dir, ec);
  for (std::size_t i = 0; i < agents; ++i) {
    const auto id = static_cast<can::NodeId>(i + 1);
    std::vector<std::string> argv_s{program};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    argv_s.push_back("--id");
    argv_s.push_back(std::to_string(id));
    argv_s.push_back("--diagnostics");
    argv_s.push_back(
        (std::filesystem::path(log_dir) / ("node_" + std::to_string(id) + ".json")).string());
    std::vector<char*> argv;
    for (std::string& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);
    const std::string log = log_path(id);
    const int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log_fd < 0) {
      error = log + ": cannot create: " + std::strerror(errno);
      return false;
    }
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) {
      ::close(log_fd);
      error = std::string("fork: ") + std::strerror(errno);
      return false;
    }
    if (pid == 0) {
      // The node must not outlive the simulator.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(126);
      // Its own process group: a Ctrl-C at the terminal reaches the simulator only, which
      // ends the run at a tick boundary and then tells the nodes to stop.
      setpgid(0, 0);
      const int null_fd = ::open("/dev/null", O_RDONLY);
      if (null_fd >= 0) dup2(null_fd, 0);
      dup2(log_fd, 1);
      dup2(log_fd, 2);
      execv(argv[0], argv.data());
      const std::string msg = std::string("exec ") + argv[0] + ": " + std::strerror(errno) + "\n";
      (void)!write(2, msg.data(), msg.size());
      _exit(127);
    }
    ::close(log_fd);
    pids_.push_back(pid);
    how_.emplace_back();
  }
  return true;
}

namespace {

std::string describe(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = sigabbrev_np(sig);
    return "was killed by signal " + std::to_string(sig) +
           (name != nullptr ? std::string(" (SIG") + name + ")" : std::string());
  }
  return "ended (status " + std::to_string(status) + ")";
}

}  // namespace

bool NodeProcesses::exited(can::NodeId id, std::string& how) {
  if (id < 1 || id > pids_.size()) return false;
  const std::size_t i = id - 1u;
  if (how_[i].empty()) {
    int status = 0;
    const pid_t r = waitpid(pids_[i], &status, WNOHANG);
    if (r != pids_[i]) return false;
    how_[i] = describe(status);
  }
  how = "(pid " + std::to_string(pids_[i]) + ") " + how_[i];
  return true;
}

void NodeProcesses::stop(int grace_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(grace_ms);
  for (;;) {
    bool running = false;
    for (std::size_t i = 0; i < pids_.size(); ++i) {
      std::string how;
      if (!exited(static_cast<can::NodeId>(i + 1), how)) running = true;
    }
    if (!running) return;
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (std::size_t i = 0; i < pids_.size(); ++i) {
    if (!how_[i].empty()) continue;
    kill(pids_[i], SIGKILL);
    int status = 0;
    if (waitpid(pids_[i], &status, 0) == pids_[i]) {
      how_[i] = describe(status) + " (stopped by the simulator)";
    }
  }
}

std::vector<std::string> NodeProcesses::outcomes() {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < pids_.size(); ++i) {
    std::string how;
    out.push_back(exited(static_cast<can::NodeId>(i + 1), how) ? how : "running");
  }
  return out;
}

// --- plant link ------------------------------------------------------------------------------

bool SocketCanNodeLink::open(const std::string& plant_iface, std::size_t agents,
                             NodeProcesses* processes, std::string& error) {
  processes_ = processes;
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 1; i <= agents; ++i) {
    ids.push_back(plant::hello_id(static_cast<can::NodeId>(i)));
    ids.push_back(plant::done_id(static_cast<can::NodeId>(i)));
  }
  sc::PortOptions o;
  o.filter = sc::Filter::Exact;
  o.ids = ids;
  o.fd = sc::FdMode::Required;
  o.error_frames = false;
  o.rcvbuf_bytes = 8 << 20;
  o.sndbuf_bytes = 1 << 20;
  o.edge_triggered = true;  // receive() below waits with wait_readable()
  return plant_.open(plant_iface, o, error);
}

bool SocketCanNodeLink::send(std::span<const plant::PlantFrame> frames) {
  out_.clear();
  for (const plant::PlantFrame& f : frames) out_.push_back(to_fd(f));
  if (plant_.send_fd_batch(out_, kLinkSendTimeoutMs) == out_.size()) return true;
  error_ = plant_.name() + ": cannot send a frame: " + std::strerror(plant_.stats().last_errno);
  return false;
}

void SocketCanNodeLink::receive(std::vector<plant::PlantFrame>& out, int timeout_ms) {
  sc::FdFrame f;
  plant::PlantFrame p;
  bool any = false;
  while (plant_.receive_fd(f)) {
    if (from_fd(f, p)) out.push_back(p);
    any = true;
  }
  if (any || !plant_.wait_readable(timeout_ms)) return;
  while (plant_.receive_fd(f)) {
    if (from_fd(f, p)) out.push_back(p);
  }
}

bool SocketCanNodeLink::exited(can::NodeId id, std::string& how) {
  return processes_ != nullptr && processes_->exited(id, how);
}

}  // namespace swarm::sim
