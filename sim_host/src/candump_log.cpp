#include "sim_host/candump_log.hpp"

#include "candump_format.hpp"
#include "text_escape.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace swarm::sim {

namespace {

void validate_iface(const std::string& iface) {
  if (const char* problem = tools::iface_problem(iface)) {
    throw std::invalid_argument("candump log: interface name " + std::string(problem) + ": '" +
                                text::escaped(iface) + "'");
  }
}

}  // namespace

CandumpLogWriter::CandumpLogWriter(const std::string& path, std::string iface)
    : buffer_(64 * 1024), file_(std::make_unique<std::ofstream>()), iface_(std::move(iface)) {
  validate_iface(iface_);
  // The buffer has to be installed before open() to take effect.
  file_->rdbuf()->pubsetbuf(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  file_->open(path, std::ios::out | std::ios::trunc | std::ios::binary);
  if (!file_->is_open()) throw std::runtime_error("candump log: cannot create '" + path + "'");
  out_ = file_.get();
}

CandumpLogWriter::CandumpLogWriter(std::ostream& out, std::string iface)
    : out_(&out), iface_(std::move(iface)) {
  validate_iface(iface_);
}

void CandumpLogWriter::check() const {
  if (!*out_) throw std::runtime_error("candump log: write failed");
}

void CandumpLogWriter::write(const can::WireFrame& frame, std::uint64_t t_ns) {
  // One format for every candump line the project writes or reads (tools/candump_format.hpp);
  // the log's time is the frame's end, cut to whole microseconds.
  line_.clear();  // keeps its capacity: no allocation per line
  tools::append_candump_line(line_, t_ns / 1000, iface_, frame, tools::kFdFlagBrs);
  line_.push_back('\n');
  out_->write(line_.data(), static_cast<std::streamsize>(line_.size()));
  check();
  ++lines_;
}

void CandumpLogWriter::write(std::span<const DeliveredFrame> frames) {
  for (const DeliveredFrame& d : frames) write(d);
}

void CandumpLogWriter::flush() {
  out_->flush();
  check();
}

}  // namespace swarm::sim
