// What a run leaves in its folder (sim_host/run_outputs.hpp): SHA-256 against FIPS 180-4's
// examples, the run identity, the manifest over every output, nothing of an earlier run left,
// and a run stopped by a signal ending at a tick boundary with whole files that say so.
#include <gtest/gtest.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>

#include "sim_host/fixed_format.hpp"
#include "sim_host/hashed_file.hpp"
#include "sim_host/interrupt.hpp"
#include "sim_host/run.hpp"
#include "sim_host/run_outputs.hpp"
#include "sim_host/scenario.hpp"
#include "sim_host/sha256.hpp"
#include "sim_host/simulation.hpp"

namespace swarm::sim {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json json_of(const fs::path& p) {
  return nlohmann::json::parse(slurp(p));
}

std::string fresh_dir(const std::string& name) {
  const fs::path p = fs::path(SWARM_TEST_OUT_DIR) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

Scenario v5(double duration_s) {
  Scenario s = load_scenario(std::string(SWARM_SOURCE_DIR) + "/scenarios/v_flight_5.toml", 64);
  s.duration_s = duration_s;
  return s;
}

// FIPS 180-4 / NIST CSRC examples; the last is also checked through many small updates.
TEST(Sha256, StandardExamples) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjkl"
                       "mnopqklmnopqrlmnopqrsmnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  const std::string million(1000000, 'a');
  EXPECT_EQ(sha256_hex(million),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  Sha256 h;
  for (std::size_t i = 0; i < million.size(); i += 7) h.update(million.substr(i, 7));
  EXPECT_EQ(h.hex(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(RunIdentity, SameConfigurationSameIdOtherSeedOtherId) {
  const Scenario a = v5(10);
  Scenario b = a;
  const nlohmann::json ia = run_identity(a);
  EXPECT_EQ(ia, run_identity(b));
  EXPECT_EQ(ia["id"].get<std::string>().size(), 16u);
  EXPECT_EQ(ia["scenario_sha256"], sha256_hex(slurp(a.path)));
  b.seed += 1;
  EXPECT_NE(ia["id"], run_identity(b)["id"]);
  b = a;
  b.duration_s = 11;
  EXPECT_NE(ia["id"], run_identity(b)["id"]);
  b = a;
  b.algorithm = Algorithm::SenseAvoid;
  EXPECT_NE(ia["id"], run_identity(b)["id"]);
  b = a;
  b.source_sha256 = sha256_hex("another file");
  EXPECT_NE(ia["id"], run_identity(b)["id"]);
  EXPECT_EQ(ia["version"], build_version());
}

TEST(RunIdentity, PlannedTicksAreTheSimulations) {
  for (const double d : {0.01, 0.02, 0.03, 1.0, 10.01, 170.0, 99999.99}) {
    Scenario s = v5(d);
    EXPECT_EQ(planned_ticks(s), Simulation(s, {}).total_ticks()) << d;
  }
}

// Every output listed with its size and digest; metrics.json and the manifest carry one run.
TEST(RunOutputs, ManifestCoversEveryOutput) {
  RecorderOptions o;
  o.out_dir = fresh_dir("outputs_manifest");
  const nlohmann::json m = run_scenario(v5(2), {}, o);
  const fs::path dir = o.out_dir;
  const nlohmann::json man = json_of(dir / "manifest.json");
  EXPECT_EQ(man["format"], kManifestFormat);
  EXPECT_EQ(man["run"], m["run"]);
  EXPECT_EQ(json_of(dir / "metrics.json")["run"], m["run"]);
  EXPECT_EQ(m["run"]["end"], "complete");
  EXPECT_EQ(m["run"]["ticks"], 100);
  EXPECT_EQ(m["run"]["planned_ticks"], 100);
  ASSERT_EQ(man["files"].size(), 3u);
  for (const char* f : {"frames.log", "trace.csv", "metrics.json"}) {
    const std::string bytes = slurp(dir / f);
    EXPECT_EQ(man["files"][f]["bytes"], bytes.size()) << f;
    EXPECT_EQ(man["files"][f]["sha256"], sha256_hex(bytes)) << f;
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

// The trace's number format against std::to_chars, the oracle: random values of every size
// the trace holds and far beyond, values a hair either side of every rounding tie, exact ties,
// signed zeros, tiny and huge values, infinities and NaN, at precisions 0 to 9 (and one beyond,
// which goes to to_chars).
TEST(RunOutputs, FixedFormatIsToCharsFixed) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-30, 60);
  std::vector<double> values = {
      0.0,      -0.0,      0.5,         1.5,       2.5,    -0.5,
      1e-300,   -1e-300,   4.9e-324,    1e300,     -1e300, 9.99995,
      9.99996,  0.00005,   -0.00005,    123.45675, 1e15,   4503599627370496.0,
      HUGE_VAL, -HUGE_VAL, std::nan("")};
  for (int i = 0; i < 300000; ++i) values.push_back(unit(rng) * std::ldexp(1.0, exponent(rng)));
  for (int i = 0; i < 100000; ++i) {
    // k / 10^p + a few ulps: next to the ties and the carries of 4-digit trace fields.
    const double tie = (std::floor(unit(rng) * 1e7) + 0.5) / 1e4;
    double v = tie;
    for (int k = 0; k < 3; ++k) v = std::nextafter(v, INFINITY);
    values.push_back(v);
    v = tie;
    for (int k = 0; k < 3; ++k) v = std::nextafter(v, -INFINITY);
    values.push_back(v);
    values.push_back(tie);
  }
  char want[400];
  char got[400];
  std::size_t checked = 0;
  for (const double v : values) {
    for (int precision = 0; precision <= 10; ++precision) {
      const auto w =
          std::to_chars(want, want + sizeof want, v, std::chars_format::fixed, precision);
      char* g = format_fixed(got, got + sizeof got, v, precision);
      ASSERT_EQ(std::string(got, g), std::string(want, w.ptr)) << v << " at " << precision;
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000000u);
}

// The recorder's files digest what they write (the manifest takes those digests): writes
// smaller and larger than the buffer and across its end give the file the same bytes, and the
// digest is the file's as read back.
TEST(RunOutputs, HashedFileDigestsWhatItWrote) {
  for (const std::size_t buffer : {std::size_t{1}, std::size_t{7}, std::size_t{1} << 16}) {
    const fs::path p = fs::path(fresh_dir("outputs_hashed")) / "out.txt";
    HashedFileBuf file(buffer);
    ASSERT_TRUE(file.open(p.string()));
    std::ostream out(&file);
    std::string expected;
    for (int i = 0; i < 300; ++i) {
      const std::string piece = std::string(static_cast<std::size_t>(i % 23), 'a' + i % 26) + "\n";
      out << piece;
      expected += piece;
    }
    const std::string big(100000, 'z');
    out << big;
    expected += big;
    out.put('!');
    expected += '!';
    ASSERT_TRUE(out.good());
    ASSERT_TRUE(file.close());
    const FileDigest d = file.digest();
    EXPECT_EQ(slurp(p), expected) << buffer;
    EXPECT_EQ(d.bytes, expected.size()) << buffer;
    EXPECT_EQ(d.sha256, sha256_hex(expected)) << buffer;
  }
}

// An earlier run's files do not survive beside a new run's; other files are left alone.
TEST(RunOutputs, NothingOfAnEarlierRunSurvives) {
  RecorderOptions o;
  o.out_dir = fresh_dir("outputs_stale");
  const fs::path dir = o.out_dir;
  for (const char* f :
       {"trace.csv", "metrics.json", "manifest.json", "frames.log.partial", "metrics.json.tmp",
        "live.json", "hosted.json", "node_12.json", "node_3.log", "notes.txt", "node_x.log"}) {
    std::ofstream(dir / f) << "stale\n";
  }
  const std::vector<std::string> removed = remove_earlier_outputs(o.out_dir, true);
  EXPECT_EQ(removed.size(), 9u);
  o.trace = false;
  run_scenario(v5(1), {}, o);
  EXPECT_FALSE(fs::exists(dir / "trace.csv"));
  EXPECT_FALSE(fs::exists(dir / "live.json"));
  EXPECT_FALSE(fs::exists(dir / "node_12.json"));
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  EXPECT_TRUE(fs::exists(dir / "node_x.log"));
  const nlohmann::json man = json_of(dir / "manifest.json");
  EXPECT_FALSE(man["files"].contains("trace.csv"));
  EXPECT_NE(slurp(dir / "metrics.json"), "stale\n");

  // The recorder alone clears its own files (a stale trace.csv with --no-trace).
  std::ofstream(dir / "trace.csv") << "stale\n";
  run_scenario(v5(1), {}, o);
  EXPECT_FALSE(fs::exists(dir / "trace.csv"));
}

// A signal's request ends the run after the tick it is in: every file ends with that tick.
TEST(RunOutputs, InterruptEndsAtATickBoundary) {
  RecorderOptions o;
  o.out_dir = fresh_dir("outputs_interrupt");
  const fs::path dir = o.out_dir;
  std::ofstream(dir / "metrics.json") << "{\"stale\": true}\n";
  clear_interrupt();
  const auto observer = [](const Simulation& sim) {
    if (sim.tick() == 37) request_interrupt();  // as the handler does, between two ticks
    return true;
  };
  const nlohmann::json m = run_scenario(v5(10), {}, o, observer);
  clear_interrupt();
  EXPECT_EQ(m["run"]["end"], "interrupted");
  EXPECT_EQ(m["run"]["ticks"], 37);
  EXPECT_EQ(m["run"]["planned_ticks"], 500);
  EXPECT_EQ(m["ticks"], 37);
  const nlohmann::json on_disk = json_of(dir / "metrics.json");
  EXPECT_EQ(on_disk["run"]["end"], "interrupted");
  EXPECT_FALSE(on_disk.contains("stale"));

  // trace.csv: a header and 5 rows for each of ticks 0..36, the last line whole.
  const std::string trace = slurp(dir / "trace.csv");
  ASSERT_FALSE(trace.empty());
  EXPECT_EQ(trace.back(), '\n');
  std::size_t rows = 0;
  for (const char c : trace) rows += c == '\n' ? 1 : 0;
  EXPECT_EQ(rows, 1u + 37u * 5u);
  const std::size_t last = trace.rfind('\n', trace.size() - 2);
  EXPECT_EQ(trace.substr(last + 1, 3), "36,");
  const std::string log = slurp(dir / "frames.log");
  EXPECT_EQ(log.back(), '\n');
  // The last frame completed before the end of tick 36, i.e. before t = 0.74 s.
  const std::size_t log_last = log.rfind('\n', log.size() - 2);
  const double t = std::stod(log.substr(log_last + 2, 17));
  EXPECT_LT(t, 0.74);
  const nlohmann::json man = json_of(dir / "manifest.json");
  EXPECT_EQ(man["run"]["end"], "interrupted");
  EXPECT_EQ(man["files"]["trace.csv"]["sha256"], sha256_hex(trace));
}

// Two signals before the run reads the first (`timeout` forwards SIGINT to its child, then
// to its process group) are one request: the run still ends at a tick boundary with whole
// outputs. A signal after the run has read the request ends the process at once.
TEST(RunOutputs, ADuplicateSignalBeforeTheRunReadsTheFirstIsOneRequest) {
  {
    InterruptGuard guard;
    ASSERT_EQ(std::raise(SIGINT), 0);
    ASSERT_EQ(std::raise(SIGINT), 0);  // with SA_RESETHAND this one killed the process
    EXPECT_TRUE(interrupt_requested());
  }
  clear_interrupt();
}

// timeout's second copy can come after the run has read the first and is writing its
// outputs (vcan.interrupt on a loaded CI machine: live.json and the manifest lost). Within the
// window it is the same request; after it, a signal ends the process at once.
TEST(RunOutputs, ACopyAfterTheRunReadTheFirstIsStillOneRequestWithinTheWindow) {
  {
    InterruptGuard guard;
    ASSERT_EQ(std::raise(SIGINT), 0);
    ASSERT_TRUE(interrupt_requested());  // the run has read it
    ASSERT_EQ(std::raise(SIGTERM), 0);   // a late copy (either signal): the process lives on
    ASSERT_EQ(std::raise(SIGINT), 0);
    EXPECT_TRUE(interrupt_requested());
  }
  clear_interrupt();
  EXPECT_EXIT(
      {
        InterruptGuard guard;
        std::raise(SIGINT);
        if (interrupt_requested()) {
          std::this_thread::sleep_for(std::chrono::milliseconds(kDuplicateWindowMs + 50));
          std::raise(SIGINT);  // a second request, past the window: at once
        }
        std::exit(0);
      },
      testing::KilledBySignal(SIGINT), "");
  EXPECT_EXIT(
      {
        InterruptGuard guard;
        std::raise(SIGINT);
        std::this_thread::sleep_for(std::chrono::milliseconds(kDuplicateWindowMs + 50));
        std::raise(SIGINT);  // past the window but the run has not read the first: one request
        std::exit(interrupt_requested() ? 3 : 4);
      },
      testing::ExitedWithCode(3), "");
}

// An observer that stops the run: "stopped", not "complete".
TEST(RunOutputs, StoppedRunSaysSo) {
  RecorderOptions o;
  o.out_dir = fresh_dir("outputs_stopped");
  const nlohmann::json m =
      run_scenario(v5(10), {}, o, [](const Simulation& sim) { return sim.tick() < 10; });
  EXPECT_EQ(m["run"]["end"], "stopped");
  EXPECT_EQ(m["run"]["ticks"], 10);
}

TEST(RunOutputs, AtomicWriteLeavesNoTemporaryFile) {
  const std::string dir = fresh_dir("outputs_atomic");
  write_file_atomically(dir + "/x.json", "{}\n");
  EXPECT_EQ(slurp(dir + "/x.json"), "{}\n");
  EXPECT_FALSE(fs::exists(dir + "/x.json.tmp"));
  EXPECT_THROW(write_file_atomically(dir + "/no/such/dir/x.json", "{}"), std::runtime_error);
}

}  // namespace
}  // namespace swarm::sim
