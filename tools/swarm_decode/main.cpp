// swarm_decode: decodes a `candump -L` log of the swarm bus, one line per frame.
//
//   candump -L vcan0 | swarm_decode            live, flushed line by line
//   swarm_decode --json run.log > run.jsonl    one JSON object per frame
//
// Exit status: 0 when every line parsed (frames the protocol rejects still count as parsed),
// 1 when some line was not candump syntax, 2 for usage errors.
#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "candump_format.hpp"
#include "decode_output.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "Decode a candump -L log of the swarm CAN bus (file, or stdin for '-' / no argument). "
      "Frames the protocol rejects are printed as REJECTED <status>; malformed lines are "
      "reported on stderr."};
  std::string path = "-";
  bool json = false;
  bool summary = false;
  app.add_option("log", path, "candump -L log file, '-' for stdin")->option_text("FILE");
  app.add_flag("--json", json,
               "One JSON object per frame (raw and physical value of every signal)");
  app.add_flag("--summary", summary, "Print counts per message and status to stderr at the end");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  std::ifstream file;
  std::istream* in = &std::cin;
  if (path != "-") {
    file.open(path);
    if (!file) {
      std::cerr << "swarm_decode: cannot open " << path << "\n";
      return 2;
    }
    in = &file;
  }

  std::map<std::string, std::size_t> per_message;
  std::map<std::string, std::size_t> per_status;
  std::size_t frames = 0;
  std::size_t malformed = 0;
  std::size_t line_no = 0;
  std::string line;
  swarm::tools::CandumpRecord rec;
  std::string error;
  while (std::getline(*in, line)) {
    ++line_no;
    if (swarm::tools::is_blank_line(line)) continue;
    if (!swarm::tools::parse_candump_line(line, rec, error)) {
      ++malformed;
      std::cerr << (path == "-" ? "<stdin>" : path) << ":" << line_no
                << ": malformed line: " << error << "\n";
      continue;
    }
    ++frames;
    const swarm::tools::DecodeResult r = swarm::tools::decode_record(rec);
    ++per_status[r.status];
    if (r.spec != nullptr) ++per_message[r.spec->name];
    if (json) {
      std::cout << swarm::tools::json_record(rec, r, line_no).dump() << "\n";
    } else {
      std::cout << swarm::tools::human_line(rec, r) << "\n";
    }
    std::cout.flush();
  }

  if (summary) {
    std::cerr << "lines: " << line_no << ", frames: " << frames
              << ", malformed lines: " << malformed << "\n";
    for (const auto& [name, n] : per_message)
      std::cerr << "  message " << name << ": " << n << "\n";
    for (const auto& [name, n] : per_status) std::cerr << "  status " << name << ": " << n << "\n";
  }
  return malformed == 0 ? 0 : 1;
}
