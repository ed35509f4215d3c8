#!/usr/bin/python3
"""The local engine: same results for any worker count, resume after lost results and after
an interruption, reproduction of one run, exit statuses.

    campaign_engine_test.py --root REPO --sim swarm_sim --work DIR

Leaves DIR/j1, a finished campaign of tests/campaign/data/small.toml, as the reference that
campaign_slurm_test.py compares the Slurm engine with.
"""

import argparse
import glob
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
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def tool(args, root, **kw):
    return subprocess.run(["/usr/bin/python3", os.path.join(root, "tools", "swarm_campaign.py")]
                          + args, capture_output=True, text=True, timeout=600, **kw)


# What must be the same bytes whatever engine ran the campaign (run records differ only in
# their `execution` part; sessions.jsonl and slurm/ are the engines' own logs).
def deterministic_files(d):
    out = {}
    for pat in ("plan.json", "results.csv", "summary.json", "campaign.toml", "base.toml",
                "scenarios/*.toml", "report/report.md", "report/report.html",
                "report/figures/*.png", "runs/*/metrics.json", "runs/*/stderr.txt"):
        for p in sorted(glob.glob(os.path.join(d, pat))):
            with open(p, "rb") as f:
                out[os.path.relpath(p, d)] = hashlib.sha256(f.read()).hexdigest()
    for p in sorted(glob.glob(os.path.join(d, "runs", "*", "result.json"))):
        with open(p) as f:
            rec = json.load(f)
        rec.pop("execution")
        out[os.path.relpath(p, d)] = hashlib.sha256(json.dumps(rec, sort_keys=True).encode()).hexdigest()
    return out


def same(a, b, what, figures=True):
    fa, fb = deterministic_files(a), deterministic_files(b)
    if not figures:  # compared once (-j 1 against -j 2); a pure function of what is compared
        for f in (fa, fb):
            for k in [k for k in f if k.startswith("report/")]:
                del f[k]
    diff = sorted(k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k))
    check(not diff and len(fa) > 20, f"{what}: {len(fa)} files identical" +
          (f"; differ: {diff[:8]}" if diff else ""))


def sessions(d):
    with open(os.path.join(d, "sessions.jsonl")) as f:
        return [json.loads(line) for line in f if line.strip()]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--sim", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    root = os.path.abspath(a.root)
    camp = os.path.join(root, "tests", "campaign", "data", "small.toml")
    work = os.path.abspath(a.work)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    sim = ["--sim", os.path.abspath(a.sim)]
    d1, d2, d3 = (os.path.join(work, n) for n in ("j1", "j2", "interrupted"))

    p = tool(["run", camp, "-o", d1, "-j", "1"] + sim, root)
    check(p.returncode == 0, f"run -j 1 exits 0 (got {p.returncode}: {p.stderr[-600:]})")
    check("runs/min" in p.stderr and "ETA" in p.stderr, "progress shows runs, rate and ETA")
    with open(os.path.join(d1, "plan.json")) as f:
        plan = json.load(f)
    n_runs = len(plan["runs"])
    check(n_runs >= 10, f"{n_runs} runs planned")
    with open(os.path.join(d1, "summary.json")) as f:
        summary = json.load(f)
    check(summary["status"]["dfrpsr"].get("completed") == n_runs // 2, "every run completed")
    p = tool(["run", camp, "-o", d2, "-j", "2"] + sim, root)
    check(p.returncode == 0, f"run -j 2 exits 0 ({p.stderr[-300:]})")
    same(d1, d2, "-j 1 and -j 2")

    # Resume after lost results: only those runs again.
    lost = [r["id"] for r in plan["runs"][1:8:3]]
    for rid in lost:
        os.remove(os.path.join(d2, "runs", rid, "result.json"))
    p = tool(["run", camp, "-o", d2, "-j", "2", "--no-figures"] + sim, root)
    check(p.returncode == 0, "resume exits 0")
    check(f"{n_runs - len(lost)} finished before, {len(lost)} to run" in p.stdout,
          f"resume runs exactly the {len(lost)} lost runs ({p.stdout.splitlines()[:1]})")
    check(sessions(d2)[-1]["executed"] == len(lost), "the session log counts them")
    same(d1, d2, "after resuming lost results", figures=False)
    p = tool(["run", camp, "-o", d2, "--no-report"] + sim, root)
    check("0 to run" in p.stdout, "a finished campaign runs nothing")

    # Interrupted with SIGINT after the first finished run, then resumed.
    proc = subprocess.Popen(["/usr/bin/python3", os.path.join(root, "tools", "swarm_campaign.py"),
                             "run", camp, "-o", d3, "-j", "1"] + sim, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not glob.glob(os.path.join(d3, "runs", "*", "result.json")) and \
            time.monotonic() - t0 < 120 and proc.poll() is None:
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    check(proc.returncode == 130, f"SIGINT: exit 130 (got {proc.returncode}; {err[-300:]})")
    n_done = len(glob.glob(os.path.join(d3, "runs", "*", "result.json")))
    check(0 < n_done < n_runs, f"interrupted with {n_done} of {n_runs} runs finished")
    mine = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if os.path.realpath(f"/proc/{pid}/cwd") == os.path.realpath(d3):
                mine.append(pid)
        except OSError:
            pass
    check(not mine, "no simulator of the interrupted campaign left running")
    p = tool(["run", camp, "-o", d3, "-j", "2", "--no-figures"] + sim, root)
    check(p.returncode == 0 and f"{n_done} finished before" in p.stdout,
          f"resume after SIGINT ({p.stdout.splitlines()[:1]})")
    same(d1, d3, "interrupted and resumed", figures=False)

    # A campaign that grows: the first half of the scenes, then all with --force.
    d4 = os.path.join(work, "grown")
    p = tool(["run", camp, "-o", d4, "--limit", "3", "--no-report"] + sim, root)
    half = len([r for r in plan["runs"] if r["scene"] < 3])
    check(p.returncode == 0 and f"{half} to run" in p.stdout, f"--limit 3: {half} runs")
    p = tool(["run", camp, "-o", d4, "--no-figures"] + sim, root)
    check(p.returncode == 2 and "--force" in p.stderr, "another --limit is refused without --force")
    p = tool(["run", camp, "-o", d4, "--force", "--no-figures"] + sim, root)
    check(p.returncode == 0 and f"{half} finished before, {n_runs - half} to run" in p.stdout,
          f"--force keeps the finished runs ({p.stdout.splitlines()[:1]})")
    same(d1, d4, "grown campaign", figures=False)

    # One run reproduced from the campaign file alone, with every output.
    rid = plan["runs"][0]["id"]
    with open(os.path.join(d1, "runs", rid, "result.json")) as f:
        rec = json.load(f)
    rr = os.path.join(work, "rerun")
    p = tool(["rerun", camp, rid, "-o", rr] + sim, root)
    check(p.returncode == 0, f"rerun exits 0 ({p.stderr[-300:]})")
    with open(os.path.join(rr, "frames.log"), "rb") as f:
        check(hashlib.sha256(f.read()).hexdigest() == rec["frames_digest"],
              "rerun: the same CAN log, byte for byte")
    check(os.path.getsize(os.path.join(rr, "trace.csv")) > 0, "rerun: trace.csv written")
    p = tool(["scenario", camp, rid], root)
    with open(os.path.join(d1, "scenarios", f"{rid}.toml")) as f:
        check(p.stdout == f.read(), "scenario prints the campaign's scenario file")

    # Exit statuses and messages.
    p = tool(["run", os.path.join(work, "nope.toml")] + sim, root)
    check(p.returncode == 2 and "cannot open" in p.stderr, f"missing campaign file: exit 2")
    bad = os.path.join(work, "bad.toml")
    with open(camp) as f:
        text = f.read().replace('base = "../../../scenarios/paper.toml"',
                                f'base = "{root}/scenarios/paper.toml"')
    with open(bad, "w") as f:
        f.write(text + "\n[vary.sensor2]\nrange_m = 5.0\n")
    p = tool(["run", bad, "-o", os.path.join(work, "bad")] + sim, root)
    check(p.returncode == 2 and "[sensor2]: unknown table" in p.stderr and
          "bad.toml:" in p.stderr,
          f"a key the simulator rejects: exit 2, its message and the campaign line ({p.stderr.strip()})")
    p = tool(["run", camp, "-o", d1, "--sim", os.path.join(work, "no_sim")], root)
    check(p.returncode == 2 and "no simulator" in p.stderr, "missing simulator: exit 2")
    p = tool(["report", d1, "-o", os.path.join(work, "report2"), "--no-figures"], root)
    check(p.returncode == 0, "report on a finished campaign")
    p = tool(["status", d1], root)
    check(p.returncode == 0 and f"{n_runs} runs" in p.stdout, f"status ({p.stdout.strip()})")
    p = tool(["--help"], root)
    check(p.returncode == 0 and "Exit status" in p.stdout, "--help")

    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
