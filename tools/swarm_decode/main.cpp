// swarm_decode: decodes a `candump -L` log of the swarm bus, one line per frame.
//
//   candump -L vcan0 | swarm_decode            live, flushed line by line
//   swarm_decode --json run.log > run.jsonl    one JSON object per frame
//   swarm_decode --key swarm.key run.log       also checks every secured frame's MAC and
//                                              freshness (auth=authentic/bad_mac/stale/...)
//
// Exit status: 0 when every line parsed (frames the protocol rejects still count as parsed),
// 1 when some line was not candump syntax (or longer than any candump line), 2 for usage
// errors, for a --key file that is missing or not a key file, and for input that cannot be
// opened or read (a directory, a missing file, a read error; the message says why).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstring>
#include <iostream>
#include <string>

#include "cli_flags.hpp"
#include "key_file.hpp"
#include "line_splitter.hpp"
#include "log_decoder.hpp"
#include "text_escape.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitMalformed = 1;
constexpr int kExitInput = 2;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Decode a candump -L log of the swarm CAN bus (file, or stdin for '-' / no argument). "
      "Frames the protocol rejects are printed as REJECTED <status>; malformed lines are "
      "reported on stderr (escaped, cut; the first 100)."};
  app.footer(
      "Exit status: 0 every line parsed, 1 some line was malformed, 2 usage error, a --key "
      "file that is missing or malformed, or input that cannot be opened or read.");
  std::string path = "-";
  bool json = false;
  bool summary = false;
  app.add_option("log", path, "candump -L log file, '-' for stdin")
      ->option_text("FILE")
      ->check(swarm::cli::non_empty());
  app.add_flag("--json", json,
               "One JSON object per frame (raw and physical value of every signal)");
  app.add_flag("--summary", summary, "Print counts per message and status to stderr at the end");
  std::string key_path;
  std::uint32_t step_ms = 20;
  double origin_s = 0.0;
  app.add_option("--key", key_path,
                 "Swarm key file (32 hex digits and a newline, as [security] key_file): check "
                 "the MAC and freshness of every secured frame (auth=...)")
      ->option_text("FILE")
      ->check(swarm::cli::non_empty());
  app.add_option("--step-ms", step_ms,
                 "With --key, for logs without Sync frames: length of the senders' tick in ms; "
                 "a frame's tick is (timestamp - origin) / step (freshness is tick based). In "
                 "a log with Sync frames the latest Sync gives the tick and timestamps are not "
                 "used")
      ->option_text("MS")
      ->check(CLI::Range(1, 255));
  app.add_option("--tick-origin", origin_s,
                 "With --key: log time (s) of tick 0, for logs without Sync frames")
      ->option_text("SECONDS")
      ->check(CLI::Range(0.0, 1.8e10));
  try {
    swarm::cli::parse(app, argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  const std::string name = path == "-" ? "<stdin>" : swarm::text::escaped_path(path, 256);
  int fd = 0;
  if (path != "-") {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      std::cerr << "swarm_decode: cannot open " << name << ": " << std::strerror(errno) << "\n";
      return kExitInput;
    }
  }
  struct stat st {};
  if (fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    std::cerr << "swarm_decode: " << name << ": is a directory, not a candump log\n";
    return kExitInput;
  }

  swarm::tools::LineSplitter splitter;
  swarm::tools::LogDecoder decoder(json, name);
  if (!key_path.empty()) {
    swarm::keys::SwarmKey key{};
    std::string problem;
    if (!swarm::keys::read_key_file(key_path, key, problem)) {
      std::cerr << "swarm_decode: --key: " << problem << "\n";
      return kExitInput;
    }
    decoder.set_verifier(std::make_unique<swarm::tools::MacVerifier>(
        key, step_ms, swarm::tools::candump_us_from_seconds(origin_s)));
    key.fill(0);
  }
  std::string out, err;
  const auto on_line = [&](std::string_view line, std::uint64_t length) {
    decoder.line(line, length, out, err);
  };
  const auto emit = [&] {
    if (!out.empty()) {
      std::cout << out;
      std::cout.flush();  // live: candump -L vcan0 | swarm_decode
      out.clear();
    }
    if (!err.empty()) {
      std::cerr << err;
      err.clear();
    }
  };
  static char buf[1 << 16];
  int read_errno = 0;
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      read_errno = errno;
      break;
    }
    if (n == 0) break;
    splitter.push(std::string_view(buf, static_cast<std::size_t>(n)), on_line);
    emit();
  }
  splitter.finish(on_line);
  emit();
  if (fd != 0) ::close(fd);

  const std::size_t malformed = decoder.malformed();
  if (summary) {
    std::cerr << "lines: " << decoder.lines() << ", frames: " << decoder.frames()
              << ", malformed lines: " << malformed << "\n";
    for (const auto& [msg, n] : decoder.per_message())
      std::cerr << "  message " << msg << ": " << n << "\n";
    for (const auto& [st_name, n] : decoder.per_status())
      std::cerr << "  status " << st_name << ": " << n << "\n";
    for (const auto& [auth, n] : decoder.per_auth())
      std::cerr << "  auth " << auth << ": " << n << "\n";
  } else if (malformed > swarm::tools::LogDecoder::kMaxReported) {
    std::cerr << "swarm_decode: " << malformed << " malformed lines in all\n";
  }
  if (!key_path.empty()) {
    const auto& a = decoder.per_auth();
    const auto get = [&a](const char* k) { return a.count(k) != 0 ? a.at(k) : std::size_t{0}; };
    if (get("authentic") == 0 && get("bad_mac") != 0) {
      std::cerr << "swarm_decode: no secured frame verified (" << get("bad_mac")
                << " bad MACs): the log was not made with this key?\n";
    }
  }
  if (read_errno != 0) {
    std::cerr << "swarm_decode: " << name << ": read error after line " << decoder.lines() << ": "
              << std::strerror(read_errno) << "\n";
    return kExitInput;
  }
  if (!std::cout) {
    std::cerr << "swarm_decode: cannot write the output\n";
    return kExitInput;
  }
  return malformed == 0 ? kExitOk : kExitMalformed;
}
