#pragma once
// swarm_decode line by line: one log line in, its output line or its error message out, with
// the counts for --summary. The program and the fuzz test (tests/fuzz) run this same code.
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "mac_verifier.hpp"

namespace swarm::tools {

class LogDecoder {
 public:
  // Malformed lines reported one by one; more are counted and said once.
  static constexpr std::size_t kMaxReported = 100;

  // source: how messages name the input ("run.log", "<stdin>").
  LogDecoder(bool json, std::string source) : json_(json), source_(std::move(source)) {}

  // With a verifier (swarm_decode --key) every secured CAN FD frame gets its MAC and
  // freshness checked ("auth" in the output); without one it is "unverified".
  void set_verifier(std::unique_ptr<MacVerifier> v) { verifier_ = std::move(v); }

  // One line as LineSplitter hands it on (cut at kMaxLineBytes, full_length its length).
  // Appends the output line with its '\n' to `out`, or a message for stderr to `err`
  // (printable ASCII, bounded: the line is quoted escaped and cut).
  void line(std::string_view text, std::uint64_t full_length, std::string& out, std::string& err);

  std::size_t lines() const { return lines_; }
  std::size_t frames() const { return frames_; }
  std::size_t malformed() const { return malformed_; }
  const std::map<std::string, std::size_t>& per_message() const { return per_message_; }
  const std::map<std::string, std::size_t>& per_status() const { return per_status_; }
  const std::map<std::string, std::size_t>& per_auth() const { return per_auth_; }

 private:
  bool json_;
  std::string source_;
  std::size_t lines_ = 0, frames_ = 0, malformed_ = 0;
  std::map<std::string, std::size_t> per_message_, per_status_, per_auth_;
  std::unique_ptr<MacVerifier> verifier_;
};

}  // namespace swarm::tools
