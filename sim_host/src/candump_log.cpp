#include "sim_host/candump_log.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace swarm::sim {

namespace {

constexpr char kHex[] = "0123456789ABCDEF";

void validate_iface(const std::string& iface) {
  const bool bad = iface.empty() || std::any_of(iface.begin(), iface.end(), [](char c) {
                     return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '#';
                   });
  if (bad) throw std::invalid_argument("candump log: bad interface name '" + iface + "'");
}

void append_decimal(std::string& out, std::uint64_t v, int width) {
  char digits[20];
  int n = 0;
  do {
    digits[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  for (int i = n; i < width; ++i) out.push_back('0');
  while (n > 0) out.push_back(digits[--n]);
}

void append_hex(std::string& out, std::uint32_t v, int digits) {
  for (int i = digits - 1; i >= 0; --i) out.push_back(kHex[(v >> (4 * i)) & 0xFu]);
}

}  // namespace

std::string format_candump_line(const can::Frame& frame, std::uint64_t t_ns,
                                std::string_view iface) {
  const std::uint64_t us = t_ns / 1000;
  std::string line;
  line.reserve(64);
  line.push_back('(');
  append_decimal(line, us / 1'000'000, 10);
  line.push_back('.');
  append_decimal(line, us % 1'000'000, 6);
  line += ") ";
  line += iface;
  line.push_back(' ');
  if (frame.extended) {
    append_hex(line, frame.id & ((1u << 29) - 1u), 8);
  } else {
    append_hex(line, frame.id & ((1u << 11) - 1u), 3);
  }
  line.push_back('#');
  const std::size_t n = std::min<std::size_t>(frame.dlc, can::kMaxDlc);
  for (std::size_t i = 0; i < n; ++i) append_hex(line, frame.data[i], 2);
  return line;
}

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

void CandumpLogWriter::write(const can::Frame& frame, std::uint64_t t_ns) {
  std::string line = format_candump_line(frame, t_ns, iface_);
  line.push_back('\n');
  out_->write(line.data(), static_cast<std::streamsize>(line.size()));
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
