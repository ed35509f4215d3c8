#pragma once
// Cuts a byte stream into lines of bounded length, so that one huge line costs at most
// max_bytes of memory: a line longer than that is handed on cut, with its full length (the
// caller reports it and skips it). Chunks may end anywhere, also inside a line; '\n' ends a
// line (a preceding '\r' stays in it, the parser allows it), the end of the stream ends the
// last line if it has bytes.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace swarm::tools {

// A candump -L line is at most about 230 bytes (timestamp, a 64-byte interface name, 64 data
// bytes with '.' between them); anything ten times longer is not one.
inline constexpr std::size_t kMaxLineBytes = 4096;

class LineSplitter {
 public:
  explicit LineSplitter(std::size_t max_bytes = kMaxLineBytes) : max_(max_bytes) {}

  // Calls on_line(std::string_view line, std::uint64_t full_length) for every line the chunk
  // completes; line holds the first min(full_length, max_bytes) bytes, without the '\n'.
  template <typename OnLine>
  void push(std::string_view chunk, OnLine&& on_line) {
    std::size_t start = 0;
    for (;;) {
      const std::size_t nl = chunk.find('\n', start);
      const std::size_t end = nl == std::string_view::npos ? chunk.size() : nl;
      take(chunk.substr(start, end - start));
      if (nl == std::string_view::npos) return;
      on_line(std::string_view(line_), length_);
      line_.clear();
      length_ = 0;
      start = nl + 1;
    }
  }

  // The end of the stream: hands on the last line if it did not end with '\n'.
  template <typename OnLine>
  void finish(OnLine&& on_line) {
    if (length_ > 0) on_line(std::string_view(line_), length_);
    line_.clear();
    length_ = 0;
  }

 private:
  void take(std::string_view part) {
    length_ += part.size();
    if (line_.size() < max_) line_.append(part.substr(0, max_ - line_.size()));
  }

  std::size_t max_;
  std::string line_;
  std::uint64_t length_ = 0;
};

}  // namespace swarm::tools
