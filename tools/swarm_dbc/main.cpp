// swarm_dbc: prints the DBC file (or the PROTOCOL.md tables) of the swarm message set.
#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli_flags.hpp"
#include "generate.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "Generate the DBC file of the swarm CAN message set (can_protocol/message_set.hpp), or "
      "with --markdown the generated tables of docs/PROTOCOL.md."};
  std::string output;
  bool markdown = false;
  app.add_option("-o,--output", output, "Write to FILE instead of stdout ('-': stdout)")
      ->option_text("FILE")
      ->check(swarm::cli::non_empty());
  app.add_flag("--markdown", markdown, "Print the PROTOCOL.md message and bus-load tables");
  try {
    swarm::cli::parse(app, argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  std::ostringstream text;
  if (markdown) {
    swarm::tools::write_markdown(text);
  } else {
    swarm::tools::write_dbc(text);
  }
  if (output.empty() || output == "-") {
    std::cout << text.str();
    return std::cout.good() ? 0 : 1;
  }
  std::ofstream out(output, std::ios::binary);
  out << text.str();
  out.close();
  if (!out) {
    std::cerr << "swarm_dbc: cannot write " << output << "\n";
    return 1;
  }
  return 0;
}
