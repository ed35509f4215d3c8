#!/usr/bin/python3
"""Measures the simulator's and the firmware's speed and rewrites docs/PERFORMANCE.md's tables.

    tools/perf_report.py [--build build/default] [--doc docs/PERFORMANCE.md] [--mcu] [--quick]

Every table it writes sits between `<!-- perf_report:NAME begin -->` and
`<!-- perf_report:NAME end -->` in the document and starts with the commit (with `+dirty` when
the tree has changes), the machine (CPU model, cores, load average when the measurement
started) and the date, so a number in the docs always says where it came from. Nothing else in
the document is touched; a marker pair that is missing is an error (exit 1).

Sections:
  host   swarm_bench (google-benchmark, CPU time): controller steps per second and the whole
         simulation tick for N = 5, 16, 32, 64, the bus model.
  runs   whole swarm_sim runs, wall clock, best of --repeat: the reference scenario with and
         without trace.csv; a 64-agent V flight of 120 s on 1 and 2 threads, with the check
         that both give identical frames.log and trace.csv bytes; then one more run of it on each
         with SWARM_POOL_PROFILE=1, whose per-loop table (sim_host/worker_pool.hpp) says where
         two threads lose against one: imbalance, hand-over, work that grew, serial time.
  curve  the cost curve: V flights (no trace) for N = 5 .. 64, the 60 s run minus the 15 s run
         so start-up drops out: time per tick and per agent-step, a linear fit of the per-agent
         cost against N, and docs/perf_cost_curve.png.
  counts the deterministic counts the tests bound (heap allocations per tick in steady state,
         bus frames and bits per scenario), from the tests' own output, with their bounds.
  mcu    (with --mcu) runs the QEMU step-budget tests (ctest -L mcu -R step_budget) and embeds
         their reports: deterministic instruction counts, the same numbers the tests bound.

--quick runs a shorter form (one repetition, fewer N, shorter benchmarks) for a smoke test of
the script itself; it still writes the document, marked as quick. Wall-clock numbers are never
pass/fail: this script fails only when a program fails or the 1- and 2-thread bytes differ.
Exit status: 0 written, 1 a measurement failed or the document lacks a marker, 2 usage error.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from doc_provenance import measured_on

ROOT = Path(__file__).resolve().parent.parent


class Failure(Exception):
    pass


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise Failure(f"{' '.join(map(str, cmd))} exited {proc.returncode}:\n{proc.stderr[-2000:]}")
    return proc


def provenance(build: Path, quick: bool, doc_path: Path) -> str:
    commit = measured_on(ROOT, [doc_path, doc_path.parent / "perf_cost_curve.png"])
    model = "unknown CPU"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            model = line.split(":", 1)[1].strip()
            break
    build_type = "?"
    cache = build / "CMakeCache.txt"
    if cache.exists():
        m = re.search(r"^CMAKE_BUILD_TYPE:\w+=(\S*)", cache.read_text(), re.M)
        build_type = m.group(1) if m else "?"
    load = os.getloadavg()[0]
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return (f"_Measured by `tools/perf_report.py{' --quick' if quick else ''}` at commit "
            f"{commit}, {when}, on {model} x {os.cpu_count()} "
            f"(load average {load:.1f} at the start), {build_type} build._")


def fmt_si(v: float) -> str:
    if v >= 1e6:
        return f"{v / 1e6:.2f} M"
    if v >= 1e3:
        return f"{v / 1e3:.0f} k"
    return f"{v:.0f}"


def section_host(build: Path, quick: bool) -> str:
    bench = build / "bench" / "swarm_bench"
    out = run([str(bench), "--benchmark_format=json",
               f"--benchmark_min_time={0.05 if quick else 0.5}",
               "--benchmark_filter=BM_ControllerSteps|BM_SimulationTick|BM_BusModel"]).stdout
    rows = {}
    for b in json.loads(out)["benchmarks"]:
        rows[b["name"]] = b
    sizes = [5, 16, 32, 64]
    steps, tick, rtf = [], [], []
    for n in sizes:
        c = rows[f"BM_ControllerSteps/{n}"]
        steps.append(fmt_si(c.get("items_per_second", 0.0)))
        t = rows[f"BM_SimulationTick/{n}"]
        us = t["cpu_time"] * {"us": 1.0, "ns": 1e-3, "ms": 1e3}[t["time_unit"]]
        tick.append(f"{us:.1f} us")
        rtf.append(f"{20000.0 / us:.0f}")
    head = "| Benchmark | " + " | ".join(f"N = {n}" for n in sizes) + " |\n"
    head += "|---|" + "---:|" * len(sizes) + "\n"
    body = ("| controller steps per second (`BM_ControllerSteps`, V flight) | " + " | ".join(steps) + " |\n"
            "| whole tick: sensors, N steps, plant, bus (`BM_SimulationTick`) | " + " | ".join(tick) + " |\n"
            "| real-time factor of that tick at 20 ms | " + " | ".join(rtf) + " |\n")
    bus = rows.get("BM_BusModel")
    extra = ""
    if bus is not None:
        extra = (f"\nBus model (`BM_BusModel`, 32 nodes keeping their queues full, 1 Mbit/s): "
                 f"{fmt_si(bus.get('items_per_second', 0.0))} frames per second of host CPU time.\n")
    return "CPU times (google-benchmark), so other load on the machine slows them less than wall clock.\n\n" + head + body + extra


def v_flight(n: int, duration: float, work: Path) -> Path:
    """A straight V flight of n agents: scenarios/v_flight_16.toml with the count and length changed."""
    text = (ROOT / "scenarios" / "v_flight_16.toml").read_text()
    text = re.sub(r'^name = ".*"', f'name = "perf_v_flight_{n}"', text, count=1, flags=re.M)
    text = re.sub(r"^agents = \d+", f"agents = {n}", text, count=1, flags=re.M)
    text = re.sub(r"^duration_s = [0-9.]+", f"duration_s = {duration}", text, count=1, flags=re.M)
    path = work / f"v_flight_{n}.toml"
    path.write_text(text)
    return path


def timed_run(sim: Path, scenario: Path, out: Path, extra: list[str], repeat: int) -> float:
    return measured_run(sim, scenario, out, extra, repeat)[0]


def measured_run(sim: Path, scenario: Path, out: Path, extra: list[str], repeat: int) -> tuple[float, float]:
    """Best wall clock of `repeat` runs and the CPU time (user + system, all threads) of that run."""
    best, cpu = float("inf"), 0.0
    for _ in range(repeat):
        t0 = time.perf_counter()
        proc = subprocess.Popen([str(sim), "--scenario", str(scenario), "--out", str(out), "--quiet", *extra],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        err = proc.stderr.read() if proc.stderr else ""
        if proc.returncode != 0:
            raise Failure(f"{sim} --scenario {scenario} exited {proc.returncode}:\n{err[-2000:]}")
        if wall < best:
            best, cpu = wall, usage.ru_utime + usage.ru_stime
    return best, cpu


def digest(folder: Path, names: tuple[str, ...], skip_json_keys: tuple[str, ...] = ()) -> str:
    h = hashlib.sha256()
    for name in names:
        data = (folder / name).read_bytes()
        if name.endswith(".json") and skip_json_keys:  # e.g. the scenario's path, which differs
            doc = json.loads(data)
            for key in skip_json_keys:
                doc.pop(key, None)
            data = json.dumps(doc, sort_keys=True).encode()
        h.update(data)
    return h.hexdigest()


# The loops of a tick in the order they first run (Simulation::prepare_tick, step_controllers,
# RunRecorder::sample, Simulation::finish_tick without faults).
POOL_LOOPS = ("sensors (`World::localize`, `World::scan`)", "controller steps",
              "recorder: per-agent figures, trace rows, writing the files", "plant and frame delivery")


def pool_profile(sim: Path, scenario: Path, out: Path, threads: int) -> dict:
    """One run with SWARM_POOL_PROFILE=1: the pool's per-loop table (mean microseconds a loop), the
    totals and the involuntary context switches, as WorkerPool::print_profile() writes them."""
    env = dict(os.environ, SWARM_POOL_PROFILE="1")
    proc = run([str(sim), "--scenario", str(scenario), "--out", str(out), "--quiet", "--threads", str(threads)],
               env=env)
    loops, totals, switches = [], {}, []
    for line in proc.stderr.splitlines():
        f = line.split()
        if len(f) == 10 and f[0].isdigit():
            loops.append(dict(zip(("n", "count", "wall", "all", "busiest", "caller", "imbalance", "handover",
                                   "start"), (float(x) for x in f[1:]))))
        m = re.match(r"totals \(ms\): loops' wall ([0-9.]+), inside ranges ([0-9.]+) .*serial between loops ([0-9.]+)",
                     line)
        if m:
            totals = {"wall": float(m.group(1)), "inside": float(m.group(2)), "serial": float(m.group(3))}
        if line.startswith("context switches, involuntary:"):
            switches = [int(x) for x in re.findall(r"(\d+)(?:,|$)", line)]
    if not loops or not totals:
        raise Failure(f"{sim}: no pool profile on stderr (SWARM_POOL_PROFILE)")
    return {"loops": loops, "totals": totals, "switches": switches}


def profile_table(one: dict, two: dict, ticks: int, load: float) -> str:
    rows = []
    for k, (a, b) in enumerate(zip(one["loops"], two["loops"])):
        name = POOL_LOOPS[k] if len(one["loops"]) == len(POOL_LOOPS) else f"loop {k}"
        grown = b["all"] / a["all"] if a["all"] > 0 else 0.0
        rows.append(f"| {name} | {a['wall']:.1f} | {b['wall']:.1f} | {b['busiest']:.1f} | {b['all']:.1f} ({grown:.2f}x) "
                    f"| {b['imbalance']:.1f} | {b['handover']:.1f} | {b['start']:.1f} |")
    serial1 = one["totals"]["serial"] * 1e3 / ticks
    serial2 = two["totals"]["serial"] * 1e3 / ticks
    tick1 = (one["totals"]["wall"] + one["totals"]["serial"]) * 1e3 / ticks
    tick2 = (two["totals"]["wall"] + two["totals"]["serial"]) * 1e3 / ticks
    return ("Where two threads' time goes: one more run of the 64-agent flight on each thread count with "
            "`SWARM_POOL_PROFILE=1` (the pool times each loop with the time stamp counter; "
            f"load average {load:.1f} before them). Microseconds per loop, mean over the run's {ticks} ticks. "
            "*Busiest*: the thread that spent longest inside ranges; *both threads*: their sum, against one "
            "thread's time (above 1x: the same work took longer on two threads: caches, memory, preemption "
            "inside a range); *imbalance*: busiest minus half of both; *hand-over*: the loop's wall clock minus "
            "the busiest thread's (publishing, waking, claiming, seeing the end); *worker start*: publish to the "
            "worker's first range.\n\n"
            "| loop | 1 thread | 2 threads | busiest | both threads | imbalance | hand-over | worker start |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|\n" + "\n".join(rows) + "\n\n"
            f"Serial time between the loops (the bus arbitration, the recorder's merge): {serial1:.1f} us a tick on "
            f"one thread, {serial2:.1f} us on two; a whole tick {tick1:.1f} us and {tick2:.1f} us "
            f"({tick1 / tick2:.2f}x). Involuntary context switches (preemptions) over the run: "
            f"{', '.join(map(str, one['switches']))} on one thread, {', '.join(map(str, two['switches']))} "
            "(caller, worker) on two.\n")


def section_runs(build: Path, work: Path, repeat: int) -> str:
    sim = build / "sim_host" / "swarm_sim"
    paper = ROOT / "scenarios" / "paper.toml"
    rows = []
    simulated = 170.0
    m = re.search(r"^duration_s = ([0-9.]+)", paper.read_text(), re.M)
    if m:
        simulated = float(m.group(1))
    for label, extra in (("with trace.csv", []), ("without trace (`--no-trace`)", ["--no-trace"])):
        t, cpu = measured_run(sim, paper, work / "paper", extra, repeat)
        rows.append(f"| `scenarios/paper.toml` (5 agents, {simulated:.0f} s), {label} | 1 | {t:.2f} s | "
                    f"{simulated / t:.0f} | {cpu:.2f} s |")
    v64 = v_flight(64, 120.0, work)
    times, cpus, digests = {1: float("inf"), 2: float("inf")}, {1: 0.0, 2: 0.0}, {}
    load_before = os.getloadavg()[0]
    # Side by side: one run on 1 thread, then one on 2, repeated, so that a burst of other load
    # on the machine falls on both counts alike; the best wall clock of each is kept, with the
    # CPU time of that run.
    for _ in range(repeat):
        for threads in (1, 2):
            out = work / f"v64_t{threads}"
            t, cpu = measured_run(sim, v64, out, ["--threads", str(threads)], 1)
            if t < times[threads]:
                times[threads], cpus[threads] = t, cpu
            digests[threads] = digest(out, ("frames.log", "trace.csv", "metrics.json"), skip_json_keys=("file",))
    for threads in (1, 2):
        rows.append(f"| 64-agent V flight, 120 s, with trace | {threads} | {times[threads]:.2f} s | "
                    f"{120.0 / times[threads]:.0f} | {cpus[threads]:.2f} s |")
    if digests[1] != digests[2]:
        raise Failure("64-agent V flight: frames.log/trace.csv/metrics.json differ between --threads 1 and 2")
    table = ("| run | threads | wall clock (best of %d) | real-time factor | CPU time of that run |\n"
             "|---|---:|---:|---:|---:|\n" % repeat)
    load = os.getloadavg()[0]
    profiles = {t: pool_profile(sim, v64, work / f"v64_profile_t{t}", t) for t in (1, 2)}
    return (table + "\n".join(rows) + "\n\n"
            f"Two threads against one on the 64-agent run (runs interleaved, 1 then 2 threads, best of {repeat} each): "
            f"{times[1] / times[2]:.2f}x in wall clock, with {cpus[2] / cpus[1]:.2f}x the CPU time (load average "
            f"{load_before:.1f} before and {load:.1f} after these runs on {os.cpu_count()} cores: a load above about 0.5 "
            "means other processes hold cores, and a lockstep run whose threads meet four times a tick loses whenever "
            "one of them is preempted, so the ratio says little about an idle machine then); "
            "frames.log, trace.csv and metrics.json byte-identical (checked by the script).\n\n"
            + profile_table(profiles[1], profiles[2], 6000, load))


def section_curve(build: Path, work: Path, quick: bool, plot: Path) -> str:
    sim = build / "sim_host" / "swarm_sim"
    sizes = [5, 16, 32, 64] if quick else [5, 8, 16, 24, 32, 48, 64]
    short, long_ = (5.0, 20.0) if quick else (15.0, 60.0)
    # Two lengths of the same flight: their difference is the cost of the extra ticks alone,
    # without process start-up, scenario parsing and output set-up.
    extra_ticks = (long_ - short) / 0.02
    rows, per_tick, per_agent = [], [], []
    for n in sizes:
        reps = 1 if quick else 2
        t_short = timed_run(sim, v_flight(n, short, work), work / f"curve_{n}", ["--no-trace"], reps)
        t_long = timed_run(sim, v_flight(n, long_, work), work / f"curve_{n}", ["--no-trace"], reps)
        us_tick = max(t_long - t_short, 1e-9) / extra_ticks * 1e6
        per_tick.append(us_tick)
        per_agent.append(us_tick / n)
        rows.append(f"| {n} | {us_tick:.1f} | {us_tick / n:.2f} | {20000.0 / us_tick:.0f} |")
    # Least-squares line through the per-agent cost: a constant part (the agent's own sensing,
    # planning, plant) and a part growing with N (every neighbour's frames received and kept).
    k = len(sizes)
    mx, my = sum(sizes) / k, sum(per_agent) / k
    sxx = sum((x - mx) ** 2 for x in sizes)
    slope = sum((x - mx) * (y - my) for x, y in zip(sizes, per_agent)) / sxx if sxx else 0.0
    icpt = my - slope * mx
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
        ax[0].plot(sizes, per_tick, "o-")
        ax[0].set_xlabel("agents N")
        ax[0].set_ylabel("host time per tick (us)")
        ax[0].grid(alpha=0.3)
        ax[1].plot(sizes, per_agent, "o-", label="measured")
        ax[1].plot(sizes, [icpt + slope * x for x in sizes], "--", label=f"{icpt:.2f} + {slope:.3f} N us")
        ax[1].set_xlabel("agents N")
        ax[1].set_ylabel("per agent-step (us)")
        ax[1].legend()
        ax[1].grid(alpha=0.3)
        fig.suptitle("swarm_sim V flight, one thread, no trace")
        fig.tight_layout()
        fig.savefig(plot, dpi=90)
        plt.close(fig)
    except ImportError as e:
        raise Failure(f"matplotlib is needed for the plot: {e}")
    table = "| N | host us per tick | us per agent-step | real-time factor |\n|---:|---:|---:|---:|\n"
    return (f"V flights (`scenarios/v_flight_16.toml` with N changed), one thread, no trace, wall clock: "
            f"the difference between a {long_:.0f} s and a {short:.0f} s run, divided by the extra ticks "
            "(start-up excluded).\n\n" + table + "\n".join(rows) + "\n\n"
            f"Per agent-step, least squares: {icpt:.2f} us {'+' if slope >= 0 else '-'} {abs(slope):.4f} us x N. "
            "What does not grow with N: the agent's own sensing (ray casting against the obstacles), "
            "planning, safety layer and plant step. What does: every neighbour's frames each agent "
            "receives, checks and keeps (N - 1 senders) and the neighbours its safety layer weighs, "
            "so a whole tick grows as N^2 once that part dominates.\n\n"
            f"![cost curve]({plot.name})\n")


def grouped(v: int) -> str:
    return f"{v:,}".replace(",", " ")


def section_counts(build: Path) -> str:
    """The deterministic counts the tests bound, as the tests themselves print them."""
    bounds = json.loads((ROOT / "tests" / "data" / "perf_counts.json").read_text())
    alloc = run([str(build / "tests" / "no_heap" / "host_tick_alloc_test")]).stdout
    bus = run([str(build / "tests" / "integration" / "integration_test"), "--gtest_filter=BusBits.*"]).stdout
    rows = []
    for m in re.finditer(r"^(\S+), (\d+) thread\(s\): (\d+) allocations by the simulation, (\d+) by the recorder in (\d+) ticks$",
                         alloc, re.M):
        rows.append(f"| heap allocations, `{m.group(1)}`, {m.group(2)} thread(s), {m.group(5)} ticks in steady state | "
                    f"simulation {m.group(3)}, recorder {m.group(4)} | "
                    f"{bounds['allocations_per_1000_ticks']['simulation']}, {bounds['allocations_per_1000_ticks']['recorder']} |")
    for m in re.finditer(r"^(\S+): (\d+) frames, (\d+) bits, load (\S+)$", bus, re.M):
        b = bounds["bus_bits"][m.group(1)]
        rows.append(f"| bus, `{m.group(1)}`: frames; bits; load | {grouped(int(m.group(2)))}; "
                    f"{grouped(int(m.group(3)))}; {float(m.group(4)):.4f} | "
                    f"{grouped(b['max_frames'])}; {grouped(b['max_bits'])}; {b['max_load']} |")
    if not rows:
        raise Failure("the count tests printed nothing the script recognises")
    return ("What the tests assert (`host_tick_alloc_test`, `integration_test --gtest_filter=BusBits.*`), "
            "bounds from `tests/data/perf_counts.json`; the same counts on any machine.\n\n"
            "| count | measured | bound |\n|---|---:|---:|\n" + "\n".join(rows) + "\n")


def section_mcu(build: Path) -> str:
    run(["ctest", "--test-dir", str(build), "-R", r"^mcu\.(step_budget|step_budget_max)$",
         "--output-on-failure"], timeout=3600)
    parts = []
    for name in ("step_budget.md", "step_budget_max.md"):
        report = build / "tests" / "mcu" / name
        if not report.exists():
            raise Failure(f"{report} was not written by the mcu tests")
        parts.append(report.read_text().strip())
    return "Deterministic counts: `qemu-system-arm -icount shift=0` (tests/mcu/step_budget.sh).\n\n" + "\n\n".join(parts) + "\n"


def replace_block(doc: str, name: str, header: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- perf_report:{name} begin -->\n).*?(<!-- perf_report:{name} end -->)", re.S)
    if not pattern.search(doc):
        raise Failure(f"the document has no <!-- perf_report:{name} begin/end --> markers")
    return pattern.sub(lambda m: m.group(1) + header + "\n\n" + body + m.group(2), doc, count=1)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    p.add_argument("--build", default=str(ROOT / "build" / "default"), help="build tree (default build/default)")
    p.add_argument("--doc", default=str(ROOT / "docs" / "PERFORMANCE.md"), help="document to rewrite")
    p.add_argument("--mcu", action="store_true", help="also run the QEMU step-budget tests and embed their reports")
    p.add_argument("--quick", action="store_true", help="short form, for a smoke test of the script")
    p.add_argument("--repeat", type=int, default=3, help="repetitions of each whole run (best is kept)")
    args = p.parse_args()
    build, doc_path = Path(args.build), Path(args.doc)
    if args.repeat < 1:
        p.error("--repeat must be at least 1")
    for exe in (build / "bench" / "swarm_bench", build / "sim_host" / "swarm_sim"):
        if not exe.exists():
            p.error(f"{exe} not found: build the tree first (cmake --build --preset default)")
    if not doc_path.exists():
        p.error(f"{doc_path} not found")
    repeat = 1 if args.quick else args.repeat
    header = provenance(build, args.quick, doc_path)
    doc = doc_path.read_text()
    try:
        with tempfile.TemporaryDirectory(prefix="perf_report_") as tmp:
            work = Path(tmp)
            steps = [("host", lambda: section_host(build, args.quick)),
                     ("runs", lambda: section_runs(build, work, repeat)),
                     ("curve", lambda: section_curve(build, work, args.quick, doc_path.parent / "perf_cost_curve.png"))]
            steps.append(("counts", lambda: section_counts(build)))
            if args.mcu:
                steps.append(("mcu", lambda: section_mcu(build)))
            for i, (name, make) in enumerate(steps, 1):
                print(f"perf_report: [{i}/{len(steps)}] {name}", file=sys.stderr, flush=True)
                doc = replace_block(doc, name, header, make())
    except Failure as e:
        print(f"perf_report: error: {e}", file=sys.stderr)
        return 1
    doc_path.write_text(doc)
    print(f"perf_report: wrote {doc_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
