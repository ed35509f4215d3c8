#!/usr/bin/python3
"""Flies every scenarios/fault_*.toml (scenarios/README.md, "Faults") with DFRPSR and with
sense & avoid and writes OUT/table.md: what each fault does to today's firmware (safety,
mission, the faults' own counts), with the commit it was measured on. Each run's outputs stay
in OUT/<scenario>.<algorithm>/ (replay them with tools/swarm_replay.py: the faults are marked).

Exit status: 0 done, 1 a run did not complete (its row says so), 2 usage error.
"""
import argparse
import glob
import json
import os
import subprocess
import sys


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim", default=os.path.join(root, "build/default/sim_host/swarm_sim"),
                    help="the swarm_sim binary (default: %(default)s)")
    ap.add_argument("--out", default=os.path.join(root, "out/faults"), help="output folder (default: %(default)s)")
    ap.add_argument("--algorithm", action="append", choices=["dfrpsr", "sense_avoid"],
                    help="fly only these (repeatable; default both)")
    a = ap.parse_args()
    if not os.access(a.sim, os.X_OK):
        print(f"fault_table: {a.sim}: not an executable (build swarm_sim first)", file=sys.stderr)
        return 2
    algorithms = a.algorithm or ["dfrpsr", "sense_avoid"]
    files = sorted(glob.glob(os.path.join(root, "scenarios", "fault_*.toml")))
    os.makedirs(a.out, exist_ok=True)
    rows, commit, failed = [], "?", False
    for f in files:
        name = os.path.splitext(os.path.basename(f))[0]
        for alg in algorithms:
            out = os.path.join(a.out, f"{name}.{alg}")
            print(f"fault_table: {name} ({alg})", file=sys.stderr)
            r = subprocess.run([a.sim, "--scenario", f, "--algorithm", alg, "--out", out, "--quiet",
                                "--no-trace"], capture_output=True, text=True)
            mp = os.path.join(out, "metrics.json")
            if r.returncode not in (0, 7) or not os.path.exists(mp):
                failed = True
                rows.append(f"| {name} | {alg} | run failed (exit {r.returncode}) |||||||")
                continue
            m = json.load(open(mp))
            commit = m["run"].get("version", commit)
            s, mi, bus = m["safety"], m["mission"], m["bus"]
            lost = bus.get("fault_lost", 0)
            bo = sum(1 for e in m.get("events", []) if e["kind"] == "bus_off")
            crashed = ", ".join(str(c["agent"]) for c in s.get("crashed_agents", [])) or "-"
            rows.append("| {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
                name, alg, s.get("min_separation_m", "-"), s.get("min_clearance_m", "-"),
                "kept" if s["bounds_kept"] else "BROKEN",
                mi["reformation_t_s"] if mi["formation_regained"] else "no",
                mi["destination_t_s"] if mi["destination_t_s"] is not None else "no",
                f"{lost} / {bus.get('babble_frames', 0)} / {bus.get('error_frames', 0)} / {bo}", crashed))
    with open(os.path.join(a.out, "table.md"), "w") as t:
        t.write(f"Fault scenarios, measured with swarm_sim {commit} by tools/fault_table.py.\n\n")
        t.write("| scenario | algorithm | min separation m | min clearance m | bounds | formation regained at s "
                "| destination at s | frames lost / babbled / error frames / bus-off stays | crashed |\n")
        t.write("|---|---|---|---|---|---|---|---|---|\n")
        t.write("\n".join(rows) + "\n")
    print(os.path.join(a.out, "table.md"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
