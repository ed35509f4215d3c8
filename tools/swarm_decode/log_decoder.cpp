#include "log_decoder.hpp"

#include "can_protocol/message_set.hpp"
#include "candump_format.hpp"
#include "decode_output.hpp"
#include "line_splitter.hpp"
#include "text_escape.hpp"

namespace swarm::tools {

void LogDecoder::line(std::string_view text, std::uint64_t full_length, std::string& out,
                      std::string& err) {
  ++lines_;
  std::string problem;
  CandumpRecord rec;
  if (full_length > text.size()) {
    problem = "line of " + std::to_string(full_length) + " bytes, longer than " +
              std::to_string(kMaxLineBytes) + " (no candump line is): skipped";
  } else {
    const std::string line(text);
    if (is_blank_line(line)) return;
    if (!parse_candump_line(line, rec, problem)) problem = "malformed line: " + problem;
  }
  if (!problem.empty()) {
    ++malformed_;
    if (malformed_ <= kMaxReported) {
      err +=
          text::escaped_path(source_, 256) + ":" + std::to_string(lines_) + ": " + problem + "\n";
      if (malformed_ == kMaxReported) {
        err += text::escaped_path(source_, 256) +
               ": further malformed lines are counted, not shown (--summary)\n";
      }
    }
    return;
  }
  ++frames_;
  DecodeResult r = decode_record(rec);
  if (r.spec != nullptr && r.spec->type == swarm::can::MessageType::Sync && verifier_) {
    verifier_->on_sync(static_cast<std::uint32_t>(r.raw[2]));
  }
  if (r.secured_fd) {
    r.auth = verifier_ ? verifier_->check(rec) : "unverified";
  } else if (verifier_ && r.spec != nullptr && r.spec->secured()) {
    r.auth = "none";  // a secured message in its classic form: no MAC, a keyed node refuses it
  }
  if (!r.auth.empty()) ++per_auth_[r.auth];
  ++per_status_[r.status];
  if (r.spec != nullptr) ++per_message_[r.spec->name];
  if (json_) {
    // The parser takes only UTF-8 interface names, and everything else is ours: replacing
    // invalid bytes never happens, but a decoder must not abort on its input.
    out += json_record(rec, r, lines_)
               .dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  } else {
    out += human_line(rec, r);
  }
  out += '\n';
}

}  // namespace swarm::tools
