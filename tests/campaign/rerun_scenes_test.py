#!/usr/bin/python3
"""tools/rerun_scenes.py: a scene list flown and tallied with the campaign's own success flags,
the tally against a results.csv (a success written as a failure there counts as gained), and
its exit statuses: 2 for a missing swarm_sim, a bad run id or list file, 1 when a run does not
complete (a swarm_sim that kills itself), 0 otherwise."""

import argparse
import csv
import os
import stat
import subprocess
import sys


def rerun(root, *args):
    return subprocess.run([sys.executable, os.path.join(root, "tools", "rerun_scenes.py"), *args],
                          capture_output=True, text=True, timeout=600)


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--root", required=True)
    p.add_argument("--sim", required=True)
    p.add_argument("--work", required=True)
    a = p.parse_args()
    os.makedirs(a.work, exist_ok=True)
    camp = os.path.join(a.root, "tests", "campaign", "data", "small.toml")
    failures = []

    def expect(cond, what):
        if not cond:
            failures.append(what)

    r = rerun(a.root, camp, "--sim", a.sim, "-o", os.path.join(a.work, "one"), "0", "1")
    expect(r.returncode == 0, f"two scenes: exit {r.returncode}: {r.stderr}")
    lines = r.stdout.splitlines()
    expect(len(lines) == 3 and lines[0].startswith("s00000-r0-dfrpsr")
           and lines[1].startswith("s00001-r0-dfrpsr"), f"one line a run: {r.stdout}")
    tally = lines[-1] if lines else ""
    good = [ln.split()[0] for ln in lines[:-1] if ln.split()[1:2] == ["success"]]
    expect(tally.startswith(f"{len(good)}/2 succeed"), f"tally: {tally}")

    # Against a results.csv that says every run failed: each success is a gain, nothing lost.
    against = os.path.join(a.work, "results.csv")
    with open(against, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["run", "success"])
        w.writerow(["s00000-r0-dfrpsr", "false"])
        w.writerow(["s00001-r0-dfrpsr", "false"])
    r = rerun(a.root, camp, "--sim", a.sim, "-o", os.path.join(a.work, "two"), "--against",
              against, "0", "1")
    expect(r.returncode == 0 and f"gained {len(good)}, lost 0" in r.stdout,
           f"against: {r.returncode} {r.stdout}")

    for args, what in (([camp, "--sim", "/nonexistent/swarm_sim", "-o", a.work, "0"], "no sim"),
                       ([camp, "--sim", a.sim, "-o", a.work, "6"], "scene out of range"),
                       ([camp, "--sim", a.sim, "-o", a.work, "s1-x"], "not a run id"),
                       ([camp, "--sim", a.sim, "-o", a.work, "@/nonexistent/list"], "no list")):
        r = rerun(a.root, *args)
        expect(r.returncode == 2 and "rerun_scenes.py:" in r.stderr and "Traceback" not in r.stderr,
               f"{what}: exit {r.returncode}: {r.stderr}")

    dying = os.path.join(a.work, "dying_sim")
    with open(dying, "w", encoding="utf-8") as f:
        f.write("#!/bin/sh\nkill -SEGV $$\n")
    os.chmod(dying, os.stat(dying).st_mode | stat.S_IXUSR)
    r = rerun(a.root, camp, "--sim", dying, "-o", os.path.join(a.work, "dying"), "0")
    expect(r.returncode == 1 and "did not complete" in r.stdout,
           f"a crashing sim: exit {r.returncode}: {r.stdout} {r.stderr}")

    for f in failures:
        print("FAIL:", f)
    print("rerun_scenes: ok" if not failures else f"rerun_scenes: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
