#include "decode_output.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "can_protocol/identifier.hpp"
#include "can_protocol/status.hpp"

namespace swarm::tools {

using swarm::can::MessageSpec;
using swarm::can::SignalSpec;

DecodeResult decode_record(const CandumpRecord& rec) {
  DecodeResult r;
  switch (rec.kind) {
    case CandumpKind::Fd: {
      // Only a secured message is a CAN FD frame of ours; its first 8 bytes are the block.
      const swarm::can::MessageSpec* spec = swarm::can::find_spec_by_id(rec.id);
      if (!rec.extended || spec == nullptr || !spec->secured()) {
        r.status = "can_fd";
        return r;
      }
      if (rec.len != swarm::can::kSecuredFrameBytes) {
        r.status = swarm::can::to_string(swarm::can::Status::WrongDlc);
        return r;
      }
      swarm::can::Frame block;
      block.id = rec.id;
      block.extended = true;
      block.dlc = swarm::can::kDlc;
      for (std::size_t i = 0; i < swarm::can::kDlc; ++i) block.data[i] = rec.data[i];
      const swarm::can::Status st = swarm::can::unpack(block, r.spec, r.raw);
      r.status = swarm::can::to_string(st);
      if (st != swarm::can::Status::Ok) {
        r.spec = nullptr;
        return r;
      }
      r.secured_fd = true;
      r.freshness = rec.data[swarm::can::kFreshnessSignalSpec.start_bit / 8];
      const std::size_t mac_at = swarm::can::kMacSignalSpec.start_bit / 8;
      r.mac = static_cast<std::int64_t>(rec.data[mac_at]) |
              static_cast<std::int64_t>(rec.data[mac_at + 1]) << 8 |
              static_cast<std::int64_t>(rec.data[mac_at + 2]) << 16;
      return r;
    }
    case CandumpKind::Remote:
      r.status = "remote_frame";
      return r;
    case CandumpKind::Error:
      r.status = "error_frame";
      return r;
    case CandumpKind::Classic:
      break;
  }
  const swarm::can::Status st = swarm::can::unpack(rec.frame(), r.spec, r.raw);
  r.status = swarm::can::to_string(st);
  if (st != swarm::can::Status::Ok) r.spec = nullptr;
  return r;
}

int decimals_of(double v) {
  char buf[128];
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed);
  const std::string s(buf, res.ptr);
  const std::size_t dot = s.find('.');
  return dot == std::string::npos ? 0 : static_cast<int>(s.size() - dot - 1);
}

std::string physical_text(const SignalSpec& s, std::int64_t raw) {
  const int decimals = std::max(decimals_of(s.scale), decimals_of(s.offset));
  const double v = static_cast<double>(raw) * s.scale + s.offset;
  // The exact value has at most `decimals` decimals and the double error is far below half
  // a unit of the last one, so rounding to `decimals` recovers it.
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string t = buf;
  if (t.find('.') != std::string::npos) {
    while (t.back() == '0') t.pop_back();
    if (t.back() == '.') t.pop_back();
  }
  if (t == "-0") t = "0";
  return t;
}

const char* value_name(const SignalSpec& s, std::int64_t raw) {
  for (std::uint8_t k = 0; k < s.value_count; ++k) {
    if (s.values[k].value == raw) return s.values[k].name;
  }
  return nullptr;
}

std::string record_frame_text(const CandumpRecord& rec) {
  char id[16];
  if (rec.kind == CandumpKind::Error) {
    std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(rec.id | kCanErrFlag));
  } else if (rec.extended) {
    std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(rec.id));
  } else {
    std::snprintf(id, sizeof id, "%03X", static_cast<unsigned>(rec.id));
  }
  std::string s = id;
  switch (rec.kind) {
    case CandumpKind::Classic:
      return format_candump_frame(rec.frame());
    case CandumpKind::Error:
      s += "#" + hex_bytes(rec.data.data(), rec.len);
      if (rec.dlc > 8) s += std::string("_") + "0123456789ABCDEF"[rec.dlc & 0x0F];
      return s;
    case CandumpKind::Fd: {
      const char flags[] = "0123456789ABCDEF";
      return s + "##" + flags[rec.fd_flags & 0x0F] + hex_bytes(rec.data.data(), rec.len);
    }
    case CandumpKind::Remote:
      s += "#R";
      if (rec.dlc > 0 && rec.dlc <= 8) s += static_cast<char>('0' + rec.dlc);
      if (rec.dlc > 8) s += "8_" + std::string(1, "0123456789ABCDEF"[rec.dlc & 0x0F]);
      return s;
  }
  return s;
}

namespace {

std::string timestamp_text(const CandumpRecord& rec) {
  if (!rec.has_timestamp) return "";
  char ts[48];
  std::snprintf(ts, sizeof ts, "(%010llu.%06llu) ",
                static_cast<unsigned long long>(rec.t_us / 1000000u),
                static_cast<unsigned long long>(rec.t_us % 1000000u));
  return ts;
}

}  // namespace

std::string human_line(const CandumpRecord& rec, const DecodeResult& r) {
  std::string line = timestamp_text(rec) + rec.iface + " ";
  if (r.spec == nullptr) {
    return line + record_frame_text(rec) + " REJECTED " + r.status;
  }
  const MessageSpec& m = *r.spec;
  char crc[8];
  std::snprintf(crc, sizeof crc, "0x%02X", static_cast<unsigned>(r.raw[swarm::can::kCrcSignal]));
  line += std::string(m.name) + " node=" + std::to_string(swarm::can::sender_of(rec.id)) +
          " Crc=" + crc;
  for (std::uint8_t i = 1; i < m.signal_count; ++i) {
    const SignalSpec& s = m.signals[i];
    line += " ";
    line += s.name;
    line += "=";
    if (const char* name = value_name(s, r.raw[i])) {
      line += name;
    } else {
      line += physical_text(s, r.raw[i]);
      if (s.unit[0] != '\0') {
        line += " ";
        line += s.unit;
      }
    }
  }
  if (r.secured_fd) {
    char mac[16];
    std::snprintf(mac, sizeof mac, "0x%06llX", static_cast<unsigned long long>(r.mac));
    line += " Freshness=" + std::to_string(r.freshness) + " Mac=" + mac;
  }
  if (!r.auth.empty()) line += " auth=" + r.auth;
  return line;
}

nlohmann::ordered_json json_record(const CandumpRecord& rec, const DecodeResult& r,
                                   std::size_t line_no) {
  nlohmann::ordered_json j;
  j["line"] = line_no;
  if (rec.has_timestamp) {
    j["t"] = static_cast<double>(rec.t_us) / 1e6;
  } else {
    j["t"] = nullptr;
  }
  j["iface"] = rec.iface;
  j["id"] = rec.id;
  j["extended"] = rec.extended;
  j["dlc"] = rec.dlc;
  j["data"] = hex_bytes(rec.data.data(), rec.len);
  j["status"] = r.status;
  if (r.spec == nullptr) return j;
  const MessageSpec& m = *r.spec;
  j["message"] = m.name;
  j["sender"] = swarm::can::sender_of(rec.id);
  nlohmann::ordered_json sig = nlohmann::ordered_json::object();
  for (std::uint8_t i = 0; i < m.signal_count; ++i) {
    const SignalSpec& s = m.signals[i];
    nlohmann::ordered_json v;
    v["raw"] = r.raw[i];
    const std::string text = physical_text(s, r.raw[i]);
    if (text.find('.') == std::string::npos) {
      v["value"] = std::strtoll(text.c_str(), nullptr, 10);
    } else {
      // The double nearest the exact decimal: printed as the shortest text that reads back,
      // which is that decimal.
      v["value"] = std::strtod(text.c_str(), nullptr);
    }
    if (const char* name = value_name(s, r.raw[i])) v["label"] = name;
    if (s.unit[0] != '\0') v["unit"] = s.unit;
    sig[s.name] = v;
  }
  if (r.secured_fd) {
    sig[swarm::can::kFreshnessSignalSpec.name] = {{"raw", r.freshness}, {"value", r.freshness}};
    sig[swarm::can::kMacSignalSpec.name] = {{"raw", r.mac}, {"value", r.mac}};
  }
  j["signals"] = sig;
  if (!r.auth.empty()) j["auth"] = r.auth;
  return j;
}

}  // namespace swarm::tools
