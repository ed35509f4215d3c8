#pragma once
// Generators for the artefacts derived from can_protocol/message_set.hpp: the DBC file and
// the generated tables of docs/PROTOCOL.md.
#include <ostream>
#include <string>

namespace swarm::tools {

// Shortest decimal text that reads back as `v` (fixed notation, never "0.00999999").
std::string dbc_number(double v);

// The complete DBC file.
void write_dbc(std::ostream& os);

// The message, signal and bus-load tables, in Markdown (the generated section of
// docs/PROTOCOL.md, between its BEGIN/END GENERATED markers).
void write_markdown(std::ostream& os);

}  // namespace swarm::tools
