#!/usr/bin/python3
"""Flies every scenarios/fault_*.toml with DFRPSR and writes the fault table of
docs/ALGORITHM.md ("Faults, measured"): per scenario, the first fault's start, the first
successor leader (another agent reporting the leader role in trace.csv) and the time to it, the
time to re-form (metrics.json mission.reformation_t_s, measured around the acting leader) after
the fault, the destination time, the minimum separation and the time the agents spent in each
failsafe state (metrics.json agent_diagnostics[].failsafe, summed over the agents), with the
commit it was measured on.

  --update   rewrite the table in the doc (between its markers)
  --check    fail (exit 1) when the doc's table differs from a fresh measurement (the commit
             line aside): the doc is stale

Exit status: 0 done / up to date, 1 stale or a run failed, 2 usage error.
"""
import argparse
import csv
import glob
import json
import os
import subprocess
import sys
import tempfile

from doc_provenance import measured_on

BEGIN = "<!-- leader_loss_table: begin (tools/leader_loss_table.py --update) -->"
END = "<!-- leader_loss_table: end -->"
REASONS = ["leader_lost", "bus_silent", "localization_invalid"]


def fly(sim, scenario, out):
    r = subprocess.run([sim, "-q", "-s", scenario, "-o", out, "--algorithm", "dfrpsr"],
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{scenario}: swarm_sim exit {r.returncode}: {r.stderr.strip()}")
    with open(os.path.join(out, "metrics.json")) as f:
        return json.load(f)


def first_successor(trace, from_s):
    """First time at or after from_s that an agent other than 1 reports the leader role."""
    with open(trace, newline="") as f:
        for row in csv.DictReader(f):
            t = float(row["t_s"])
            if t >= from_s and row["agent"] != "1" and row["role"] == "1":
                return t, int(row["agent"])
    return None, None


def fmt(v, unit=" s", digits=2):
    return "–" if v is None else f"{v:.{digits}f}{unit}"


def row(name, m, trace):
    faults = m.get("faults", [])
    from_s = min((f["from_s"] for f in faults), default=None)
    kinds = ", ".join(sorted({f["kind"] for f in faults}))
    elected_t, elected = first_successor(trace, from_s) if from_s is not None else (None, None)
    mission = m["mission"]
    reform = mission["reformation_t_s"]
    dt = m["step_ms"] / 1000.0
    held = []
    for reason in REASONS:
        steps = sum(a["failsafe"][reason]["steps"] for a in m["agent_diagnostics"])
        entries = sum(a["failsafe"][reason]["entries"] for a in m["agent_diagnostics"])
        held.append(f"{steps * dt:.2f} s ({entries})" if steps else "0")
    return ("| `{}` | {} | {} | {} | {} | {} | {} | {} | {} |".format(
        name, kinds, fmt(from_s),
        "–" if elected is None else f"{elected_t:.2f} s (agent {elected}, +{elected_t - from_s:.2f} s)",
        "not re-formed" if reform is None else f"{reform:.2f} s (+{reform - from_s:.2f} s)"
        if from_s is not None and reform >= from_s else f"{reform:.2f} s (before the fault)",
        fmt(mission["destination_t_s"]), fmt(m["safety"]["min_separation_m"], " m", 3),
        *held[:1], " / ".join(held[1:])))


def table(sim, root):
    lines = ["| scenario | faults | from | first successor leader | V re-formed | destination | "
             "min separation | leader lost (entries) | bus silent / localization invalid |",
             "|---|---|---|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        for path in sorted(glob.glob(os.path.join(root, "scenarios", "fault_*.toml"))):
            name = os.path.basename(path)[:-5]
            print(f"leader_loss_table: {name}", file=sys.stderr)
            out = os.path.join(tmp, name)
            m = fly(sim, path, out)
            lines.append(row(name, m, os.path.join(out, "trace.csv")))
    return lines


def split(doc_text):
    if BEGIN not in doc_text or END not in doc_text:
        return None
    head, rest = doc_text.split(BEGIN, 1)
    body, tail = rest.split(END, 1)
    return head, body, tail


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim", default=os.path.join(root, "build/default/sim_host/swarm_sim"),
                    help="the swarm_sim binary (default: %(default)s)")
    ap.add_argument("--doc", default=os.path.join(root, "docs/ALGORITHM.md"), help="default: %(default)s")
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--update", action="store_true")
    mode.add_argument("--check", action="store_true")
    a = ap.parse_args()
    if not os.access(a.sim, os.X_OK):
        print(f"leader_loss_table: {a.sim}: not an executable (build swarm_sim first)", file=sys.stderr)
        return 2
    try:
        with open(a.doc) as f:
            text = f.read()
    except OSError as e:
        print(f"leader_loss_table: {a.doc}: {e.strerror}", file=sys.stderr)
        return 2
    parts = split(text)
    if parts is None:
        print(f"leader_loss_table: {a.doc}: no table markers ({BEGIN} ... {END})", file=sys.stderr)
        return 2
    try:
        lines = table(a.sim, root)
    except RuntimeError as e:
        print(f"leader_loss_table: {e}", file=sys.stderr)
        return 1
    if a.check:
        have = [l for l in parts[1].strip().splitlines() if l.startswith("|")]
        if have != lines:
            print(f"leader_loss_table: {a.doc}: the fault table is stale; regenerate it with "
                  f"tools/leader_loss_table.py --update", file=sys.stderr)
            for l in lines:
                if l not in have:
                    print(f"  now: {l}", file=sys.stderr)
            return 1
        print("leader_loss_table: up to date")
        return 0
    body = ("\nMeasured by `tools/leader_loss_table.py --update` on commit " + measured_on(root, [a.doc]) +
            " (DFRPSR, each scenario's own seed):\n\n" + "\n".join(lines) + "\n")
    with open(a.doc, "w") as f:
        f.write(parts[0] + BEGIN + body + END + parts[2])
    print(f"leader_loss_table: {a.doc} updated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
