#pragma once
// Checks of command-line values shared by the user-facing programs (swarm_sim, swarm_node,
// swarm_pil_record, swarm_pil_check, swarm_decode, swarm_dbc), for what CLI11's own checks let
// through: NaN passes CLI::Range and CLI::PositiveNumber (every comparison with it is false),
// infinities pass CLI::PositiveNumber, and an empty string is a value like any other.
// Values that stand for scenario keys (--seed, --duration, --algorithm, --agents) are not
// checked here but by the scenario reader itself (sim_host/scenario.hpp, ScenarioOverride),
// so the scenario's limits are the flags' limits.
#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <string>

#include "text_escape.hpp"

namespace swarm::cli {

// The value must not be empty ("--out ''" is a mistake, not "the default").
inline CLI::Validator non_empty() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        return value.empty() ? "must not be empty" : std::string{};
      },
      "NONEMPTY");
}

// A finite decimal number in [lo, hi] (or (lo, hi] when lo_open), read with from_chars: no
// leading blanks, nothing after the number.
inline CLI::Validator number_in(double lo, double hi, bool lo_open = false) {
  const auto text = [](double v) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
  };
  const std::string range = std::string(lo_open ? "> " : ">= ") + text(lo) + " and <= " + text(hi);
  return CLI::Validator(
      [lo, hi, lo_open, range](std::string& value) -> std::string {
        double v = 0.0;
        const char* end = value.data() + value.size();
        const auto r = std::from_chars(value.data(), end, v);
        if (value.empty() || r.ec != std::errc{} || r.ptr != end) {
          return "must be a number (got " + text::quoted(value) + ")";
        }
        if (!std::isfinite(v)) return "must be a finite number (got " + text::quoted(value) + ")";
        const bool above = lo_open ? v > lo : v >= lo;
        if (!above || v > hi) return "must be " + range + " (got " + text::quoted(value) + ")";
        return {};
      },
      "NUMBER in " + std::string(lo_open ? "(" : "[") + text(lo) + ", " + text(hi) + "]");
}

// CLI11's parse with one change of order: an argument nobody expected is reported before
// anything its presence may have caused. CLI11 checks values and required options first and
// the leftovers last, so "swarm_sim --bogus" said only "--scenario is required", hiding the
// typo that is the real mistake. Requests for help still win.
inline void parse(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    throw;
  } catch (const CLI::CallForAllHelp&) {
    throw;
  } catch (const CLI::CallForVersion&) {
    throw;
  } catch (const CLI::ParseError&) {
    if (!app.get_allow_extras() && app.remaining_size(true) > 0) {
      throw CLI::ExtrasError(app.get_name(), app.remaining(true));
    }
    throw;
  }
}

}  // namespace swarm::cli
