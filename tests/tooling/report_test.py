#!/usr/bin/python3
"""tools/swarm_report.py on fabricated swarm_sim output: figures, report numbers, exit codes.

    report_test.py --tool tools/swarm_report.py

Two synthetic 3-agent runs (0 to 50 s, 0.5 s ticks, leader along +x at 2 m/s):
- DFRPSR: V, then a queue from 10 s to 30 s in which UAV 3 follows UAV 2 (d32 = 8 m) and UAV 2
  follows UAV 1 at 8 m, then V again (d21 = 11 m, d31 = 12 m). Formation regained at 30 s.
- sense & avoid: V throughout, squeezed in from 12 s to 36 s. Formation regained at 36 s.
Every distance is piecewise constant, so min / max / median are known exactly (see expect_*).
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

failures = []

PNG_SIG = b"\x89PNG\r\n\x1a\n"
FIGS = ["fig2a_trajectories.png", "fig2a_trajectories_sense_avoid.png",
        "fig2b_distances_dfrpsr.png", "fig2c_distances_sense_avoid.png",
        "fig3_distance_boxplot.png", "fig2b_immediate_leader_dfrpsr.png"]
HEADER = ("tick,t_s,agent,x_m,y_m,vx_mps,vy_mps,heading_deg,mode,role,leader,slot,"
          "setpoint_vx_mps,setpoint_vy_mps,slot_error_m,rx_rejected,tx_refused")
DT = 0.5
TICKS = 101  # 0 .. 50 s

SCENARIO = """
[scenario]
name = "synthetic_gap"

[swarm]
agents = 3

[mission]
route = [[120.0, 0.0]]

[dfrpsr]
slot_tolerance_m = 1.0

[safety]
separation_m = 3.0
clearance_m = 1.0

[[obstacle]]
name = "north"
vertices = [[30.0, 4.0], [40.0, 4.0], [40.0, 20.0], [30.0, 20.0]]

[[obstacle]]
name = "south"
vertices = [[30.0, -20.0], [40.0, -20.0], [40.0, -4.0], [30.0, -4.0]]
"""


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def dfrpsr_state(k):
    """(agent -> (x, y, mode, leader, slot_error)) at tick k of the DFRPSR run."""
    t = k * DT
    x1 = 2.0 * t
    if t < 10.0:      # V: d21 = d31 = 10 (8 back, 6 aside)
        return {1: (x1, 0.0, 1, 0, 0.0), 2: (x1 - 8, 6.0, 1, 1, 0.0),
                3: (x1 - 8, -6.0, 1, 1, 0.0)}
    if t < 30.0:      # queue: 1 <- 2 <- 3, 8 m apart; far from the V slots
        return {1: (x1, 0.0, 1, 0, 0.0), 2: (x1 - 8, 0.0, 4, 1, 6.0),
                3: (x1 - 16, 0.0, 4, 2, 6.0)}
    # V again, wider: d21 = 11, d31 = 12
    return {1: (x1, 0.0, 1, 0, 0.0), 2: (x1 - 8, math.sqrt(121 - 64), 1, 1, 0.0),
            3: (x1 - 8, -math.sqrt(144 - 64), 1, 1, 0.0)}


def sense_avoid_state(k):
    t = k * DT
    x1 = 2.0 * t
    if 12.0 <= t < 36.0:   # squeezed in to y = +-2 (4 m apart): d = sqrt(64 + 4) = 8.25
        return {1: (x1, 0.0, 1, 0, 0.0), 2: (x1 - 8, 2.0, 6, 1, 3.0),
                3: (x1 - 8, -2.0, 6, 1, 3.0)}
    return {1: (x1, 0.0, 1, 0, 0.0), 2: (x1 - 8, 6.0, 1, 1, 0.0),
            3: (x1 - 8, -6.0, 1, 1, 0.0)}


def write_trace(path, state):
    with open(path, "w") as f:
        f.write(HEADER + "\n")
        for k in range(TICKS):
            for a, (x, y, mode, leader, err) in sorted(state(k).items()):
                role = 1 if a == 1 else 0
                f.write(f"{k},{k * DT:.3f},{a},{x:.4f},{y:.4f},2.0000,0.0000,0.000,{mode},"
                        f"{role},{leader},{a},2.0000,0.0000,{err:.4f},0,0\n")


def fd(agent, followed, samples, mn, mx, med, p25, p75):
    return {"agent": agent, "followed": followed, "samples": samples, "min": mn, "max": mx,
            "median": med, "p25": p25, "p75": p75}


def write_metrics(path, algorithm, mission, min_sep, min_clr, scenario_file):
    m = {"scenario": "synthetic_gap", "algorithm": algorithm, "agents": 3, "step_ms": 500,
         "safety": {"min_separation_m": min_sep, "min_clearance_m": min_clr,
                    "separation_bound_m": 3.0, "clearance_bound_m": 1.0}}
    if scenario_file:
        m["file"] = scenario_file
    if mission is not None:
        m["mission"] = mission
    with open(path, "w") as f:
        json.dump(m, f, indent=1)


def make_runs(root, with_mission=True, with_file=False):
    a, b = os.path.join(root, "dfrpsr"), os.path.join(root, "sense_avoid")
    os.makedirs(a)
    os.makedirs(b)
    write_trace(os.path.join(a, "trace.csv"), dfrpsr_state)
    write_trace(os.path.join(b, "trace.csv"), sense_avoid_state)
    # d21: 20 x 10, 40 x 8, 41 x 11 (median 10); d31: 20 x 10, 41 x 12; d32: 40 x 8.
    mission_a = {"gap_entry_t_s": 12.0, "gap_exit_t_s": 26.0, "time_through_gap_s": 14.0,
                 "reformation_t_s": 30.0, "reformation_after_exit_s": 4.0,
                 "formation_regained": True, "destination_t_s": None,
                 "follow_distance": [fd(2, 1, 101, 8.0, 11.0, 10.0, 8.0, 11.0),
                                     fd(3, 1, 61, 10.0, 12.0, 12.0, 10.0, 12.0),
                                     fd(3, 2, 40, 8.0, 8.0, 8.0, 8.0, 8.0)],
                 "agents": [{"id": i, "path_length_m": 100.0, "extra_path_m": 0.0,
                             "max_slot_error_m": 0.0 if i == 1 else 6.0} for i in (1, 2, 3)]}
    mission_b = {"gap_entry_t_s": 14.0, "gap_exit_t_s": 30.0, "time_through_gap_s": 16.0,
                 "reformation_t_s": 36.0, "reformation_after_exit_s": 6.0,
                 "formation_regained": True, "destination_t_s": None,
                 "follow_distance": [], "agents": []}
    scen = os.path.join(root, "synthetic_gap.toml")
    # Safety as the trace has it: DFRPSR 8 m apart in the queue, 4 m from the obstacles on
    # y = 0; sense & avoid 4 m apart when squeezed, 2 m from the obstacles at y = +-2.
    write_metrics(os.path.join(a, "metrics.json"), "dfrpsr",
                  mission_a if with_mission else None, 8.0, 4.0, scen if with_file else None)
    write_metrics(os.path.join(b, "metrics.json"), "sense_avoid",
                  mission_b if with_mission else None, 4.0, 2.0, scen if with_file else None)
    with open(scen, "w") as f:
        f.write(SCENARIO)
    return a, b, scen


# A 5-agent DFRPSR run for the distance to the immediate leader (0 to 20 s, 0.5 s ticks):
#   t < 5   V, slots = IDs, leader column = the V leader (UAV 4 in standby at t = 0: leader 0)
#   5..10   queue 1, 3, 2, 5, 4 (mode queue): 3 -> 1, 2 -> 3, 5 -> 2, 4 -> 5
#   10..15  Turn-Back (mode turn_back) with slots reassigned 3:2, 2:3, 5:4, 4:5; the leader
#           column names UAV 1 for everyone (slots referenced to the leader); at t = 12 UAV 5
#           is avoiding (mode avoidance), still leader 1
#   t >= 15 V again by the new slots, leader column = the V predecessor (5 -> 3, 4 -> 2)
def five_state(k):
    t = k * DT
    x1 = 2.0 * t
    out = {1: (x1, 0.0, 1, 0, 1)}      # agent -> (x, y, mode, leader, slot)

    def v_pos(slot):
        rank = slot // 2
        side = 1.0 if slot % 2 == 0 else -1.0
        return x1 - 8.0 * rank + 0.3 * k % 1.1, side * 6.0 * rank

    if t < 5.0:
        for a in (2, 3, 4, 5):
            x, y = v_pos(a)
            out[a] = (x, y, 1, 1 if a <= 3 else a - 2, a)
        if k == 0:
            x, y, _, _, sl = out[4]
            out[4] = (x, y, 0, 0, sl)
    elif t < 10.0:
        order = [1, 3, 2, 5, 4]
        for q, a in enumerate(order[1:], start=1):
            out[a] = (x1 - 7.0 * q - 0.2 * (k % 3), 0.1 * q, 4, order[q - 1], a)
    else:
        slots = {3: 2, 2: 3, 5: 4, 4: 5}
        turn_back = t < 15.0
        for a, sl in slots.items():
            x, y = v_pos(sl)
            x -= 3.0 * (15.0 - t) / 5.0 if turn_back else 0.0
            if turn_back:
                mode = 2 if (a == 5 and abs(t - 12.0) < 1e-9) else 5
                out[a] = (x, y, mode, 1, sl)
            else:
                ahead = {2: 1, 3: 1, 4: 3, 5: 2}[sl]
                out[a] = (x, y, 1, ahead, sl)
    return out


FIVE_TICKS = 41


def write_five(root):
    d = os.path.join(root, "five")
    os.makedirs(d)
    with open(os.path.join(d, "trace.csv"), "w") as f:
        f.write(HEADER + "\n")
        for k in range(FIVE_TICKS):
            for a, (x, y, mode, leader, slot) in sorted(five_state(k).items()):
                f.write(f"{k},{k * DT:.3f},{a},{x:.4f},{y:.4f},2.0000,0.0000,0.000,{mode},"
                        f"{1 if a == 1 else 0},{leader},{slot},2.0000,0.0000,0.0000,0,0\n")
    m = {"scenario": "five", "algorithm": "dfrpsr", "agents": 5, "step_ms": 500}
    with open(os.path.join(d, "metrics.json"), "w") as f:
        json.dump(m, f)
    return d


def recompute_immediate(trace_path):
    """docs/REPORT.md's definition, written again from the text, on the raw CSV rows:
    {(tick, agent): (immediate leader, kind, distance)}."""
    import csv
    by_tick = {}
    with open(trace_path, newline="") as f:
        for r in csv.DictReader(f):
            by_tick.setdefault(int(r["tick"]), {})[int(r["agent"])] = r
    out = {}
    for tick, rows in by_tick.items():
        slot_holder = {int(r["slot"]): a for a, r in rows.items()}
        for a, r in rows.items():
            leader, slot, mode = int(r["leader"]), int(r["slot"]), int(r["mode"])
            pred = slot_holder.get(1 if slot <= 3 else slot - 2, 0)
            imm = leader
            if leader == 1 and slot > 3 and mode not in (3, 4):
                imm = pred
            if imm == 0 or imm == a or imm not in rows:
                continue
            b = rows[imm]
            dist = math.hypot(float(r["x_m"]) - float(b["x_m"]), float(r["y_m"]) - float(b["y_m"]))
            out[(tick, a)] = (imm, "v" if imm == pred else "temporary", dist)
    return out


def percentile(values, q):
    v = sorted(values)
    pos = (len(v) - 1) * q / 100.0
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def immediate_leader_case(tool, tmp):
    root = os.path.join(tmp, "immediate")
    d = write_five(root)
    out = os.path.join(root, "report")
    r = run(tool + ["--dfrpsr", d, "--out", out])
    check(r.returncode == 0, f"5-agent run: exit 0 (got {r.returncode}: {r.stderr[-600:]})")
    want = recompute_immediate(os.path.join(d, "trace.csv"))
    got = {}
    csv_path = os.path.join(out, "immediate_leader.csv")
    if os.path.isfile(csv_path):
        with open(csv_path) as f:
            head = f.readline().strip()
            check(head == "tick,t_s,agent,immediate_leader,kind,distance_m",
                  f"immediate_leader.csv header ({head})")
            for line in f:
                tick, _, a, b, kind, dist = line.strip().split(",")
                got[(int(tick), int(a))] = (int(b), kind, float(dist))
    check(set(got) == set(want), f"immediate_leader.csv has the recomputed samples "
          f"({len(got)} vs {len(want)}; only in the tool: {sorted(set(got) - set(want))[:5]}, "
          f"only recomputed: {sorted(set(want) - set(got))[:5]})")
    bad = [k for k in want if k in got and (got[k][:2] != want[k][:2]
                                            or abs(got[k][2] - want[k][2]) > 1e-3)]
    check(not bad, f"immediate_leader.csv agrees with the recomputation ({bad[:5]})")
    # the rules, on ticks picked by hand
    check(want.get((14, 5), (None,))[:2] == (2, "temporary"), "t = 7: UAV 5 behind UAV 2 in the queue")
    check(want.get((24, 5), (None,))[:2] == (3, "v"),
          "t = 12: UAV 5 (slot 4) in Turn-Back, avoiding, leader column 1: its V predecessor 3")
    check(want.get((22, 4), (None,))[:2] == (2, "v"),
          "t = 11: UAV 4 (slot 5) in Turn-Back: its V predecessor, UAV 2 (slot 3)")
    check((0, 4) not in want and (0, 4) not in got, "t = 0: UAV 4 in standby has no sample")
    rep = read(os.path.join(out, "report.md")) if r.returncode == 0 else ""
    for a, lab in ((2, "d21"), (3, "d31"), (4, "d42")):
        vals = [v[2] for (tick, ag), v in want.items() if ag == a]
        mn, mx, med = min(vals), max(vals), percentile(vals, 50)
        for k, v in (("min", mn), ("max", mx), ("median", med)):
            check(row(rep, f"{lab} {k} (m)", f"{v:.2f}"),
                  f"5 agents: {lab} {k} = {v:.2f} as recomputed from trace.csv")
    vals5 = [v[2] for (tick, ag), v in want.items() if ag == 5]
    check(row(rep, "d53", "median", "—", f"{percentile(vals5, 50):.2f}"),
          "5 agents: d53 median in the three-ways table as recomputed")


def png_ok(path):
    try:
        with open(path, "rb") as f:
            head = f.read(24)
    except OSError:
        return False
    if len(head) < 24 or head[:8] != PNG_SIG or head[12:16] != b"IHDR":
        return False
    w = int.from_bytes(head[16:20], "big")
    h = int.from_bytes(head[20:24], "big")
    return 200 <= w <= 5000 and 200 <= h <= 5000


def row(report, *cells):
    """True if report.md has a table row starting with these cells."""
    want = "| " + " | ".join(cells) + " |"
    return any(line.startswith(want) for line in report.splitlines())


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", required=True, help="tools/swarm_report.py")
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    args = ap.parse_args()
    py = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
    tool = [py, args.tool]
    tmp = tempfile.mkdtemp(prefix="swarm_report_test.")
    try:
        cases(tool, tmp)
    finally:
        if args.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    print("all checks passed")
    return 0


def cases(tool, tmp):
    # --- command line ---
    r = run(tool + ["--help"])
    check(r.returncode == 0 and "--dfrpsr" in r.stdout and "--sense-avoid" in r.stdout
          and "--scenario" in r.stdout, "--help exits 0 and lists the options")
    r = run(tool)
    check(r.returncode == 2, f"no arguments: exit 2 (got {r.returncode})")

    # --- the full report ---
    full = os.path.join(tmp, "full")
    a, b, scen = make_runs(full, with_file=True)
    out = os.path.join(full, "report")
    r = run(tool + ["--dfrpsr", a, "--sense-avoid", b, "--out", out, "--scenario", scen,
                    "--title", "Synthetic gap"])
    check(r.returncode == 0, f"full inputs: exit 0 (got {r.returncode}: {r.stderr[-600:]})")
    for f in FIGS:
        check(png_ok(os.path.join(out, f)), f"{f} exists and is a PNG")
    rep_path = os.path.join(out, "report.md")
    check(os.path.isfile(rep_path), "report.md exists")
    rep = read(rep_path) if os.path.isfile(rep_path) else ""
    check(rep.startswith("# Synthetic gap"), "--title is the report's heading")
    check(row(rep, "Formation regained at (s), DFRPSR", "30.00", "97"),
          "row: formation regained, DFRPSR 30.00 vs paper 97")
    check(row(rep, "Formation regained at (s), sense & avoid", "36.00", "111"),
          "row: formation regained, sense & avoid 36.00 vs paper 111")
    check(row(rep, "Ratio sense & avoid / DFRPSR", "1.20", "1.14"),
          "row: ratio 36/30 = 1.20 vs paper 111/97 = 1.14")
    check("DFRPSR regains the formation earlier than sense & avoid: 30.0 s vs 36.0 s "
          "(ratio 1.20" in rep, "statement: DFRPSR earlier, 30.0 s vs 36.0 s, ratio 1.20")
    # the paper's metric: UAV 3 to its immediate leader at every sample, UAV 1 in the V and
    # UAV 2 in the queue: 20 x 10, 40 x 8, 41 x 12 (median 10); UAV 2 always follows UAV 1
    for lab, vals, paper, kind in (
            ("d21", ("8.00", "11.00", "10.00"), ("12.8", "40", "—"), ("result",) * 3),
            ("d31", ("8.00", "12.00", "10.00"), ("7.81", "38", "—"), ("result",) * 3),
            ("d42", ("—", "—", "—"), ("9", "22.82", "14.86"),
             ("result", "result", "input (fitted)"))):
        for k, v, p, kd in zip(("min", "max", "median"), vals, paper, kind):
            check(row(rep, f"{lab} {k} (m)", v, p, kd),
                  f"row: {lab} {k} ours {v} vs paper {p}, {kd}")
    # beside it, the V pair only while following (d31: 20 x 10, 41 x 12) and at every sample
    # (d31 in the queue: UAV 3 16 m behind UAV 1)
    check(row(rep, "d31", "min", "7.81", "8.00", "10.00", "10.00"),
          "three ways: d31 min, paper's 8.00, while following 10.00, V pair 10.00")
    check(row(rep, "d31", "max", "38", "12.00", "12.00", "16.00"),
          "three ways: d31 max, paper's 12.00, while following 12.00, V pair 16.00")
    for q, kd in (("Formation regained at (s), DFRPSR", "result"),
                  ("Gap entry (s), DFRPSR", "input (fitted)"),
                  ("Gap exit (s), DFRPSR", "input (fitted)"),
                  ("Time through the gap (s), DFRPSR", "input (fitted)"),
                  ("First temporary leader (reshaping starts) (s), DFRPSR", "input (fitted)")):
        check(any(line.startswith(f"| {q} |") and f"| {kd} |" in line
                  for line in rep.splitlines()), f"row {q!r} is marked {kd}")
    check(row(rep, "d32", "temporary", "40", "8.00"),
          "all-pairs table: d32 (temporary leader, 40 samples, 8 m)")
    check(row(rep, "Time through the gap (s), DFRPSR", "14.00", "25"),
          "row: time through the gap 14.00 vs paper 25")
    check(row(rep, "Reformation after gap exit (s), DFRPSR", "4.00", "41"),
          "row: reformation after gap exit 4.00 vs paper 41 (97 - 56)")
    check(row(rep, "DFRPSR", "min separation (m)", "8.00", "8.00", "3.00", "OK"),
          "safety: min separation from metrics.json and from the trace (8 m in the queue)")
    check(row(rep, "DFRPSR", "min clearance (m)", "4.00", "4.00", "1.00", "OK"),
          "safety: min clearance from metrics.json and from the trace vs the obstacles")
    check(row(rep, "sense & avoid", "min separation (m)", "4.00", "4.00", "3.00", "OK")
          and row(rep, "sense & avoid", "min clearance (m)", "2.00", "2.00", "1.00", "OK"),
          "safety: sense & avoid separation 4 m, clearance 2 m")
    check(row(rep, "queue phase, any agent in mode queue (s, trace)", "10.00–29.50", "—"),
          "timeline: queue phase from the trace's mode column")
    check("2 obstacle(s)" in rep, "scenario obstacles read with tomllib")
    check("agree with metrics.json within" in rep,
          "cross-check: trace-derived follow distances agree with metrics.json")
    for f in FIGS:
        check(f"]({f})" in rep, f"report.md links {f}")
    check("whiskers" in rep and "1.5 IQR" in rep, "report states the box plot's whisker rule")

    # --- determinism: same inputs, same bytes ---
    out2 = os.path.join(full, "report2")
    r = run(tool + ["--dfrpsr", a, "--sense-avoid", b, "--out", out2, "--scenario", scen,
                    "--title", "Synthetic gap"])
    same = r.returncode == 0 and all(
        os.path.isfile(os.path.join(out2, f))
        and open(os.path.join(out, f), "rb").read() == open(os.path.join(out2, f), "rb").read()
        for f in FIGS + ["report.md", "immediate_leader.csv"])
    check(same, "a second run writes byte-identical PNGs and report.md")

    # --- the paper's metric against an independent recomputation from trace.csv ---
    immediate_leader_case(tool, tmp)

    # --- the directories swapped: the report warns ---
    r = run(tool + ["--dfrpsr", b, "--sense-avoid", a, "--out", os.path.join(full, "swapped")])
    rep_sw = read(os.path.join(full, "swapped", "report.md")) if r.returncode == 0 else ""
    check(r.returncode == 0 and "are the directories swapped?" in rep_sw,
          "swapped directories: exit 0, the report asks whether they are swapped")
    check("does NOT regain the formation earlier" in rep_sw,
          "swapped directories: the honest opposite statement")
    check('(metrics.json "file"), 2 obstacle(s)' in rep_sw,
          "without --scenario the scenario named in metrics.json is used")

    # --- metrics.json and the trace disagree on safety: flagged, never hidden ---
    mpath = os.path.join(a, "metrics.json")
    with open(mpath) as f:
        m = json.load(f)
    m["safety"]["min_separation_m"] = 9.0      # the trace says 8.0
    m["safety"]["separation_bound_m"] = 8.5
    with open(mpath, "w") as f:
        json.dump(m, f)
    r = run(tool + ["--dfrpsr", a, "--out", os.path.join(full, "tampered")])
    rep_t = read(os.path.join(full, "tampered", "report.md")) if r.returncode == 0 else ""
    check(row(rep_t, "DFRPSR", "min separation (m)", "9.00", "8.00", "8.50",
              "VIOLATED (trace.csv); metrics.json and trace.csv disagree"),
          "safety: a violation seen only in the trace is reported, with the disagreement")

    # --- missing input directory: exit 2 with a clear message ---
    missing = os.path.join(tmp, "no_such_dir")
    r = run(tool + ["--dfrpsr", missing, "--sense-avoid", b, "--out",
                    os.path.join(tmp, "r_missing")])
    check(r.returncode == 2, f"missing input directory: exit 2 (got {r.returncode})")
    check("does not exist" in r.stderr and missing in r.stderr,
          f"missing input directory: the message names it ({r.stderr.strip()[:200]})")
    check(not os.path.exists(os.path.join(tmp, "r_missing", "report.md")),
          "missing input directory: no report written")
    empty = os.path.join(tmp, "empty_dir")
    os.makedirs(empty)
    r = run(tool + ["--dfrpsr", a, "--sense-avoid", empty, "--out", os.path.join(tmp, "r_e")])
    check(r.returncode == 2 and "trace.csv" in r.stderr,
          f"directory without trace.csv: exit 2, names trace.csv (got {r.returncode})")
    bad = os.path.join(tmp, "bad_trace")
    os.makedirs(bad)
    with open(os.path.join(bad, "trace.csv"), "w") as f:
        f.write("tick,t_s,agent,x_m\n0,0.0,1,0.0\n")
    r = run(tool + ["--dfrpsr", bad, "--out", os.path.join(tmp, "r_b")])
    check(r.returncode == 2 and "lacks column" in r.stderr and "leader" in r.stderr,
          f"trace.csv without the needed columns: exit 2, names them (got {r.returncode})")
    r = run(tool + ["--dfrpsr", a, "--out", os.path.join(tmp, "r_s"), "--scenario",
                    os.path.join(tmp, "nope.toml")])
    check(r.returncode == 2 and "nope.toml" in r.stderr,
          f"missing --scenario file: exit 2 (got {r.returncode})")

    # --- metrics.json without "mission": figures still made, the gap named ---
    nm = os.path.join(tmp, "no_mission")
    a, b, scen = make_runs(nm, with_mission=False)
    out = os.path.join(nm, "report")
    r = run(tool + ["--dfrpsr", a, "--sense-avoid", b, "--out", out])
    check(r.returncode == 0, f"no mission section: exit 0 (got {r.returncode}: "
          f"{r.stderr[-600:]})")
    for f in FIGS:
        check(png_ok(os.path.join(out, f)), f"no mission section: {f} is a PNG")
    rep = read(os.path.join(out, "report.md")) if r.returncode == 0 else ""
    check('metrics.json has no "mission"' in rep, "no mission section: the report says so")
    check(row(rep, "Formation regained at (s), DFRPSR", "30.00", "97", "result",
              "trace.csv estimate"),
          "no mission section: reformation estimated from slot_error_m (30.00, DFRPSR)")
    check(row(rep, "Formation regained at (s), sense & avoid", "36.00", "111", "result",
              "trace.csv estimate"),
          "no mission section: reformation estimated from slot_error_m (36.00, S&A)")
    check(row(rep, "d21 min (m)", "8.00", "12.8"), "no mission section: d21 from the trace")
    check(row(rep, "Time through the gap (s), DFRPSR", "—", "25"),
          "no mission section: time through the gap shown as missing")
    check("no obstacles drawn" in rep or "obstacles not drawn" in rep,
          "no scenario file: the report says obstacles are not drawn")

    # --- metrics.json missing altogether, no sense & avoid run ---
    os.remove(os.path.join(a, "metrics.json"))
    out = os.path.join(nm, "report_solo")
    r = run(tool + ["--dfrpsr", a, "--out", out])
    rep = read(os.path.join(out, "report.md")) if r.returncode == 0 else ""
    check(r.returncode == 0 and "metrics.json is missing" in rep
          and png_ok(os.path.join(out, "fig2b_distances_dfrpsr.png"))
          and png_ok(os.path.join(out, "fig3_distance_boxplot.png")),
          "no metrics.json, DFRPSR only: exit 0, figures made, the report says so")
    check("no sense & avoid run" in rep, "DFRPSR only: the report says the comparison is missing")

    # --- injected faults (metrics.json "events"): a table in report.md, marks in the figures ---
    check("## Injected faults" not in read(rep_path), "no fault events: no faults section")
    fa = os.path.join(tmp, "faults")
    a, b, scen = make_runs(fa, with_file=True)
    twin = os.path.join(tmp, "faults_twin")
    ta, tb, tscen = make_runs(twin, with_file=True)
    mpath = os.path.join(a, "metrics.json")
    m = json.load(open(mpath))
    m["events"] = [
        {"kind": "fault", "t_s": 20.0, "text": "UAV 2 controller crashed (injected)",
         "agents": [2]},
        {"kind": "fault", "t_s": 5.0, "duration_s": 4.0, "agents": [1, 3],
         "text": "burst frame loss | at UAVs 1, 3 (injected)"},
        {"kind": "gap_entry", "t_s": 12.0, "text": "not a fault"},
        {"kind": "fault", "t_s": "soon", "text": "malformed: ignored"},
        "not an object"]
    with open(mpath, "w") as f:
        json.dump(m, f)
    outs = []
    for d_dir, s_dir, sc, name in ((a, b, scen, "with"), (ta, tb, tscen, "without")):
        o = os.path.join(tmp, f"faults_report_{name}")
        r = run(tool + ["--dfrpsr", d_dir, "--sense-avoid", s_dir, "--out", o, "--scenario", sc,
                        "--title", "Synthetic gap"])
        check(r.returncode == 0, f"fault events ({name}): exit 0 (got {r.returncode}: "
              f"{r.stderr[-600:]})")
        outs.append(o)
    rep = read(os.path.join(outs[0], "report.md"))
    check("## Injected faults" in rep, "fault events: report.md has an injected faults section")
    check(row(rep, "DFRPSR", "F1", "5.0", "4.0", "1, 3", "burst frame loss \\| at UAVs 1, 3 (injected)"),
          "fault events: F1 is the earliest, with its window, agents and escaped text")
    check(row(rep, "DFRPSR", "F2", "20.0", "—", "2", "UAV 2 controller crashed (injected)"),
          "fault events: F2 without a window shows none")
    check("F3" not in rep and "not a fault" not in rep and "malformed" not in rep,
          "fault events: other kinds and malformed events are left out")
    for f in ("fig2a_trajectories.png", "fig2b_distances_dfrpsr.png",
              "fig2b_immediate_leader_dfrpsr.png"):
        with open(os.path.join(outs[0], f), "rb") as x, open(os.path.join(outs[1], f), "rb") as y:
            check(x.read() != y.read(), f"fault events: {f} is marked (differs from the run "
                  "without faults)")
    for f in ("fig2a_trajectories_sense_avoid.png", "fig2c_distances_sense_avoid.png"):
        with open(os.path.join(outs[0], f), "rb") as x, open(os.path.join(outs[1], f), "rb") as y:
            check(x.read() == y.read(), f"fault events: {f} of the run without faults unchanged")


if __name__ == "__main__":
    sys.exit(main())
