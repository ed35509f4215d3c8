#!/usr/bin/python3
"""swarm_report: the paper's figures and a Markdown "ours vs paper" report from two swarm_sim runs.

    swarm_report.py --dfrpsr OUT_A --sense-avoid OUT_B --out REPORT_DIR
                    [--scenario FILE.toml] [--title TEXT] [--whiskers iqr|range] [--dpi N]
                    [--label TEXT] [--variant LABEL=DFRPSR_DIR[,SA_DIR]]...

OUT_A and OUT_B are swarm_sim output directories (trace.csv, metrics.json). REPORT_DIR receives
fig2a_trajectories.png (+ fig2a_trajectories_sense_avoid.png), fig2b_distances_dfrpsr.png,
fig2c_distances_sense_avoid.png, fig2b_immediate_leader_dfrpsr.png, fig3_distance_boxplot.png,
immediate_leader.csv (the paper's distance to the immediate leader, every sample) and report.md.
--variant sets other scenarios' runs beside the main ones in the tables. docs/REPORT.md
describes every figure and number.

trace.csv is required; metrics.json is used where present, and whatever it lacks (the whole
file, its "mission" section, a key) is named in the report and, where possible, recomputed
from trace.csv. A directory's manifest.json (written last by swarm_sim: the run identity and
every output's size and SHA-256) is checked first: files that do not match it, or that it does
not list, are refused (exit 2: the directory mixes runs); a run that did not complete
(interrupted, stopped) is flagged at the top of the report; a directory without a manifest is
noted as unchecked. Obstacles come from --scenario, else from the scenario file named in
metrics.json ("file"), else they are not drawn.

Exit status: 0 report written; 2 usage error or missing/unusable input (message on stderr);
1 unexpected error. Run it with Debian's /usr/bin/python3 (numpy, matplotlib).
"""

import argparse
import csv
import hashlib
import json
import math
import os
import sys
from pathlib import Path

import scenario_view
from scenario_view import InputError, number as num, run_main

PROG = "swarm_report"

# The paper's numbers (Simulation Results). None = the paper gives no value.
PAPER_REGAINED_S = {"dfrpsr": 97.0, "sense_avoid": 111.0}
PAPER_DIST = {  # pair label -> (min, max, median)
    "d21": (12.8, 40.0, None),
    "d31": (7.81, 38.0, None),
    "d42": (9.0, 22.82, 14.86),
}
PAPER_DIST_TEXT = {  # as printed in the paper
    "d21": ("12.8", "40", None),
    "d31": ("7.81", "38", None),
    "d42": ("9", "22.82", "14.86"),
}
# Landmarks the reference scenario was built to reproduce (scenarios/paper.toml's header):
# the report marks them as inputs, not results.
PAPER_DIST_INPUTS = {("d42", "median")}   # the V spacing, 15 m, comes from it
RESULT = "result"
INPUT = "input (fitted)"
PAPER_RESHAPE_START_S = 17.0  # "at around t = 17s, the drones started reshaping"
PAPER_GAP_ENTRY_S = 31.0      # "From t = 31s to t = 56s ... navigating through the gap"
PAPER_GAP_EXIT_S = 56.0

MODE_NAMES = {0: "standby", 1: "formation", 2: "avoidance", 3: "reshape", 4: "queue",
              5: "turn_back", 6: "sense_avoid", 7: "failsafe"}
MODE_QUEUE = 4

TRACE_REQUIRED = ("tick", "t_s", "agent", "x_m", "y_m", "leader")
TRACE_OPTIONAL = ("mode", "slot", "slot_error_m")

DEFAULT_SLOT_TOLERANCE_M = 1.0   # scenarios/README.md, [dfrpsr] slot_tolerance_m
DEFAULT_FORMATION_HOLD_S = 5.0   # sim_host/include/sim_host/mission_metrics.hpp, kFormationHold_s
DEFAULT_SEPARATION_M = 3.0       # [safety] separation_m
DEFAULT_CLEARANCE_M = 1.0        # [safety] clearance_m
CROSSCHECK_TOL_M = 0.05          # trace-derived vs metrics.json follow distances
CROSSCHECK_TOL_S = 0.05          # trace-derived vs metrics.json reformation time

FIG_FILES = {
    "fig2a": "fig2a_trajectories.png",
    "fig2a_sa": "fig2a_trajectories_sense_avoid.png",
    "fig2b": "fig2b_distances_dfrpsr.png",
    "fig2c": "fig2c_distances_sense_avoid.png",
    "fig3": "fig3_distance_boxplot.png",
    "fig2b_imm": "fig2b_immediate_leader_dfrpsr.png",
}

np = None   # imported in main() so that --help works without numpy/matplotlib
plt = None


# ------------------------------------------------------------------------------------------
# Small helpers


def fmt(v, nd=2):
    """A number for the report, or an em dash when there is none."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)) and not math.isfinite(float(v)):
        return "—"
    if isinstance(v, int):
        return str(v)
    return f"{float(v):.{nd}f}"


def v_leader(agent):
    """The immediate leader in the V: 2 and 3 follow 1, 4 follows 2, 5 follows 3, ..."""
    if agent <= 1:
        return 0
    if agent <= 3:
        return 1
    return agent - 2


def pair_label(a, b):
    return f"d{a}{b}" if a < 10 and b < 10 else f"d{a},{b}"


def md_escape(s):
    return str(s).replace("|", "\\|")


# ------------------------------------------------------------------------------------------
# Inputs


class Run:
    """One swarm_sim output directory, loaded."""

    def __init__(self, key, label, directory):
        self.key = key            # "dfrpsr" | "sense_avoid"
        self.label = label        # "DFRPSR" | "sense & avoid"
        self.dir = Path(directory)
        self.notes = []           # what is missing or odd, for the report
        self.metrics = {}
        self.metrics_ok = False
        self.scenario = None      # parsed scenario (dict) or None
        self.scenario_path = None
        self.obstacles = []       # list of (name, [(x, y), ...])
        self.route = []
        self.identity = None      # manifest.json "run", when the directory has a manifest
        self.incomplete = None    # why the run's numbers cover only part of it, or None

    def note(self, text):
        self.notes.append(text)

    # --- metrics.json helpers ---
    def m(self, *keys):
        """metrics[k0][k1]..., or None when any level is missing."""
        cur = self.metrics
        for k in keys:
            if not isinstance(cur, dict) or k not in cur:
                return None
            cur = cur[k]
        return cur

    def mission(self, key, record_missing=True):
        mission = self.metrics.get("mission") if isinstance(self.metrics, dict) else None
        if not isinstance(mission, dict):
            return None
        if key not in mission:
            if record_missing:
                self.note(f'metrics.json: "mission" has no "{key}"')
            return None
        return mission[key]


def load_run(key, label, directory):
    run = Run(key, label, directory)
    d = run.dir
    if not d.exists():
        raise InputError(f"{label} output directory {d} does not exist")
    if not d.is_dir():
        raise InputError(f"{label} output directory {d} is not a directory")
    check_manifest(run)
    trace = d / "trace.csv"
    if not trace.is_file():
        raise InputError(f"{label} run: {trace} is missing (is {d} a swarm_sim output "
                         "directory?)")
    load_trace(run, trace)
    load_metrics(run, d / "metrics.json")
    return run


MANIFEST_FORMAT = "swarm_sim run manifest 1"


def file_digest(path):
    h = hashlib.sha256()
    n = 0
    with open(path, "rb") as f:
        while True:
            b = f.read(1 << 20)
            if not b:
                break
            h.update(b)
            n += len(b)
    return n, h.hexdigest()


def check_manifest(run):
    """The directory's files are the ones its manifest.json names, byte for byte; refuses
    (InputError) a directory that mixes runs, notes one without a manifest."""
    d = run.dir
    path = d / "manifest.json"
    partial = sorted(p.name for p in d.glob("*.partial"))
    if not path.is_file():
        if partial:
            raise InputError(f"{run.label} run {d}: no manifest.json and {', '.join(partial)}: "
                             "the run was killed before it ended; run it again")
        run.note("no manifest.json (a swarm_sim without run manifests, or files put together "
                 "by hand): trace.csv and metrics.json are not checked to be of one run")
        print(f"{PROG}: warning: {path} is missing: cannot check that the files of {d} are "
              "of one run", file=sys.stderr)
        return
    try:
        with open(path) as f:
            man = json.load(f)
    except (OSError, ValueError) as e:
        raise InputError(f"{path} is unreadable ({e})") from e
    if not isinstance(man, dict) or man.get("format") != MANIFEST_FORMAT \
            or not isinstance(man.get("files"), dict) or not isinstance(man.get("run"), dict):
        raise InputError(f"{path} is not a swarm_sim run manifest (\"{MANIFEST_FORMAT}\")")
    files = man["files"]
    for name in ("trace.csv", "metrics.json"):
        if name not in files and (d / name).exists():
            raise InputError(f"{d / name} is not an output of the run in {path} (the manifest "
                             "does not list it): a file left by another run")
    for name, want in sorted(files.items()):
        p = d / name
        if not p.is_file():
            raise InputError(f"{p} is missing, but {path} lists it")
        try:
            size, sha = file_digest(p)
        except OSError as e:
            raise InputError(f"cannot read {p}: {e.strerror}") from e
        if not isinstance(want, dict) or size != want.get("bytes") or sha != want.get("sha256"):
            raise InputError(f"{p} ({size} bytes) is not the file the run in {path} wrote "
                             f"({want.get('bytes') if isinstance(want, dict) else '?'} bytes, "
                             "another SHA-256): the directory mixes the files of different runs")
    run.identity = man["run"]
    end = run.identity.get("end")
    if end != "complete":
        why = run.identity.get("error")
        text = (f"the run did not complete: it ended \"{end}\" after "
                f"{run.identity.get('ticks')} of {run.identity.get('planned_ticks')} ticks"
                + (f" ({why})" if why else "") + "; every number covers only the ticks run")
        run.note(text)
        run.incomplete = text
        print(f"{PROG}: warning: {run.label} run {d}: {text}", file=sys.stderr)


def load_trace(run, path):
    try:
        f = open(path, newline="")
    except OSError as e:
        raise InputError(f"cannot open {path}: {e.strerror}") from e
    with f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise InputError(f"{path}: empty file (no header line)")
        header = [h.strip() for h in header]
        missing = [c for c in TRACE_REQUIRED if c not in header]
        if missing:
            raise InputError(f"{path}: header lacks column(s) {', '.join(missing)} "
                             f"(header: {','.join(header)})")
        cols = [c for c in TRACE_REQUIRED + TRACE_OPTIONAL if c in header]
        idx = [header.index(c) for c in cols]
        width = len(header)
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != width:
                raise InputError(f"{path}:{lineno}: {len(row)} fields, the header has {width}")
            try:
                rows.append([float(row[i]) for i in idx])
            except ValueError as e:
                raise InputError(f"{path}:{lineno}: not a number ({e})") from e
    if not rows:
        raise InputError(f"{path}: no data rows")
    for c in TRACE_OPTIONAL:
        if c not in cols:
            run.note(f"trace.csv has no column {c}")
    a = np.asarray(rows, dtype=float)
    col = {c: a[:, i] for i, c in enumerate(cols)}
    for c in ("tick", "agent", "leader"):
        if not np.all(np.isfinite(col[c])):
            raise InputError(f"{path}: column {c} has non-finite values")

    ticks, ti = np.unique(col["tick"].astype(np.int64), return_inverse=True)
    agents, ai = np.unique(col["agent"].astype(np.int64), return_inverse=True)
    T, N = len(ticks), len(agents)
    t = np.full(T, np.nan)
    t[ti] = col["t_s"]   # every row of a tick carries the same t_s
    if np.any(np.isnan(t)):
        raise InputError(f"{path}: t_s is missing or not a number on some ticks")

    def grid(values, fill, dtype=float):
        g = np.full((T, N), fill, dtype=dtype)
        g[ti, ai] = values
        return g

    present = grid(1, 0, dtype=np.int8).astype(bool)
    if int(present.sum()) != len(rows):
        run.note(f"trace.csv: {len(rows) - int(present.sum())} duplicate (tick, agent) rows; "
                 "the last one of each was used")
    if not present.all():
        run.note(f"trace.csv: {int((~present).sum())} (tick, agent) rows are absent; those "
                 "samples are gaps")
    run.ticks = ticks
    run.t = t
    run.agents = [int(x) for x in agents]
    run.col_of = {aid: j for j, aid in enumerate(run.agents)}
    run.x = grid(col["x_m"], np.nan)
    run.y = grid(col["y_m"], np.nan)
    if not np.any(np.isfinite(run.x) & np.isfinite(run.y)):
        raise InputError(f"{path}: no finite x_m, y_m position in any row")
    run.leader = grid(col["leader"].astype(np.int64), 0, dtype=np.int64)
    run.mode = grid(col["mode"].astype(np.int64), -1, dtype=np.int64) if "mode" in col else None
    run.slot_err = grid(col["slot_error_m"], np.nan) if "slot_error_m" in col else None
    run.slot = grid(col["slot"].astype(np.int64), 0, dtype=np.int64) if "slot" in col else None
    run.n_rows = len(rows)
    compute_pairs(run)
    compute_immediate(run)


def compute_pairs(run):
    """Distance from each agent A to the agent B it follows, per tick (NaN where A does not
    follow B): {(A, B): array[T]}."""
    run.pairs = {}
    for a in run.agents:
        ja = run.col_of[a]
        for b in sorted(set(int(v) for v in np.unique(run.leader[:, ja])) - {0}):
            if b == a:
                run.note(f"trace.csv: agent {a} names itself as its leader; ignored")
                continue
            if b not in run.col_of:
                run.note(f"trace.csv: agent {a} follows agent {b}, which is not in the trace; "
                         f"pair {pair_label(a, b)} ignored")
                continue
            jb = run.col_of[b]
            active = run.leader[:, ja] == b
            d = np.hypot(run.x[:, ja] - run.x[:, jb], run.y[:, ja] - run.y[:, jb])
            d = np.where(active, d, np.nan)
            if np.any(np.isfinite(d)):
                run.pairs[(a, b)] = d


def immediate_leader_slot(slot):
    """firmware/formation.hpp: the slot ahead on the same leg (1 for slots 2 and 3)."""
    return np.where(slot <= 3, 1, slot - 2)


def compute_immediate(run):
    """The paper's Figure 2(b)/3 metric: for each follower A and every tick, the distance from
    A to its immediate leader I(A, t), the agent A keeps its place behind: its V predecessor
    in formation, its temporary leader in the queue (docs/REPORT.md, "Distance to the
    immediate leader"). From trace.csv:

        I(A, t) = leader(A, t), except where leader(A, t) = 1, slot(A, t) > 3 and mode(A, t) is
                  neither reshape (3) nor queue (4): there the trace names UAV 1 as the
                  reference of a Turn-Back slot (slots referenced to the swarm leader), and
                  I(A, t) is the V predecessor, the agent whose slot at t is slot(A, t) - 2.
        no sample where I(A, t) is 0 (standby, failsafe, the leader itself), A, or an agent
        not in the trace.

    Without a slot column, slot(A, t) = A (IDs are the initial slots). Sets run.imm
    {A: distance array[T]} and run.imm_leader {A: int array[T] of I(A, t), 0 = none}."""
    T = len(run.t)
    run.imm, run.imm_leader, run.imm_temporary = {}, {}, {}
    slot = run.slot if run.slot is not None else \
        np.tile(np.asarray(run.agents, dtype=np.int64), (T, 1))
    # agent_of[t, s]: the agent in slot s at tick t (0 = none)
    smax = int(max(int(slot.max()), 1))
    agent_of = np.zeros((T, smax + 1), dtype=np.int64)
    rows = np.arange(T)
    for a in run.agents:
        j = run.col_of[a]
        s_ = slot[:, j]
        ok = (s_ >= 1) & (s_ <= smax)
        agent_of[rows[ok], s_[ok]] = a
    for a in run.agents:
        j = run.col_of[a]
        lead = run.leader[:, j].copy()
        s_ = slot[:, j]
        pred_slot = np.clip(immediate_leader_slot(s_), 0, smax)
        vpred = agent_of[rows, pred_slot]
        in_queue = np.isin(run.mode[:, j], (3, 4)) if run.mode is not None else \
            np.zeros(T, dtype=bool)
        turn_back_ref = (lead == 1) & (s_ > 3) & ~in_queue
        lead = np.where(turn_back_ref, vpred, lead)
        known = np.isin(lead, np.asarray(run.agents, dtype=np.int64)) & (lead != a)
        lead = np.where(known, lead, 0)
        if not known.any():
            continue
        jb = np.array([run.col_of.get(int(b), 0) for b in lead])
        d = np.hypot(run.x[:, j] - run.x[rows, jb], run.y[:, j] - run.y[rows, jb])
        run.imm[a] = np.where(known, d, np.nan)
        run.imm_leader[a] = lead
        run.imm_temporary[a] = known & (lead != vpred)


def write_immediate_csv(run, path):
    """immediate_leader.csv: one row per follower per tick with an immediate leader."""
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write("tick,t_s,agent,immediate_leader,kind,distance_m\n")
        for i in range(len(run.t)):
            for a in sorted(run.imm):
                b = int(run.imm_leader[a][i])
                if b == 0:
                    continue
                kind = "temporary" if run.imm_temporary[a][i] else "v"
                f.write(f"{int(run.ticks[i])},{run.t[i]:.3f},{a},{b},{kind},"
                        f"{run.imm[a][i]:.4f}\n")


def load_metrics(run, path):
    if not path.is_file():
        run.note("metrics.json is missing: every number below comes from trace.csv")
        print(f"{PROG}: warning: {path} is missing; using trace.csv only", file=sys.stderr)
        return
    try:
        with open(path) as f:
            m = json.load(f)
    except (OSError, ValueError) as e:
        run.note(f"metrics.json is unreadable ({e}): every number below comes from trace.csv")
        print(f"{PROG}: warning: {path} is unreadable ({e}); using trace.csv only",
              file=sys.stderr)
        return
    if not isinstance(m, dict):
        run.note("metrics.json is not a JSON object: ignored")
        return
    run.metrics = m
    run.metrics_ok = True
    if run.identity is not None and isinstance(m.get("run"), dict) \
            and m["run"].get("id") != run.identity.get("id"):
        raise InputError(f"{path}: run id {m['run'].get('id')} is not the manifest's "
                         f"{run.identity.get('id')}: the directory mixes runs")
    for k in ("scenario", "algorithm", "agents", "step_ms", "safety", "mission"):
        if k not in m:
            what = ' (gap, reformation and destination times are not available; the ' \
                   'reformation time is estimated from trace.csv)' if k == "mission" else ""
            run.note(f'metrics.json has no "{k}"{what}')
    alg = m.get("algorithm")
    if isinstance(alg, str) and alg != run.key:
        run.note(f'metrics.json says algorithm "{alg}" but this directory was given as the '
                 f"{run.label} run (--{run.key.replace('_', '-')}): are the directories swapped?")
        print(f"{PROG}: warning: {path}: algorithm is \"{alg}\", expected \"{run.key}\"",
              file=sys.stderr)
    n = m.get("agents")
    if isinstance(n, int) and not isinstance(n, bool) and n != len(run.agents):
        run.note(f"metrics.json says {n} agents, trace.csv has {len(run.agents)}")


def load_scenario(run, explicit):
    """Obstacles, route and tolerances from a scenario TOML file."""
    path = None
    if explicit:
        path = Path(explicit)
        source = "--scenario"
    else:
        f = run.metrics.get("file") if run.metrics_ok else None
        if isinstance(f, str) and f:
            for cand in (Path(f), run.dir / f):
                if cand.is_file():
                    path = cand
                    source = 'metrics.json "file"'
                    break
            else:
                run.note(f'scenario file named in metrics.json ("{f}") not found: no obstacles '
                         "drawn, default tolerances used (pass --scenario)")
                return
        else:
            run.note("no scenario file (pass --scenario): obstacles not drawn, default "
                     "tolerances used")
            return
    sc = scenario_view.read(path)
    run.scenario = sc
    run.scenario_path = path
    run.scenario_source = source
    run.obstacles.extend(scenario_view.obstacles(sc, path, run.note))
    run.route = scenario_view.route(sc)
    scenario_view.check_name(sc, path, run.metrics if run.metrics_ok else {}, run.note)


def scenario_value(run, table, key, default):
    sc = run.scenario
    if isinstance(sc, dict) and isinstance(sc.get(table), dict):
        v = num(sc[table].get(key))
        if v is not None:
            return v, f"{run.scenario_path.name} [{table}] {key}"
    return default, f"default [{table}] {key}"


# ------------------------------------------------------------------------------------------
# Analysis


def pair_stats(d):
    v = d[np.isfinite(d)]
    if v.size == 0:
        return None
    p25, med, p75 = np.percentile(v, [25, 50, 75])
    return {"samples": int(v.size), "min": float(v.min()), "max": float(v.max()),
            "median": float(med), "p25": float(p25), "p75": float(p75)}


def span_of(mask, t):
    """(first, last) time where mask holds, or None."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return None
    return float(t[idx[0]]), float(t[idx[-1]])


def point_polygon_distance(px, py, pts):
    """Signed distance of points to a polygon: >0 outside, <0 inside."""
    d = np.full(px.shape, np.inf)
    inside = np.zeros(px.shape, dtype=bool)
    n = len(pts)
    for i in range(n):
        ax, ay = pts[i]
        bx, by = pts[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        ll = ex * ex + ey * ey
        u = np.clip(((px - ax) * ex + (py - ay) * ey) / ll, 0.0, 1.0) if ll > 0 else 0.0
        d = np.minimum(d, np.hypot(px - (ax + u * ex), py - (ay + u * ey)))
        crosses = (ay > py) != (by > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = ax + (py - ay) * ex / (ey if ey != 0 else np.inf)
        inside ^= crosses & (px < xint)
    return np.where(inside, -d, d)


def analyse(run):
    """Everything the report and figures need, from metrics.json with trace.csv fallbacks."""
    r = {}
    t = run.t
    r["t_first"], r["t_last"] = float(t[0]), float(t[-1])
    r["faults"] = fault_events(run)
    r["stats"] = {p: pair_stats(d) for p, d in sorted(run.pairs.items())}
    # the paper's metric: each follower to its immediate leader, every sample; and the V pair
    # (A, its initial V leader) at every sample, whoever A follows
    r["imm_stats"] = {a: pair_stats(d) for a, d in sorted(run.imm.items())}
    r["imm_leaders"] = {a: sorted(set(int(b) for b in run.imm_leader[a]) - {0})
                        for a in run.imm}
    r["imm_temp_leaders"] = {a: sorted(set(int(b) for b in run.imm_leader[a][run.imm_temporary[a]]))
                             for a in run.imm}
    r["vpair_stats"] = {}
    for a in run.agents:
        b = v_leader(a)
        if b in run.col_of and b != a:
            ja, jb = run.col_of[a], run.col_of[b]
            r["vpair_stats"][(a, b)] = pair_stats(
                np.hypot(run.x[:, ja] - run.x[:, jb], run.y[:, ja] - run.y[:, jb]))

    # --- follow distances from metrics.json, for the cross-check ---
    fd = run.mission("follow_distance")
    r["metrics_stats"] = {}
    if isinstance(fd, list):
        for e in fd:
            if isinstance(e, dict) and isinstance(e.get("agent"), int) \
                    and isinstance(e.get("followed"), int):
                r["metrics_stats"][(e["agent"], e["followed"])] = e

    # --- mission timeline ---
    r["gap_entry"] = num(run.mission("gap_entry_t_s"))
    r["gap_exit"] = num(run.mission("gap_exit_t_s"))
    tg = num(run.mission("time_through_gap_s"))
    r["time_through_gap_src"] = "metrics.json"
    if tg is None and r["gap_entry"] is not None and r["gap_exit"] is not None:
        tg = r["gap_exit"] - r["gap_entry"]
        r["time_through_gap_src"] = "gap_exit_t_s − gap_entry_t_s"
    r["time_through_gap"] = tg
    r["destination"] = num(run.mission("destination_t_s"))
    r["regained_flag"] = run.mission("formation_regained")
    if not isinstance(r["regained_flag"], bool):
        r["regained_flag"] = None

    # queue phase and first temporary leader, from the trace
    if run.mode is not None:
        r["queue_span"] = span_of(np.any(run.mode == MODE_QUEUE, axis=1), t)
    else:
        r["queue_span"] = None
    vl = np.array([v_leader(a) for a in run.agents])
    temp = (run.leader != 0) & (run.leader != vl[None, :])
    r["temp_leader_span"] = span_of(np.any(temp, axis=1), t)

    # --- reformation: metrics.json, and an estimate from slot_error_m ---
    tol, tol_src = scenario_value(run, "dfrpsr", "slot_tolerance_m", DEFAULT_SLOT_TOLERANCE_M)
    r["slot_tol"], r["slot_tol_src"] = tol, tol_src
    hold = num(run.mission("formation_hold_s"))
    r["formation_hold"] = hold if hold is not None else DEFAULT_FORMATION_HOLD_S
    r["reform_trace"] = None
    r["reform_trace_state"] = "no slot_error_m column"
    if run.slot_err is not None:
        # metrics.json's definition: the first time after the gap exit from which every
        # agent stays within the tolerance for the hold time. Without the gap exit: after the
        # first tick out of tolerance (the formation must have been lost to be regained).
        viol = np.any(run.slot_err > tol, axis=1)
        if r["gap_exit"] is not None:
            start = r["gap_exit"]
        elif viol.any():
            start = float(t[int(np.flatnonzero(viol)[0])])
        else:
            start = float(t[0])
        ok = ~viol & (t >= start)
        dt = float(t[1] - t[0]) if t.size > 1 else 0.0
        since = None
        for i in range(t.size):
            if not ok[i]:
                since = None
                continue
            if since is None:
                since = i
            if t[i] - t[since] >= r["formation_hold"] - 0.5 * dt:
                r["reform_trace"] = float(t[since])
                break
        if r["reform_trace"] is not None:
            r["reform_trace_state"] = "ok" if viol.any() else "never out of tolerance"
        else:
            r["reform_trace_state"] = (f"not within tolerance for {r['formation_hold']:g} s "
                                       "before the end of the run")
    mission = run.metrics.get("mission") if run.metrics_ok else None
    r["has_mission"] = isinstance(mission, dict)
    if r["has_mission"] and "reformation_t_s" in mission:
        r["reform_metrics_present"] = True
        r["reform_metrics"] = num(mission["reformation_t_s"])   # None = never
    else:
        r["reform_metrics_present"] = False
        r["reform_metrics"] = None
        if r["has_mission"]:
            run.note('metrics.json: "mission" has no "reformation_t_s"')
    if r["reform_metrics_present"]:
        r["reform"], r["reform_src"] = r["reform_metrics"], "metrics.json"
    else:
        r["reform"], r["reform_src"] = r["reform_trace"], "trace.csv estimate"
    r["reform_unknown"] = r["reform"] is None and not r["reform_metrics_present"] \
        and run.slot_err is None
    ra = num(run.mission("reformation_after_exit_s"))
    r["reform_after_exit_src"] = "metrics.json"
    if ra is None and r["reform"] is not None and r["gap_exit"] is not None:
        ra = r["reform"] - r["gap_exit"]
        r["reform_after_exit_src"] = "reformation − gap exit"
    r["reform_after_exit"] = ra

    # --- safety ---
    sep_bound, _ = scenario_value(run, "safety", "separation_m", DEFAULT_SEPARATION_M)
    clr_bound, _ = scenario_value(run, "safety", "clearance_m", DEFAULT_CLEARANCE_M)
    mb = num(run.m("safety", "separation_bound_m"))
    cb = num(run.m("safety", "clearance_bound_m"))
    r["sep_bound"] = mb if mb is not None else sep_bound
    r["clr_bound"] = cb if cb is not None else clr_bound
    r["min_sep_metrics"] = num(run.m("safety", "min_separation_m"))
    r["min_clr_metrics"] = num(run.m("safety", "min_clearance_m"))
    if run.metrics_ok and isinstance(run.metrics.get("safety"), dict):
        for k in ("min_separation_m", "min_clearance_m", "separation_bound_m",
                  "clearance_bound_m"):
            if k not in run.metrics["safety"]:
                run.note(f'metrics.json: "safety" has no "{k}"')
    N = len(run.agents)
    best = np.inf
    for i in range(N):
        for j in range(i + 1, N):
            d = np.hypot(run.x[:, i] - run.x[:, j], run.y[:, i] - run.y[:, j])
            if np.any(np.isfinite(d)):
                best = min(best, float(np.nanmin(d)))
    r["min_sep_trace"] = best if math.isfinite(best) else None
    r["min_clr_trace"] = None
    if run.obstacles:
        ok = np.isfinite(run.x) & np.isfinite(run.y)
        px, py = run.x[ok], run.y[ok]
        if px.size:
            r["min_clr_trace"] = float(min(point_polygon_distance(px, py, pts).min()
                                           for _, pts in run.obstacles))

    # --- per agent ---
    per_agent = {}
    ma = run.mission("agents")
    ma = {e["id"]: e for e in ma if isinstance(e, dict) and isinstance(e.get("id"), int)} \
        if isinstance(ma, list) else {}
    for a in run.agents:
        j = run.col_of[a]
        xy = np.column_stack([run.x[:, j], run.y[:, j]])
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        path = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
        se = run.slot_err[:, j] if run.slot_err is not None else None
        se_max = float(np.nanmax(se)) if se is not None and np.any(np.isfinite(se)) else None
        e = ma.get(a, {})
        per_agent[a] = {
            "path_trace": path,
            "path_metrics": num(e.get("path_length_m")),
            "extra_path": num(e.get("extra_path_m")),
            "max_slot_err_metrics": num(e.get("max_slot_error_m")),
            "max_slot_err_trace": se_max,
        }
    r["per_agent"] = per_agent
    return r


# ------------------------------------------------------------------------------------------
# Figures

LEADER_COLOR = "tab:green"   # the paper's UAV 1 is the green trajectory
FOLLOWER_COLORS = ["tab:blue", "tab:orange", "tab:red", "tab:purple", "tab:brown", "tab:pink",
                   "tab:gray", "tab:olive", "tab:cyan", "navy", "darkgoldenrod", "teal",
                   "crimson", "indigo", "sienna", "slategray", "darkkhaki", "deeppink",
                   "lime", "black"]


def fault_events(run):
    """The injected faults metrics.json lists in "events" (kind "fault"), each numbered F1, F2,
    ... in time order so that the figures and report.md name the same one."""
    ev = run.metrics.get("events") if isinstance(run.metrics, dict) else None
    out = []
    for e in ev if isinstance(ev, list) else []:
        if not isinstance(e, dict) or e.get("kind") != "fault":
            continue
        t0 = num(e.get("t_s"))
        if t0 is None:
            continue
        dur = num(e.get("duration_s"))
        agents = [a for a in e.get("agents", []) if isinstance(a, int) and not isinstance(a, bool)]
        out.append({"t": t0, "dur": dur if dur is not None and dur > 0 else None,
                    "agents": agents, "text": str(e.get("text", "fault"))})
    out.sort(key=lambda f: f["t"])
    for i, f in enumerate(out, 1):
        f["name"] = f"F{i}"
    return out


def mark_faults_in_time(ax, faults):
    """A hatched red band over each fault's window (a line if it has none), named F1, F2..."""
    for i, f in enumerate(faults):
        lab = "injected fault (F1..)" if i == 0 else None
        if f["dur"] is not None:
            ax.axvspan(f["t"], f["t"] + f["dur"], facecolor="none", edgecolor="tab:red",
                       hatch="//", lw=0.0, alpha=0.5, zorder=0.5, label=lab)
        else:
            ax.axvline(f["t"], color="tab:red", ls="-.", lw=1.2, label=lab)
        ax.annotate(f["name"], xy=(f["t"], 1.0), xycoords=("data", "axes fraction"),
                    xytext=(2, -10), textcoords="offset points", color="tab:red", fontsize=8)


def mark_faults_in_plane(ax, run, faults):
    """A red cross where each faulted agent was when its fault began."""
    first = True
    for f in faults:
        i = int(np.argmin(np.abs(run.t - f["t"]))) if len(run.t) else None
        for a in f["agents"]:
            j = run.col_of.get(a)
            if i is None or j is None or not (np.isfinite(run.x[i, j]) and np.isfinite(run.y[i, j])):
                continue
            ax.plot(run.x[i, j], run.y[i, j], "X", color="tab:red", ms=9, mec="k", mew=0.6,
                    zorder=8, label="fault begins (F1..)" if first else None)
            ax.annotate(f"{f['name']}: {a}", (run.x[i, j], run.y[i, j]), xytext=(4, 4),
                        textcoords="offset points", color="tab:red", fontsize=7, zorder=8)
            first = False


def agent_color(a):
    if a == 1:
        return LEADER_COLOR
    return FOLLOWER_COLORS[(a - 2) % len(FOLLOWER_COLORS)]


def save(fig, path, dpi):
    # No "Software" text chunk and no timestamp: the same inputs give the same bytes.
    fig.savefig(path, dpi=dpi, metadata={"Software": None})
    plt.close(fig)


def traj_limits(runs):
    xs, ys = [], []
    for run in runs:
        xs += [np.nanmin(run.x), np.nanmax(run.x)]
        ys += [np.nanmin(run.y), np.nanmax(run.y)]
        for _, pts in run.obstacles:
            xs += [p[0] for p in pts]
            ys += [p[1] for p in pts]
        for p in run.route:
            xs.append(p[0])
            ys.append(p[1])
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    mx = max(0.03 * (x1 - x0), 2.0)
    my = max(0.08 * (y1 - y0), 2.0)
    return x0 - mx, x1 + mx, y0 - my, y1 + my


def plot_trajectories(run, an, path, limits, title, dpi):
    x0, x1, y0, y1 = limits
    w = 11.0   # about 7.5 in of it for the axes, the rest for the legend
    h = min(max(7.5 * (y1 - y0) / max(x1 - x0, 1e-9) + 1.2, 4.0), 9.0)
    fig, ax = plt.subplots(figsize=(w, h))
    for i, (name, pts) in enumerate(run.obstacles):
        ax.add_patch(plt.Polygon(pts, closed=True, facecolor="0.55", edgecolor="0.2",
                                 alpha=0.8, zorder=1, label="obstacle" if i == 0 else None))
    for a in run.agents:
        j = run.col_of[a]
        lead = a == 1
        ax.plot(run.x[:, j], run.y[:, j], color=agent_color(a), lw=2.4 if lead else 1.2,
                zorder=4 if lead else 3, label=f"UAV {a}" + (" (leader)" if lead else ""))
        k = np.flatnonzero(np.isfinite(run.x[:, j]) & np.isfinite(run.y[:, j]))
        if k.size:
            ax.plot(run.x[k[0], j], run.y[k[0], j], "o", color=agent_color(a), ms=4, zorder=5)
            ax.plot(run.x[k[-1], j], run.y[k[-1], j], ">", color=agent_color(a), ms=5, zorder=5)
    if run.route:
        rx, ry = zip(*run.route)
        ax.plot(rx, ry, "k*", ms=11, zorder=6, label="waypoint / destination")
    reform = an["reform"]
    if reform is not None and an["reform_trace_state"] != "never out of tolerance":
        i = int(np.argmin(np.abs(run.t - reform)))
        ax.plot(run.x[i, :], run.y[i, :], "kx", ms=7, mew=1.5, zorder=7,
                label=f"formation regained ({reform:.1f} s)")
    mark_faults_in_plane(ax, run, an["faults"])
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.grid(True, lw=0.4, alpha=0.6)
    ncol = 1 if len(run.agents) <= 12 else 2
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, ncol=ncol,
              frameon=False)
    fig.tight_layout()
    save(fig, path, dpi)


def plot_distances(run, an, path, title, tlim, ylim, dpi):
    fig, ax = plt.subplots(figsize=(11, 5.2))
    if an["gap_entry"] is not None and an["gap_exit"] is not None:
        ax.axvspan(an["gap_entry"], an["gap_exit"], color="0.85", zorder=0,
                   label=f"in the gap ({an['gap_entry']:.1f}–{an['gap_exit']:.1f} s)")
    elif an["queue_span"] is not None:
        q0, q1 = an["queue_span"]
        ax.axvspan(q0, q1, color="0.85", zorder=0,
                   label=f"queue phase, from trace ({q0:.1f}–{q1:.1f} s)")
    else:
        for k, ls in (("gap_entry", "--"), ("gap_exit", ":")):
            if an[k] is not None:
                ax.axvline(an[k], color="0.4", ls=ls, lw=1,
                           label=f"gap {k[4:]} ({an[k]:.1f} s)")
    reform = an["reform"]
    if reform is not None and an["reform_trace_state"] != "never out of tolerance":
        src = "" if an["reform_src"] == "metrics.json" else ", trace estimate"
        ax.axvline(reform, color="k", ls="--", lw=1.4,
                   label=f"formation regained ({reform:.1f} s{src})")
    mark_faults_in_time(ax, an["faults"])
    for (a, b), d in sorted(run.pairs.items()):
        temp = b != v_leader(a)
        ax.plot(run.t, d, color=agent_color(a), lw=1.3, ls="--" if temp else "-",
                label=pair_label(a, b) + (" (temporary leader)" if temp else ""))
    ax.set_xlim(*tlim)
    if ylim:
        ax.set_ylim(*ylim)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance to followed agent (m)")
    ax.set_title(title)
    ax.grid(True, lw=0.4, alpha=0.6)
    n = len(run.pairs) + 2
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                  ncol=1 if n <= 18 else 2, frameon=False)
    else:
        ax.text(0.5, 0.5, "no agent follows another in the trace", ha="center", va="center",
                transform=ax.transAxes)
    fig.tight_layout()
    save(fig, path, dpi)


def plot_immediate(run, an, path, title, tlim, ylim, dpi):
    """The paper's Figure 2(b) way: one series per follower, its distance to its immediate
    leader at every sample; dashed while that is a temporary leader."""
    fig, ax = plt.subplots(figsize=(11, 5.2))
    if an["gap_entry"] is not None and an["gap_exit"] is not None:
        ax.axvspan(an["gap_entry"], an["gap_exit"], color="0.85", zorder=0,
                   label=f"in the gap ({an['gap_entry']:.1f}–{an['gap_exit']:.1f} s)")
    reform = an["reform"]
    if reform is not None and an["reform_trace_state"] != "never out of tolerance":
        ax.axvline(reform, color="k", ls="--", lw=1.4, label=f"formation regained ({reform:.1f} s)")
    mark_faults_in_time(ax, an["faults"])
    for a, d in sorted(run.imm.items()):
        temp = run.imm_temporary[a]
        lab = pair_label(a, v_leader(a))
        ax.plot(run.t, np.where(temp, np.nan, d), color=agent_color(a), lw=1.3, ls="-",
                label=f"{lab}: UAV {a} to its immediate leader")
        if temp.any():
            # the dashed part joins the solid one: include the ticks either side
            edge = temp | np.roll(temp, 1) | np.roll(temp, -1)
            ax.plot(run.t, np.where(edge, d, np.nan), color=agent_color(a), lw=1.3, ls="--",
                    label=f"{lab}: temporary leader "
                          f"({', '.join(map(str, an['imm_temp_leaders'][a]))})")
    ax.set_xlim(*tlim)
    if ylim:
        ax.set_ylim(*ylim)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance to the immediate leader (m)")
    ax.set_title(title)
    ax.grid(True, lw=0.4, alpha=0.6)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False,
                  ncol=1 if len(run.imm) <= 8 else 2)
    fig.tight_layout()
    save(fig, path, dpi)


def plot_boxplot(run, path, title, whiskers, dpi):
    # the paper's Figure 3: each follower's distance to its immediate leader, every sample
    items = [((a, v_leader(a)), d[np.isfinite(d)]) for a, d in sorted(run.imm.items())]
    items = [(p, v) for p, v in items if v.size]
    fig, ax = plt.subplots(figsize=(max(7.5, 0.6 * len(items) + 2.5), 5.2))
    if items:
        whis = (0, 100) if whiskers == "range" else 1.5
        bp = ax.boxplot([v for _, v in items], whis=whis, patch_artist=True, widths=0.6,
                        flierprops={"marker": "+", "markersize": 5, "markeredgecolor": "r"},
                        medianprops={"color": "k", "lw": 1.5})
        for box, (p, _) in zip(bp["boxes"], items):
            box.set_facecolor(agent_color(p[0]))
            box.set_alpha(0.55)
        ax.set_xticks(range(1, len(items) + 1))
        ax.set_xticklabels([pair_label(*p) for p, _ in items],
                           rotation=0 if len(items) <= 12 else 60)
        if len(items) <= 12:
            for i, (_, v) in enumerate(items, start=1):
                ax.text(i + 0.33, np.median(v), f"{np.median(v):.2f}", fontsize=7,
                        ha="left", va="center")
    else:
        ax.text(0.5, 0.5, "no follow distances in the trace", ha="center", va="center",
                transform=ax.transAxes)
    ax.set_xlabel("dAB: UAV A (V leader B) to its immediate leader, every sample")
    ax.set_ylabel("distance (m)")
    rule = "whiskers = full range (min to max)" if whiskers == "range" else \
        "whiskers = 1.5 IQR, + = outliers"
    ax.set_title(f"{title}\n(box = 25th–75th percentile, line = median, {rule})", fontsize=10)
    ax.grid(True, axis="y", lw=0.4, alpha=0.6)
    fig.tight_layout()
    save(fig, path, dpi)


# ------------------------------------------------------------------------------------------
# Report


def statement(d, da, s, sa):
    """The headline sentence comparing the two reformation times."""
    if s is None:
        head = "Only the DFRPSR run was given: no comparison with sense & avoid. "
        if da["reform_unknown"]:
            return head + "Its reformation time is unknown (no reformation_t_s, no slot_error_m)."
        if da["reform"] is not None:
            return head + f"DFRPSR regains the formation at {da['reform']:.1f} s."
        return head + f"DFRPSR never regains the formation (the run ends at {da['t_last']:.1f} s)."
    rd, rs = da["reform"], sa["reform"]
    unknown = [lab for lab, a in (("DFRPSR", da), ("sense & avoid", sa)) if a["reform_unknown"]]
    if unknown:
        return ("Cannot compare the reformation times: " + " and ".join(unknown)
                + (" have" if len(unknown) > 1 else " has")
                + " neither metrics.json mission.reformation_t_s nor a slot_error_m column "
                  "in trace.csv.")
    if rd is not None and rs is not None:
        ratio = rs / rd if rd > 0 else None
        rtxt = f"ratio {ratio:.2f}" if ratio is not None else "ratio undefined"
        ptxt = f"; paper: 97 s vs 111 s, ratio {111 / 97:.2f}"
        if rd < rs:
            return (f"DFRPSR regains the formation earlier than sense & avoid: {rd:.1f} s vs "
                    f"{rs:.1f} s ({rtxt}{ptxt}).")
        if rd > rs:
            return (f"DFRPSR does NOT regain the formation earlier than sense & avoid: "
                    f"{rd:.1f} s vs {rs:.1f} s ({rtxt}{ptxt}) — the opposite of the paper.")
        return (f"DFRPSR and sense & avoid regain the formation at the same time: {rd:.1f} s "
                f"({rtxt}{ptxt}) — the paper has DFRPSR earlier.")
    if rd is not None:
        return (f"DFRPSR regains the formation at {rd:.1f} s; sense & avoid never does "
                f"(its run ends at {sa['t_last']:.1f} s). Ratio undefined (paper: 111/97 = "
                f"{111 / 97:.2f}).")
    if rs is not None:
        return (f"DFRPSR does NOT regain the formation (its run ends at {da['t_last']:.1f} s), "
                f"while sense & avoid does at {rs:.1f} s — the opposite of the paper.")
    return ("Neither run regains the formation within its duration (DFRPSR ends at "
            f"{da['t_last']:.1f} s, sense & avoid at {sa['t_last']:.1f} s).")


def crosscheck(an):
    """Lines comparing trace-derived follow distances with metrics.json's."""
    ms = an["metrics_stats"]
    if not ms:
        return []
    out, worst = [], 0.0
    for p, st in an["stats"].items():
        e = ms.get(p)
        if e is None:
            out.append(f"{pair_label(*p)} is in the trace but not in metrics.json follow_distance")
            continue
        for k in ("min", "max", "median", "p25", "p75"):
            v = num(e.get(k))
            if v is None:
                out.append(f'{pair_label(*p)}: metrics.json has no "{k}"')
                continue
            diff = abs(v - st[k])
            worst = max(worst, diff)
            if diff > CROSSCHECK_TOL_M:
                out.append(f"{pair_label(*p)} {k}: trace {st[k]:.3f} m vs metrics.json {v:.3f} m")
        if isinstance(e.get("samples"), int) and e["samples"] != st["samples"]:
            out.append(f"{pair_label(*p)} samples: trace {st['samples']} vs metrics.json "
                       f"{e['samples']}")
    for p in ms:
        if p not in an["stats"]:
            out.append(f"{pair_label(*p)} is in metrics.json follow_distance but not in the trace")
    head = (f"trace-derived follow distances agree with metrics.json within "
            f"{CROSSCHECK_TOL_M} m (largest difference {worst:.3f} m)") if not out else \
        "trace-derived follow distances differ from metrics.json:"
    return [head] + out


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(md_escape(c) for c in r) + " |" for r in rows]
    return lines


def write_report(path, title, d, da, s, sa, figs, whiskers, variants=(), main_label="reference"):
    runs = [(d, da)] + ([(s, sa)] if s is not None else [])
    for v in variants:
        runs += [(v[1], v[2])] + ([(v[3], v[4])] if v[3] is not None else [])
    L = [f"# {title}", ""]
    L.append(f"Generated by `tools/swarm_report.py` from `{d.dir}` (DFRPSR)"
             + (f" and `{s.dir}` (sense & avoid)." if s is not None else
                "; no sense & avoid run was given (--sense-avoid)."))
    L.append("Paper: Simulation Results of `dfrpsr.tex` (Figures 2(a)–(c), 3). How to read "
             "this report: `docs/REPORT.md`.")
    for r, _ in runs:
        if r.incomplete:
            L += ["", f"**Warning ({r.label}): {r.incomplete}.**"]
    L += ["", "**" + statement(d, da, s, sa) + "**", ""]

    # --- runs ---
    L += ["## Runs", ""]
    hdr = [""] + [r.label for r, _ in runs]

    def mv(r, *k):
        v = r.m(*k)
        return "—" if v is None else str(v)
    def ident(r):
        if r.identity is None:
            return "— (no manifest.json: unchecked)"
        i = r.identity
        return (f"{i.get('id')}, {i.get('end')}, {i.get('ticks')} of {i.get('planned_ticks')} "
                f"ticks, {i.get('version')}; files match manifest.json")
    rows = [
        ["directory"] + [f"`{r.dir}`" for r, _ in runs],
        ["run (manifest.json)"] + [ident(r) for r, _ in runs],
        ["scenario (metrics.json)"] + [mv(r, "scenario") for r, _ in runs],
        ["algorithm (metrics.json)"] + [mv(r, "algorithm") for r, _ in runs],
        ["agents (metrics.json / trace)"] + [f"{mv(r, 'agents')} / {len(r.agents)}"
                                             for r, _ in runs],
        ["step (ms)"] + [mv(r, "step_ms") for r, _ in runs],
        ["trace: ticks, time span (s)"] + [f"{len(r.t)}, {a['t_first']:.2f}–{a['t_last']:.2f}"
                                           for r, a in runs],
        ["scenario file (obstacles)"] + [
            (f"`{r.scenario_path}` ({r.scenario_source}), {len(r.obstacles)} obstacle(s)"
             if r.scenario_path else "none: obstacles not drawn") for r, _ in runs],
    ]
    L += table(hdr, rows) + [""]

    # --- injected faults (metrics.json "events"), named as in the figures ---
    if any(a["faults"] for _, a in runs):
        L += ["## Injected faults", "",
              "From metrics.json `events` (kind `fault`); F1, F2, ... are the names the figures "
              "use (hatched band over the window in the distance figures, a cross where the "
              "agent was when it began in the trajectories).", ""]
        frows = []
        for r, a in runs:
            for f in a["faults"]:
                frows.append([r.label, f["name"], fmt(f["t"], 1),
                              "—" if f["dur"] is None else fmt(f["dur"], 1),
                              ", ".join(map(str, f["agents"])) or "—", f["text"]])
        L += table(["run", "fault", "from (s)", "for (s)", "UAVs", "what"], frows) + [""]

    # --- ours vs paper ---
    L += ["## Ours vs paper", ""]
    cols = [("Ours", d, da, s, sa)] if not variants else \
        [(f"Ours: {main_label}", d, da, s, sa)] + \
        [(f"Ours: {v[0]}", v[1], v[2], v[3], v[4]) for v in variants]
    rows = []

    def line(quantity, values, paper, kind, note):
        rows.append([quantity] + values + [paper, kind, note])

    def regained_src(a):
        return a["reform_src"] if a["reform"] is not None else (
            "metrics.json: null (never)" if a["reform_metrics_present"] else
            f"trace.csv estimate: {a['reform_trace_state']}")
    line("Formation regained at (s), DFRPSR", [fmt(c[2]["reform"]) for c in cols],
         fmt(PAPER_REGAINED_S["dfrpsr"], 0), RESULT, regained_src(da))
    if any(c[3] is not None for c in cols):
        line("Formation regained at (s), sense & avoid",
             [fmt(c[4]["reform"]) if c[3] is not None else "—" for c in cols],
             fmt(PAPER_REGAINED_S["sense_avoid"], 0), RESULT,
             regained_src(sa) if s is not None else "no sense & avoid run given")

        def ratio(c):
            if c[3] is None or c[4]["reform"] is None or c[2]["reform"] in (None, 0.0):
                return "—"
            return fmt(c[4]["reform"] / c[2]["reform"])
        line("Ratio sense & avoid / DFRPSR", [ratio(c) for c in cols], fmt(111 / 97), RESULT,
             "paper: 111 / 97")
    else:
        line("Formation regained at (s), sense & avoid", ["—" for _ in cols], "111", RESULT,
             "no run given")
    line("Reformation after gap exit (s), DFRPSR", [fmt(c[2]["reform_after_exit"]) for c in cols],
         fmt(PAPER_REGAINED_S["dfrpsr"] - PAPER_GAP_EXIT_S, 0), RESULT, "paper: derived, 97 − 56")
    if any(c[3] is not None for c in cols):
        line("Reformation after gap exit (s), sense & avoid",
             [fmt(c[4]["reform_after_exit"]) if c[3] is not None else "—" for c in cols], "—",
             RESULT, "paper gives no gap times for sense & avoid")
    line("Gap entry (s), DFRPSR", [fmt(c[2]["gap_entry"]) for c in cols],
         fmt(PAPER_GAP_ENTRY_S, 0), INPUT, "the obstacles' x and the start were placed for it")
    line("Gap exit (s), DFRPSR", [fmt(c[2]["gap_exit"]) for c in cols], fmt(PAPER_GAP_EXIT_S, 0),
         INPUT, "the queue spacing was chosen for it")
    line("Time through the gap (s), DFRPSR", [fmt(c[2]["time_through_gap"]) for c in cols],
         fmt(PAPER_GAP_EXIT_S - PAPER_GAP_ENTRY_S, 0), INPUT,
         "paper: derived, queue in the gap from 31 s to 56 s")
    tl = lambda a: a["temp_leader_span"][0] if a["temp_leader_span"] else None  # noqa: E731
    line("First temporary leader (reshaping starts) (s), DFRPSR", [fmt(tl(c[2])) for c in cols],
         fmt(PAPER_RESHAPE_START_S, 0), INPUT,
         "start and sensor range were placed for detection at 17 s; ours: first tick an agent "
         "follows other than its V leader (trace)")
    for lab in ("d21", "d31", "d42"):
        a_id, b_id = int(lab[1]), int(lab[2])
        pt = PAPER_DIST_TEXT[lab]
        for i, k in enumerate(("min", "max", "median")):
            vals = []
            for c in cols:
                st = c[2]["imm_stats"].get(a_id)
                vals.append(fmt(st[k]) if st and v_leader(a_id) == b_id else "—")
            st = da["imm_stats"].get(a_id)
            note = f"UAV {a_id} is not in the trace" if not st else ""
            if st and i == 0:
                note = (f"UAV {a_id} to its immediate leader, every sample ({st['samples']}); "
                        f"leaders {', '.join(map(str, da['imm_leaders'][a_id]))}")
                temp = da["imm_temp_leaders"].get(a_id)
                note += (f", temporary {', '.join(map(str, temp))}" if temp else
                         ", never a temporary one")
            kind = INPUT if (lab, k) in PAPER_DIST_INPUTS else RESULT
            line(f"{lab} {k} (m)", vals, pt[i] if pt[i] is not None else "—", kind, note)
    hdr = ["Quantity"] + [c[0] for c in cols] + ["Paper", "Kind", "Notes"]
    L += table(hdr, rows) + [""]
    L.append(f"Kind: *{RESULT}* is what the simulation produced; *{INPUT}* is a landmark the "
             "scenario file was built to reproduce (its header derives the start, the sensor "
             "range, the obstacles' position, the queue spacing and the V spacing from them), "
             "so agreement there holds by construction and confirms nothing.")
    L.append("")
    L.append("dAB here is the paper's metric (its Figures 2(b) and 3): the distance from UAV A "
             "to its immediate leader at every sample, the V predecessor in formation and the "
             "temporary leader in the queue, named after A's V leader B (docs/REPORT.md, "
             "\"Distance to the immediate leader\"; every sample is in "
             "`immediate_leader.csv`). The next section sets it beside the V pair only while A "
             "follows B and the V pair at every sample. Percentiles: linear interpolation.")
    L.append("")
    if variants:
        L.append(f"Columns: *{main_label}* is the run the rest of this report and its figures "
                 "are of; the others are the variants given with --variant (DFRPSR and, where "
                 "given, sense & avoid).")
        for v in variants:
            L.append(f"- {v[0]}: `{v[1].dir}`" + (f", sense & avoid `{v[3].dir}`" if v[3] is not None
                                                   else "") + f" ({statement(v[1], v[2], v[3], v[4])})")
        L.append("")

    # --- the three distance metrics ---
    L += ["## Distances three ways", ""]
    for lab_run, r_, a_ in [(main_label, d, da)] + [(v[0], v[1], v[2]) for v in variants]:
        L += [f"### {lab_run}" if variants else f"### {d.label}", ""]
        rows = []
        for a_id in sorted(a_["imm_stats"]):
            b_id = v_leader(a_id)
            lab = pair_label(a_id, b_id)
            st_i = a_["imm_stats"].get(a_id)
            st_f = a_["stats"].get((a_id, b_id))
            st_v = a_["vpair_stats"].get((a_id, b_id))
            pt = PAPER_DIST_TEXT.get(lab, (None, None, None))
            for i, k in enumerate(("min", "median", "max")):
                pi = {"min": 0, "max": 1, "median": 2}[k]
                rows.append([lab, k, pt[pi] if pt[pi] is not None else "—",
                             fmt(st_i[k]) if st_i else "—", fmt(st_f[k]) if st_f else "—",
                             fmt(st_v[k]) if st_v else "—"])
        L += table(["Pair", "Statistic", "Paper", "Immediate leader, every sample (paper's)",
                    "V pair, only while A follows B", "V pair, every sample"], rows) + [""]
    L.append("*Immediate leader, every sample*: UAV A to its immediate leader (the V "
             "predecessor, the temporary leader in the queue), the paper's metric. *V pair, "
             "only while A follows B*: UAV A to its V leader B over the ticks where the trace "
             "says A follows B (the earlier metric of this report, and metrics.json's "
             "`follow_distance`). *V pair, every sample*: UAV A to B at every tick, whoever A "
             "follows.")
    L.append("")

    # --- mission timeline ---
    L += ["## Mission timeline", ""]
    hdr = ["", *[r.label for r, _ in runs]]

    def row(label, vals):
        return [label] + vals
    qs = [(f"{a['queue_span'][0]:.2f}–{a['queue_span'][1]:.2f}" if a["queue_span"] else "—")
          for _, a in runs]
    ts = [(f"{a['temp_leader_span'][0]:.2f}–{a['temp_leader_span'][1]:.2f}"
           if a["temp_leader_span"] else "—") for _, a in runs]
    rows = [
        row("gap entry (s)", [fmt(a["gap_entry"]) for _, a in runs]),
        row("gap exit (s)", [fmt(a["gap_exit"]) for _, a in runs]),
        row("time through the gap (s)", [fmt(a["time_through_gap"]) for _, a in runs]),
        row("formation regained at (s), metrics.json",
            [(fmt(a["reform_metrics"]) if a["reform_metrics"] is not None else
              ("null (never)" if a["reform_metrics_present"] else "— (missing)"))
             for _, a in runs]),
        row("formation regained at (s), trace estimate",
            [fmt(a["reform_trace"]) + ("" if a["reform_trace_state"] == "ok" else
                                        f" ({a['reform_trace_state']})") for _, a in runs]),
        row("formation_regained (metrics.json)", [fmt(a["regained_flag"]) for _, a in runs]),
        row("reformation after gap exit (s)", [fmt(a["reform_after_exit"]) for _, a in runs]),
        row("destination reached at (s)", [fmt(a["destination"]) for _, a in runs]),
        row("queue phase, any agent in mode queue (s, trace)", qs),
        row("some agent follows a temporary leader (s, trace)", ts),
    ]
    L += table(hdr, rows) + [""]
    L.append("The trace estimate of the reformation time is the first tick after the gap exit "
             "from which every agent's `slot_error_m` stays within the slot tolerance "
             + ", ".join(dict.fromkeys(f"{a['slot_tol']:g} m ({a['slot_tol_src']})"
                                       for _, a in runs))
             + " for "
             + ", ".join(dict.fromkeys(f"{a['formation_hold']:g} s" for _, a in runs))
             + " (metrics.json's definition); metrics.json's `reformation_t_s` is preferred "
               "where present.")
    for r, a in runs:
        if a["reform_metrics"] is not None and a["reform_trace"] is not None and \
                a["reform_trace_state"] == "ok" and \
                abs(a["reform_metrics"] - a["reform_trace"]) > CROSSCHECK_TOL_S:
            L.append(f"Note ({r.label}): metrics.json's reformation time {a['reform_metrics']:.2f}"
                     f" s differs from the trace estimate {a['reform_trace']:.2f} s.")
    L.append("")

    # --- safety ---
    L += ["## Safety", ""]
    rows = []
    for r, a in runs:
        for what, key, bound in (("min separation (m)", "sep", a["sep_bound"]),
                                 ("min clearance (m)", "clr", a["clr_bound"])):
            vm, vt = a[f"min_{key}_metrics"], a[f"min_{key}_trace"]
            vals = [(v, src) for v, src in ((vm, "metrics.json"), (vt, "trace.csv"))
                    if v is not None]
            if not vals or bound is None:
                verdict = "—"
            else:
                bad = [src for v, src in vals if v < bound]
                verdict = "OK" if not bad else "VIOLATED (" + ", ".join(bad) + ")"
            if vm is not None and vt is not None and abs(vm - vt) > CROSSCHECK_TOL_M:
                verdict += "; metrics.json and trace.csv disagree"
            rows.append([r.label, what, fmt(vm), fmt(vt), fmt(bound), verdict])
    L += table(["Run", "Quantity", "metrics.json", "trace.csv", "Bound", "Verdict"], rows) + [""]
    L.append("trace.csv values: separation over every pair of agents and every tick; clearance "
             "(signed, negative inside) to the scenario's obstacle polygons, only when the "
             "scenario file is known. Trace positions are sampled once per tick.")
    L.append("")

    # --- follow distances, all pairs ---
    L += ["## Follow distances, all pairs", ""]
    for r, a in runs:
        L += [f"### {r.label}", ""]
        rows = []
        for (pa, pb), st in a["stats"].items():
            kind = "V leader" if pb == v_leader(pa) else "temporary"
            rows.append([pair_label(pa, pb), kind, str(st["samples"]), fmt(st["min"]),
                         fmt(st["p25"]), fmt(st["median"]), fmt(st["p75"]), fmt(st["max"])])
        if rows:
            L += table(["Pair", "Followed", "Samples", "Min", "P25", "Median", "P75", "Max"],
                       rows)
        else:
            L.append("No agent follows another in the trace.")
        L.append("")
        cc = crosscheck(a)
        if cc:
            L.append("Cross-check: " + cc[0])
            L += [f"- {x}" for x in cc[1:]]
            L.append("")
        elif a["has_mission"]:
            L += ['Cross-check: metrics.json "mission" has no usable "follow_distance".', ""]

    # --- per agent ---
    L += ["## Per agent", ""]
    for r, a in runs:
        L += [f"### {r.label}", ""]
        rows = []
        for aid in r.agents:
            e = a["per_agent"][aid]
            rows.append([f"UAV {aid}" + (" (leader)" if aid == 1 else ""),
                         fmt(e["path_metrics"]), fmt(e["path_trace"]), fmt(e["extra_path"]),
                         fmt(e["max_slot_err_metrics"]), fmt(e["max_slot_err_trace"])])
        L += table(["Agent", "Path (m), metrics", "Path (m), trace", "Extra path (m)",
                    "Max slot error (m), metrics", "Max slot error (m), trace"], rows)
        L.append("")

    # --- figures ---
    L += ["## Figures", ""]
    caps = {
        "fig2a": "Figure 2(a): trajectories of every UAV, DFRPSR (UAV 1, the leader, in green; "
                 "o start, > end, x positions when the formation is regained).",
        "fig2a_sa": "Trajectories with sense & avoid (same axes as Figure 2(a)).",
        "fig2b": "Figure 2(b): distance of each UAV to the UAV it follows, DFRPSR (dashed = "
                 "temporary leader in the queue; grey band = in the gap; dashed black line = "
                 "formation regained).",
        "fig2c": "Figure 2(c): the same with sense & avoid.",
        "fig2b_imm": "Figure 2(b) the paper's way: each UAV's distance to its immediate leader "
                     "at every sample (dashed = a temporary leader in the queue).",
        "fig3": "Figure 3: box plot of each UAV's distance to its immediate leader (every "
                "sample, the paper's metric), DFRPSR ("
                + ("whiskers = full range, min to max" if whiskers == "range" else
                   "standard box plot: whiskers at the last sample within 1.5 IQR of the box, "
                   "red + = outliers; the table's min/max are the full range") + ").",
    }
    for k in ("fig2a", "fig2a_sa", "fig2b_imm", "fig2b", "fig2c", "fig3"):
        if k in figs:
            L += [f"![{caps[k]}]({FIG_FILES[k]})", "", f"*{caps[k]}* [`{FIG_FILES[k]}`]"
                  f"({FIG_FILES[k]})", ""]
        elif k in ("fig2a_sa", "fig2c"):
            L += [f"*{caps[k]}* Not produced: no sense & avoid run was given.", ""]

    # --- what is missing ---
    L += ["## Missing or odd inputs", ""]
    any_note = False
    for r, _ in runs:
        seen = []
        for n in r.notes:
            if n not in seen:
                seen.append(n)
        for n in seen:
            L.append(f"- {r.label} (`{r.dir}`): {n}")
            any_note = True
    if s is None:
        L.append("- no sense & avoid run (--sense-avoid): Figure 2(c) and the comparison are "
                 "missing")
        any_note = True
    if not any_note:
        L.append("Nothing: every expected file, column and key was present.")
    L.append("")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(L))


# ------------------------------------------------------------------------------------------


def parse_args(argv):
    ap = argparse.ArgumentParser(
        prog="swarm_report.py",
        description="Figures 2(a)-(c) and 3 of the DFRPSR paper and a Markdown 'ours vs "
                    "paper' report from swarm_sim output directories (trace.csv, "
                    "metrics.json).",
        epilog="Exit status: 0 report written, 2 usage error or missing/unusable input, "
               "1 unexpected error. See docs/REPORT.md.")
    ap.add_argument("--dfrpsr", required=True, metavar="OUTDIR",
                    help="swarm_sim output directory of the DFRPSR run")
    ap.add_argument("--sense-avoid", metavar="OUTDIR",
                    help="swarm_sim output directory of the sense & avoid run (without it "
                         "Figure 2(c) and the comparison are left out)")
    ap.add_argument("--out", required=True, metavar="REPORT_DIR",
                    help="directory for the PNGs and report.md (created if needed)")
    ap.add_argument("--scenario", metavar="FILE.toml",
                    help="scenario file for obstacles, route and tolerances (default: the "
                         "file named in each run's metrics.json, if it exists)")
    ap.add_argument("--title", default="DFRPSR vs sense & avoid: reproduction of the paper's "
                    "simulation results", help="report title (also on the figures)")
    ap.add_argument("--whiskers", choices=("iqr", "range"), default="iqr",
                    help="Figure 3 whiskers: iqr = standard 1.5 IQR with outliers (default, "
                         "like the paper's box plot, which shows outliers), range = min to max")
    ap.add_argument("--dpi", type=int, default=110, help="PNG resolution (default 110)")
    ap.add_argument("--label", default=None,
                    help="name of the --dfrpsr/--sense-avoid runs in the comparison's columns "
                         "(default: the scenario name in metrics.json)")
    ap.add_argument("--variant", action="append", default=[], metavar="LABEL=DFRPSR_DIR[,SA_DIR]",
                    help="another scenario's runs to set beside the main ones in 'Ours vs "
                         "paper' and the tables (repeatable); its scenario file comes from its "
                         "metrics.json")
    a = ap.parse_args(argv)
    a.variants = []
    for v in a.variant:
        label, eq, dirs = v.rpartition("=")
        parts = dirs.split(",") if eq else []
        if not label.strip() or not parts or len(parts) > 2 or not all(parts):
            ap.error(f"--variant {v!r}: expected LABEL=DFRPSR_DIR or LABEL=DFRPSR_DIR,SA_DIR")
        a.variants.append((label.strip(), parts[0], parts[1] if len(parts) == 2 else None))
    if a.dpi < 30 or a.dpi > 600:
        ap.error("--dpi must be between 30 and 600")
    return a


def main(argv=None):
    args = parse_args(argv)
    global np, plt
    try:
        import numpy
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
    except ImportError as e:
        print(f"{PROG}: error: {e}; run with Debian's /usr/bin/python3 "
              "(python3-numpy, python3-matplotlib)", file=sys.stderr)
        return 1
    np, plt = numpy, pyplot
    matplotlib.rcParams.update({"svg.hashsalt": "swarm_report", "font.size": 9})

    try:
        d = load_run("dfrpsr", "DFRPSR", args.dfrpsr)
        s = load_run("sense_avoid", "sense & avoid", args.sense_avoid) \
            if args.sense_avoid else None
        if args.scenario and not Path(args.scenario).is_file():
            raise InputError(f"scenario file {args.scenario} does not exist")
        for r in (d, s):
            if r is not None:
                load_scenario(r, args.scenario)
        vruns = []
        for label, vd, vs in args.variants:
            rd = load_run("dfrpsr", f"DFRPSR ({label})", vd)
            rs = load_run("sense_avoid", f"sense & avoid ({label})", vs) if vs else None
            for r in (rd, rs):
                if r is not None:
                    load_scenario(r, None)
            vruns.append((label, rd, rs))
        if s is not None and d.dir.resolve() == s.dir.resolve():
            d.note("--dfrpsr and --sense-avoid name the same directory")
        out = Path(args.out)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise InputError(f"cannot create output directory {out}: {e.strerror}") from e
        if not os.access(out, os.W_OK):
            raise InputError(f"output directory {out} is not writable")
    except InputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2

    da = analyse(d)
    sa = analyse(s) if s is not None else None
    runs = [(d, da)] + ([(s, sa)] if s is not None else [])
    variants = [(label, rd, analyse(rd), rs, analyse(rs) if rs is not None else None)
                for label, rd, rs in vruns]
    main_label = args.label or (d.m("scenario") if isinstance(d.m("scenario"), str) else
                                "reference")
    if variants:   # name the main runs too where several scenarios share the tables
        for r in (d, s):
            if r is not None:
                r.label = f"{r.label} ({main_label})"

    figs = {}
    limits = traj_limits([r for r, _ in runs])
    plot_trajectories(d, da, out / FIG_FILES["fig2a"], limits,
                      f"Trajectories, DFRPSR ({len(d.agents)} UAVs)", args.dpi)
    figs["fig2a"] = True
    if s is not None:
        plot_trajectories(s, sa, out / FIG_FILES["fig2a_sa"], limits,
                          f"Trajectories, sense & avoid ({len(s.agents)} UAVs)", args.dpi)
        figs["fig2a_sa"] = True
    tlim = (min(a["t_first"] for _, a in runs), max(a["t_last"] for _, a in runs))
    if tlim[1] <= tlim[0]:
        tlim = (tlim[0] - 0.5, tlim[0] + 0.5)
    ymax = 0.0
    for r, _ in runs:
        for dd in list(r.pairs.values()) + list(r.imm.values()):
            if np.any(np.isfinite(dd)):
                ymax = max(ymax, float(np.nanmax(dd)))
    ylim = (0.0, ymax * 1.08 + 0.5)
    plot_distances(d, da, out / FIG_FILES["fig2b"],
                   "Distances to immediate / temporary leaders, DFRPSR", tlim, ylim, args.dpi)
    figs["fig2b"] = True
    if s is not None:
        plot_distances(s, sa, out / FIG_FILES["fig2c"],
                       "Distances to immediate leaders, sense & avoid", tlim, ylim, args.dpi)
        figs["fig2c"] = True
    plot_immediate(d, da, out / FIG_FILES["fig2b_imm"],
                   "Distance to the immediate leader, every sample (the paper's Fig. 2(b)), "
                   "DFRPSR", tlim, ylim, args.dpi)
    figs["fig2b_imm"] = True
    plot_boxplot(d, out / FIG_FILES["fig3"], "Distance relationship characteristics, DFRPSR",
                 args.whiskers, args.dpi)
    figs["fig3"] = True
    write_immediate_csv(d, out / "immediate_leader.csv")

    write_report(out / "report.md", args.title, d, da, s, sa, figs, args.whiskers, variants,
                 main_label)
    print(f"{PROG}: wrote {out / 'report.md'} and {len(figs)} figure(s) to {out}")
    print(statement(d, da, s, sa))
    return 0


if __name__ == "__main__":
    run_main(main, PROG)
