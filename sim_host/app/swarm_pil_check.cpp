// swarm_pil_check: the host side's verdicts on processor-in-the-loop runs (docs/MCU.md).
//
//   swarm_pil_check compare TRACE RESULT   outputs of the image == outputs recorded, bit for bit
//   swarm_pil_check replay TRACE           the same check against a replay on the host
//   swarm_pil_check budget RESULT...       instructions per step against the control period
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "cli_flags.hpp"
#include "sim_host/pil.hpp"

namespace {

namespace pil = swarm::sim::pil;

constexpr int kExitOk = 0;
constexpr int kExitFail = 1;  // outputs differ, or over budget
constexpr int kExitUsage = 2;

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void print_outputs(const char* who, const swarm::pil::TickOutputs& o) {
  std::printf(
      "  %s: %u frame(s) taken, %u command(s), setpoint vx %.9g vy %.9g heading %.9g; %u "
      "frame(s) sent, %u refused\n",
      who, static_cast<unsigned>(o.rx_taken), static_cast<unsigned>(o.motion_commands),
      static_cast<double>(o.setpoint.vx_mps), static_cast<double>(o.setpoint.vy_mps),
      static_cast<double>(o.setpoint.heading_rad), static_cast<unsigned>(o.tx_count),
      static_cast<unsigned>(o.tx_refused));
  for (std::size_t i = 0; i < o.tx_count; ++i) {
    const swarm::can::WireFrame& f = o.tx[i];
    std::printf(f.fd ? "    %08X##1" : "    %08X#", static_cast<unsigned>(f.id));
    for (std::size_t b = 0; b < f.bytes() && b < f.data.size(); ++b) {
      std::printf("%02X", static_cast<unsigned>(f.data[b]));
    }
    std::printf("\n");
  }
}

int report_comparison(const pil::TraceFile& trace, const pil::ResultFile& result,
                      const std::string& what, const std::vector<std::string>& required_modes) {
  const pil::Comparison c = pil::compare(trace, result);
  const std::vector<pil::ModeSpan> spans = pil::mode_spans(trace);
  std::printf("agent %u, modes over the trace: %s\n", static_cast<unsigned>(trace.config.id),
              pil::describe(spans).c_str());
  if (!pil::has_sequence(spans, required_modes)) {
    std::string want;
    for (const std::string& m : required_modes) want += (want.empty() ? "" : ", ") + m;
    std::printf("NOT COVERED: the trace does not go through the modes %s in this order\n",
                want.c_str());
    return kExitFail;
  }
  std::printf("agent %u, %s: %s\n", static_cast<unsigned>(trace.config.id), what.c_str(),
              pil::describe(c).c_str());
  if (c.first_index) {
    print_outputs("expected", trace.outputs[*c.first_index]);
    print_outputs("got     ", result.outputs[*c.first_index]);
  }
  if (c.identical()) {
    std::printf("IDENTICAL: every output of all %zu ticks matches bit for bit\n", c.compared);
    return kExitOk;
  }
  return kExitFail;
}

std::string stem(const std::string& path) {
  std::string s = path.substr(path.find_last_of('/') + 1);
  const auto dot = s.find_last_of('.');
  return dot == std::string::npos ? s : s.substr(0, dot);
}

struct BudgetOptions {
  double core_hz = 168e6;
  double cpi = 1.5;
  double fraction = 0.2;
  double target = 0;            // a tighter share the report states as met or not (0: none)
  double max_instructions = 0;  // regression bound on every run's worst step (0: none)
  unsigned icount_shift = 0;
  std::string report;
  std::string title = "Step budget";
};

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const std::size_t k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, k == 0 ? 0 : k - 1)];
}

int budget(const std::vector<std::string>& files, const BudgetOptions& o) {
  std::string md;
  char line[512];
  md += "# " + o.title + "\n\n";
  std::snprintf(line, sizeof line,
                "Instructions per AgentController::step() under `qemu-system-arm -icount "
                "shift=%u` (one instruction per %u ns of virtual time, read from SysTick on the "
                "processor clock). Budget: %.0f %% of the control period on a %.0f MHz "
                "Cortex-M4 at an assumed %.2f cycles per instruction.\n\n",
                o.icount_shift, 1u << o.icount_shift, o.fraction * 100, o.core_hz / 1e6, o.cpi);
  md += line;
  if (o.target > 0) {
    std::snprintf(line, sizeof line,
                  "Target: %.0f %% of the period (column \"target\": met or not; not a "
                  "failure).\n\n",
                  o.target * 100);
    md += line;
  }
  if (o.max_instructions > 0) {
    std::snprintf(line, sizeof line,
                  "Regression bound: every run's worst step at most %.0f instructions.\n\n",
                  o.max_instructions);
    md += line;
  }
  md +=
      "| run | ticks | min | median | p90 | p99 | max | worst tick | max cycles | budget cycles "
      "| used | CPI limit | target |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  bool all_ok = true;
  double worst = 0;
  std::string worst_run, histograms;
  for (const std::string& f : files) {
    const pil::ResultFile r = pil::read_result_file(f);
    if (r.header.meter_hz == 0 || r.header.tick_period_us == 0 || r.step_counts.empty()) {
      throw std::runtime_error(f + ": no step counts (meter_hz 0: not a run on the image?)");
    }
    if (r.trailer.status != swarm::pil::RunStatus::Ok) {
      throw std::runtime_error(f + ": the replay did not complete");
    }
    // Virtual nanoseconds per meter count, over nanoseconds per instruction.
    const double instr_per_count =
        1e9 / static_cast<double>(r.header.meter_hz) / static_cast<double>(1u << o.icount_shift);
    std::vector<double> instr;
    instr.reserve(r.step_counts.size());
    std::size_t worst_k = 0;
    for (std::size_t k = 0; k < r.step_counts.size(); ++k) {
      instr.push_back(static_cast<double>(r.step_counts[k]) * instr_per_count);
      if (r.step_counts[k] > r.step_counts[worst_k]) worst_k = k;
    }
    std::vector<double> sorted = instr;
    std::sort(sorted.begin(), sorted.end());
    const double max_i = sorted.back();
    const double period_s = static_cast<double>(r.header.tick_period_us) * 1e-6;
    const double budget_cycles = o.fraction * o.core_hz * period_s;
    const double max_cycles = max_i * o.cpi;
    const bool within_bound = o.max_instructions <= 0 || max_i <= o.max_instructions;
    const bool ok = max_cycles <= budget_cycles && within_bound;
    const double target_cycles = o.target * o.core_hz * period_s;
    const char* target = o.target <= 0 ? "" : (max_cycles <= target_cycles ? "met" : "not met");
    all_ok = all_ok && ok;
    if (max_i > worst) {
      worst = max_i;
      worst_run = stem(f);
    }
    std::snprintf(line, sizeof line,
                  "| %s | %zu | %.0f | %.0f | %.0f | %.0f | %.0f | %u | %.0f | %.0f | %.1f %% | "
                  "%.2f | %s |%s%s\n",
                  stem(f).c_str(), instr.size(), sorted.front(), percentile(sorted, 0.5),
                  percentile(sorted, 0.9), percentile(sorted, 0.99), max_i, r.ticks[worst_k],
                  max_cycles, budget_cycles, 100.0 * max_cycles / budget_cycles,
                  budget_cycles / max_i, target,
                  max_cycles <= budget_cycles ? "" : " **over budget**",
                  within_bound ? "" : " **over the regression bound**");
    md += line;
    // Histogram in ten equal bins up to the budget in instructions (and one beyond).
    const double budget_instr = budget_cycles / o.cpi;
    std::vector<std::size_t> bins(11, 0);
    for (double v : instr) {
      const auto b = static_cast<std::size_t>(v / budget_instr * 10.0);
      ++bins[std::min<std::size_t>(b, 10)];
    }
    histograms += "\n" + stem(f) + ": steps by share of the budget\n\n```\n";
    for (std::size_t b = 0; b < bins.size(); ++b) {
      if (b == 10) {
        std::snprintf(line, sizeof line, "  >100 %%   %6zu\n", bins[b]);
      } else {
        std::snprintf(
            line, sizeof line, "%4zu-%3zu %%  %6zu %s\n", b * 10, b * 10 + 10, bins[b],
            std::string(
                bins[b] == 0 ? 0 : 1 + bins[b] * 50 / std::max<std::size_t>(1, instr.size()), '#')
                .c_str());
      }
      histograms += line;
    }
    histograms += "```\n";
  }
  std::snprintf(line, sizeof line,
                "\nWorst step: %.0f instructions (%s). CPI limit: the cycles per instruction at "
                "which that step would use exactly the budget.\n",
                worst, worst_run.c_str());
  md += line;
  md += histograms;
  std::fputs(md.c_str(), stdout);
  if (!o.report.empty()) {
    std::ofstream out(o.report);
    out << md;
    if (!out) throw std::runtime_error(o.report + ": cannot write");
  }
  std::printf("%s\n", all_ok ? "WITHIN BUDGET" : "OVER BUDGET");
  return all_ok ? kExitOk : kExitFail;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Verdicts on processor-in-the-loop runs of swarm_fw_pil.elf (docs/MCU.md)."};
  app.footer("Exit status: 0 pass, 1 outputs differ or over budget, 2 usage or file error.");
  app.require_subcommand(1);

  std::string trace_path, result_path;
  std::vector<std::string> modes;
  const char* modes_help =
      "fail unless the agent broadcast these modes in this order (comma-separated DBC names: "
      "formation, reshape, queue, turn_back, ...)";
  namespace cli = swarm::cli;
  auto* cmp = app.add_subcommand("compare", "image outputs against the trace's, bit for bit");
  cmp->add_option("trace", trace_path, "trace (swarm_pil_record)")
      ->required()
      ->check(cli::non_empty());
  cmp->add_option("result", result_path, "result (swarm_fw_pil.elf)")
      ->required()
      ->check(cli::non_empty());
  cmp->add_option("--require-modes", modes, modes_help)->delimiter(',');

  auto* rep = app.add_subcommand("replay", "replay a trace on the host and compare");
  rep->add_option("trace", trace_path, "trace (swarm_pil_record)")
      ->required()
      ->check(cli::non_empty());
  rep->add_option("--require-modes", modes, modes_help)->delimiter(',');

  BudgetOptions bo;
  std::vector<std::string> results;
  auto* bud = app.add_subcommand("budget", "instructions per step against the control period");
  bud->add_option("results", results, "result files (swarm_fw_pil.elf)")
      ->required()
      ->check(cli::non_empty());
  // Wider than any Cortex-M, narrow enough that NaN, zero and absurd values are refused.
  bud->add_option("--core-hz", bo.core_hz, "clock of the target core, Hz (1e3 to 1e10)")
      ->check(cli::number_in(1e3, 1e10))
      ->capture_default_str();
  bud->add_option("--cpi", bo.cpi, "assumed cycles per instruction (> 0 and <= 100)")
      ->check(cli::number_in(0.0, 100.0, true))
      ->capture_default_str();
  bud->add_option("--fraction", bo.fraction,
                  "share of the control period a step may use (> 0 and <= 1)")
      ->check(cli::number_in(0.0, 1.0, true))
      ->capture_default_str();
  bud->add_option("--target", bo.target,
                  "a tighter share of the period the report states as met or not (0 to 1)")
      ->check(cli::number_in(0.0, 1.0))
      ->capture_default_str();
  bud->add_option("--max-instructions", bo.max_instructions,
                  "fail when any run's worst step exceeds this many instructions (0: no bound)")
      ->check(cli::number_in(0.0, 1e9))
      ->capture_default_str();
  // QEMU accepts -icount shift=0..10 (MAX_ICOUNT_SHIFT).
  bud->add_option("--icount-shift", bo.icount_shift, "QEMU -icount shift of the runs (0 to 10)")
      ->check(CLI::Range(0u, 10u))
      ->capture_default_str();
  bud->add_option("--report", bo.report, "also write the report (Markdown) here")
      ->check(cli::non_empty());
  bud->add_option("--title", bo.title, "report heading")
      ->check(cli::non_empty())
      ->capture_default_str();

  try {
    swarm::cli::parse(app, argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  try {
    if (cmp->parsed()) {
      return report_comparison(pil::read_trace_file(trace_path), pil::read_result_file(result_path),
                               "image vs trace", modes);
    }
    if (rep->parsed()) {
      const pil::TraceFile trace = pil::read_trace_file(trace_path);
      return report_comparison(trace, pil::replay_on_host(read_bytes(trace_path)),
                               "host replay vs trace", modes);
    }
    return budget(results, bo);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarm_pil_check: %s\n", e.what());
    return kExitUsage;
  }
}
