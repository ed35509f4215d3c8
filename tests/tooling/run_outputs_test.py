#!/usr/bin/python3
"""swarm_sim's outputs as a user meets them: a signal ends the run at a tick boundary with whole
files that say so (exit 130); nothing of an earlier run survives; manifest.json names every
output's size and SHA-256 (checked here with hashlib, independently of swarm_sim's own
SHA-256); a run that breaks a safety bound exits 7 with a summary line --quiet keeps; and
tools/swarm_report.py refuses a folder that mixes runs and flags one that did not complete.

    run_outputs_test.py --sim swarm_sim --report tools/swarm_report.py --scenario paper.toml
                        --bound-broken tests/tooling/data/bound_broken.toml --work DIR
"""

import argparse
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def load(path):
    with open(path) as f:
        return json.load(f)


def digest(path):
    with open(path, "rb") as f:
        b = f.read()
    return len(b), hashlib.sha256(b).hexdigest()


def manifest_matches(d):
    """The manifest lists exactly the run's outputs and each matches, by hashlib."""
    m = load(os.path.join(d, "manifest.json"))
    for name, want in m["files"].items():
        size, sha = digest(os.path.join(d, name))
        if size != want["bytes"] or sha != want["sha256"]:
            return False, f"{name}: {size} bytes {sha} vs {want}"
    return True, ""


def start(cmd):
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_size(path, size, proc, seconds=60):
    end = time.time() + seconds
    while time.time() < end:
        if proc.poll() is not None:
            return False
        try:
            if os.path.getsize(path) >= size:
                return True
        except OSError:
            pass
        time.sleep(0.05)
    return False


def check_trace_whole(d, ticks, agents):
    with open(os.path.join(d, "trace.csv"), "rb") as f:
        rows = f.read()
    check(rows.endswith(b"\n"), "trace.csv ends with a whole line")
    lines = rows.rstrip(b"\n").split(b"\n")
    last = [l for l in lines[1:] if l.split(b",")[0] == str(ticks - 1).encode()]
    check(len(last) == agents and int(lines[-1].split(b",")[0]) == ticks - 1,
          f"trace.csv ends with every agent's row of tick {ticks - 1} ({len(last)} rows)")
    check(len(lines) - 1 == ticks * agents, f"trace.csv has {ticks} x {agents} rows "
          f"({len(lines) - 1})")


def interrupted_run(a, d, sig, extra=()):
    """Starts a long run, stops it with `sig` once it is writing, returns (proc, stderr)."""
    p = start([a.sim, "-s", a.scenario, "-o", d, "--duration", "90000", "-q", *extra])
    target = os.path.join(d, "frames.log.partial")
    going = wait_for_size(target, 200_000, p)
    check(going, f"the run is going ({os.path.basename(target)} grows)")
    t0 = time.time()
    p.send_signal(sig)
    try:
        _, err = p.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
    check(time.time() - t0 < 5, f"{signal.Signals(sig).name}: the run stopped within 5 s "
          f"({time.time() - t0:.2f} s)")
    return p, err


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sim", required=True)
    ap.add_argument("--report", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--bound-broken", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    W = lambda *p: os.path.join(a.work, *p)  # noqa: E731

    # --- a complete run: manifest over every output, metrics and manifest carry one run ---
    ok_dir = W("complete")
    r = subprocess.run([a.sim, "-s", a.scenario, "-o", ok_dir, "--duration", "30", "-q"],
                       capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, f"complete run exits 0 ({r.returncode}: {r.stderr[-300:]!r})")
    man = load(os.path.join(ok_dir, "manifest.json"))
    met = load(os.path.join(ok_dir, "metrics.json"))
    check(sorted(man["files"]) == ["frames.log", "metrics.json", "trace.csv"],
          f"manifest lists frames.log, trace.csv, metrics.json ({sorted(man['files'])})")
    good, why = manifest_matches(ok_dir)
    check(good, "every output matches its manifest entry (hashlib) " + why)
    check(man["run"] == met["run"] and met["run"]["end"] == "complete"
          and met["run"]["ticks"] == met["run"]["planned_ticks"] == 1500,
          "metrics.json and manifest.json: one run, complete, 1500 of 1500 ticks")
    with open(a.scenario, "rb") as f:
        check(met["run"]["scenario_sha256"] == hashlib.sha256(f.read()).hexdigest(),
              "run identity names the scenario file's SHA-256")
    lines = [l for l in r.stderr.splitlines() if l.startswith("swarm_sim: ")]
    check(len(lines) == 1 and "complete, 1500 of 1500 ticks" in lines[0]
          and lines[0].endswith("bounds kept"),
          f"--quiet keeps one summary line ({lines})")

    # --- SIGINT and SIGTERM: a tick boundary, whole files, exit 130, "interrupted" ---
    for sig in (signal.SIGINT, signal.SIGTERM):
        d = W(f"interrupted_{signal.Signals(sig).name}")
        shutil.copytree(ok_dir, d)  # an earlier, complete run in the same folder
        p, err = interrupted_run(a, d, sig)
        check(p.returncode == 130, f"{signal.Signals(sig).name}: exit 130 ({p.returncode})")
        m = load(os.path.join(d, "metrics.json"))
        run = m["run"]
        check(run["end"] == "interrupted" and 0 < run["ticks"] < run["planned_ticks"] == 4500000
              and m["ticks"] == run["ticks"],
              f"metrics.json says interrupted after {run['ticks']} of {run['planned_ticks']} ticks")
        check(run["id"] != met["run"]["id"], "the interrupted run has its own run id")
        check_trace_whole(d, run["ticks"], m["agents"])
        good, why = manifest_matches(d)
        check(good and load(os.path.join(d, "manifest.json"))["run"] == run,
              "manifest matches every output of the interrupted run " + why)
        check(not [f for f in os.listdir(d) if f.endswith((".partial", ".tmp"))],
              "no temporary file left")
        check("interrupted, " in err and "ticks;" in err, "the summary line says interrupted")
        rep = subprocess.run([sys.executable, a.report, "--dfrpsr", d, "--out", W("rep_int")],
                             capture_output=True, text=True, timeout=300)
        with open(W("rep_int", "report.md")) as f:
            text = f.read()
        check(rep.returncode == 0 and "**Warning (DFRPSR): the run did not complete: it ended "
              "\"interrupted\"" in text,
              f"swarm_report flags the interrupted run at the top ({rep.returncode})")

    # --- --no-trace over an earlier run: its trace.csv does not survive ---
    d = W("no_trace")
    shutil.copytree(ok_dir, d)
    p, err = interrupted_run(a, d, signal.SIGINT, ["--no-trace"])
    check(p.returncode == 130, f"--no-trace, SIGINT: exit 130 ({p.returncode})")
    check(not os.path.exists(os.path.join(d, "trace.csv")),
          "the earlier run's trace.csv was removed")
    check("trace.csv" not in load(os.path.join(d, "manifest.json"))["files"],
          "the manifest lists no trace.csv")

    # --- SIGKILL: no manifest, temporary names only; the report refuses the folder ---
    d = W("killed")
    p = start([a.sim, "-s", a.scenario, "-o", d, "--duration", "90000", "-q"])
    wait_for_size(os.path.join(d, "trace.csv.partial"), 200_000, p)
    p.kill()
    p.communicate()
    names = sorted(os.listdir(d))
    check(names == ["frames.log.partial", "trace.csv.partial"],
          f"a killed run leaves only temporary names ({names})")
    shutil.copy(os.path.join(d, "trace.csv.partial"), os.path.join(d, "trace.csv"))
    rep = subprocess.run([sys.executable, a.report, "--dfrpsr", d, "--out", W("rep_k")],
                         capture_output=True, text=True, timeout=300)
    check(rep.returncode == 2 and "killed before it ended" in rep.stderr,
          f"swarm_report refuses a killed run's folder ({rep.returncode}: {rep.stderr[-200:]!r})")

    # --- the report refuses folders that mix runs ---
    other = W("other")
    r = subprocess.run([a.sim, "-s", a.scenario, "-o", other, "--duration", "20", "-q"],
                       capture_output=True, text=True, timeout=300)
    for name in ("trace.csv", "metrics.json"):
        d = W(f"mixed_{name}")
        shutil.copytree(ok_dir, d)
        shutil.copy(os.path.join(other, name), os.path.join(d, name))
        rep = subprocess.run([sys.executable, a.report, "--dfrpsr", d, "--out", W("rep_m")],
                             capture_output=True, text=True, timeout=300)
        check(rep.returncode == 2 and "mixes the files of different runs" in rep.stderr,
              f"swarm_report refuses another run's {name} ({rep.returncode}: "
              f"{rep.stderr[-200:]!r})")
    d = W("unlisted")
    r = subprocess.run([a.sim, "-s", a.scenario, "-o", d, "--duration", "20", "-q", "--no-trace"],
                       capture_output=True, text=True, timeout=300)
    shutil.copy(os.path.join(ok_dir, "trace.csv"), os.path.join(d, "trace.csv"))
    rep = subprocess.run([sys.executable, a.report, "--dfrpsr", d, "--out", W("rep_u")],
                         capture_output=True, text=True, timeout=300)
    check(rep.returncode == 2 and "not an output of the run" in rep.stderr,
          f"swarm_report refuses a trace.csv the manifest does not list ({rep.returncode})")
    rep = subprocess.run([sys.executable, a.report, "--dfrpsr", ok_dir, "--out", W("rep_ok")],
                         capture_output=True, text=True, timeout=300)
    with open(W("rep_ok", "report.md")) as f:
        text = f.read()
    check(rep.returncode == 0 and "files match manifest.json" in text and "Warning" not in text,
          f"swarm_report takes a whole run and says it checked it ({rep.returncode})")

    # --- a broken safety bound: exit 7, the summary says so, also with --quiet ---
    d = W("bound")
    r = subprocess.run([a.sim, "-s", a.bound_broken, "-o", d, "-q"], capture_output=True,
                       text=True, timeout=300)
    m = load(os.path.join(d, "metrics.json"))
    lines = [l for l in r.stderr.splitlines() if l.startswith("swarm_sim: ")]
    check(r.returncode == 7, f"a broken bound exits 7 ({r.returncode}: {r.stderr[-300:]!r})")
    check(m["safety"]["bounds_kept"] is False and m["safety"]["clearance_violation_ticks"] > 0,
          "metrics.json safety.bounds_kept is false")
    check(len(lines) == 1 and "SAFETY BOUND BROKEN" in lines[0] and "clearance for" in lines[0],
          f"--quiet keeps the one summary line, which names the bound ({lines})")

    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
