"""One swarm_sim output directory, loaded and packed for the replay page.

Reads trace.csv (every agent every tick), metrics.json, frames.log (candump -L), the scenario's
obstacles and route, the DBC's message table (can_protocol/swarm.dbc, through canmatrix) and
the events (metrics.json "events", RUN/events.json, --events files). pack() turns them into the
page's payload: a JSON header and one zlib-compressed binary buffer of little-endian columns
(docs/REPLAY.md, "The page's data").

Everything derived (links and their styles, phases, the gap, leader changes, failsafe marks)
is computed by the page's script from these columns, so the video, which is the same page
rendered headless, and the interactive page draw the same thing.
"""

import base64
import json
import sys
import zlib
from pathlib import Path

import numpy as np

FORMAT = 1

TRACE_REQUIRED = ("tick", "t_s", "agent", "x_m", "y_m", "leader")
# column -> (name in the payload, dtype, scale to integers, delta-coded along time)
TRACE_COLUMNS = {
    "x_m": ("x", np.int32, 1000, True),            # mm
    "y_m": ("y", np.int32, 1000, True),
    "vx_mps": ("vx", np.int16, 100, True),         # cm/s
    "vy_mps": ("vy", np.int16, 100, True),
    "heading_deg": ("hd", np.int16, 10, True),     # 0.1 deg
    "mode": ("mode", np.uint8, 1, True),
    "role": ("role", np.uint8, 1, True),
    "leader": ("leader", np.uint8, 1, True),
    "slot": ("slot", np.uint8, 1, True),
    "setpoint_vx_mps": ("spx", np.int16, 100, True),
    "setpoint_vy_mps": ("spy", np.int16, 100, True),
    "slot_error_m": ("err", np.int32, 1000, True),   # mm
    "rx_rejected": ("rej", np.uint32, 1, True),
    "tx_refused": ("ref", np.uint32, 1, True),
}
SEVERITIES = ("info", "notice", "warn", "fault")


sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tools/: scenario_view
from scenario_view import InputError  # noqa: E402
import scenario_view  # noqa: E402


class Run:
    def __init__(self, directory):
        self.dir = Path(directory)
        self.notes = []          # what is missing or odd, shown on the page
        self.metrics = {}
        self.scenario = {}
        self.scenario_path = None
        self.obstacles = []      # [{"name", "pts": [[x, y], ...]}]
        self.route = []
        self.frames = None       # dict of numpy arrays, or None
        self.messages = []       # DBC message table
        self.events = []         # external events (metrics.json, sidecars, mission instants)

    def note(self, text):
        if text not in self.notes:
            self.notes.append(text)


# ------------------------------------------------------------------------------------------
# trace.csv


def load_trace(run, path):
    skip = 0   # lines before the header: blank or '#' comments (loadtxt skips those too)
    try:
        with open(path, newline="") as f:
            for header in f:
                skip += 1
                if header.strip() and not header.lstrip().startswith("#"):
                    break
            else:
                header = ""
    except OSError as e:
        raise InputError(f"cannot open {path}: {e.strerror}") from e
    header = [h.strip() for h in header.strip().split(",")]
    if header == [""]:
        raise InputError(f"{path}: empty file (no header line)")
    missing = [c for c in TRACE_REQUIRED if c not in header]
    if missing:
        raise InputError(f"{path}: header lacks column(s) {', '.join(missing)} "
                         f"(header: {','.join(header)})")
    try:
        a = np.loadtxt(path, delimiter=",", skiprows=skip, ndmin=2, dtype=np.float64,
                       comments="#")
    except ValueError as e:
        raise InputError(f"{path}: malformed row ({e})") from e
    if a.size == 0:
        raise InputError(f"{path}: no data rows")
    if a.shape[1] != len(header):
        raise InputError(f"{path}: rows have {a.shape[1]} fields, the header has {len(header)}")
    col = {c: a[:, i] for i, c in enumerate(header)}
    for c in ("tick", "agent", "leader"):
        if not np.all(np.isfinite(col[c])):
            raise InputError(f"{path}: column {c} has non-finite values")
    ticks, ti = np.unique(col["tick"].astype(np.int64), return_inverse=True)
    agents, ai = np.unique(col["agent"].astype(np.int64), return_inverse=True)
    if agents[0] < 1 or agents[-1] > 127:
        raise InputError(f"{path}: agent IDs must be 1..127 (got {agents[0]}..{agents[-1]})")
    T, N = len(ticks), len(agents)
    t = np.full(T, np.nan)
    t[ti] = col["t_s"]
    if not np.all(np.isfinite(t)):
        raise InputError(f"{path}: t_s is missing or not a number on some ticks")
    if T > 1 and np.any(np.diff(t) <= 0):
        raise InputError(f"{path}: t_s does not increase with tick")
    present = np.zeros((N, T), dtype=bool)
    present[ai, ti] = True
    if int(present.sum()) != a.shape[0]:
        run.note(f"trace.csv: {a.shape[0] - int(present.sum())} duplicate (tick, agent) rows; "
                 "the last one of each is shown")
    run.ticks, run.t, run.agents = ticks, t, [int(v) for v in agents]
    run.present = present
    run.trace_cols = {}
    for c, (name, dtype, scale, _) in TRACE_COLUMNS.items():
        if c not in col:
            if c not in TRACE_REQUIRED:
                run.note(f"trace.csv has no column {c}")
            continue
        g = np.zeros((N, T), dtype=np.float64)
        v = col[c]
        if not np.all(np.isfinite(v)):
            run.note(f"trace.csv: column {c} has non-finite values, shown as 0")
            v = np.where(np.isfinite(v), v, 0.0)
        g[ai, ti] = v
        if not present.all():
            # An absent sample repeats the agent's previous one (the page does not draw it).
            for j in range(N):
                idx = np.where(present[j], np.arange(T), 0)
                np.maximum.accumulate(idx, out=idx)
                g[j] = g[j, idx]
        q = np.rint(g * scale)
        info = np.iinfo(dtype)
        if q.min() < info.min or q.max() > info.max:
            run.note(f"trace.csv: column {c} exceeds the page's range "
                     f"[{info.min / scale:g}, {info.max / scale:g}]; clamped")
            q = np.clip(q, info.min, info.max)
        run.trace_cols[name] = q.astype(np.int64)
    if not present.all():
        run.note(f"trace.csv: {int((~present).sum())} (tick, agent) samples are absent; "
                 "those agents are not drawn at those ticks")


# ------------------------------------------------------------------------------------------
# metrics.json, scenario


def load_metrics(run, path):
    if not path.is_file():
        run.note("metrics.json is missing: no mission or safety marks")
        return
    try:
        with open(path) as f:
            m = json.load(f)
    except (OSError, ValueError) as e:
        run.note(f"metrics.json is unreadable ({e}): ignored")
        return
    if not isinstance(m, dict):
        run.note("metrics.json is not a JSON object: ignored")
        return
    run.metrics = m
    n = m.get("agents")
    if isinstance(n, int) and not isinstance(n, bool) and n != len(run.agents):
        run.note(f"metrics.json says {n} agents, trace.csv has {len(run.agents)}")


_num = scenario_view.number


def load_scenario(run, explicit):
    if explicit:
        path = Path(explicit)
        if not path.is_file():
            raise InputError(f"scenario file {path} does not exist")
    else:
        f = run.metrics.get("file")
        path = None
        if isinstance(f, str) and f:
            for cand in (Path(f), run.dir / f):
                if cand.is_file():
                    path = cand
                    break
            if path is None:
                run.note(f'the scenario file named in metrics.json ("{f}") was not found: no '
                         "obstacles drawn (pass --scenario)")
                return
        else:
            run.note("no scenario file (pass --scenario): no obstacles drawn")
            return
    sc = scenario_view.read(path)
    run.scenario, run.scenario_path = sc, path
    run.obstacles = [{"name": n, "pts": [list(p) for p in pts]}
                     for n, pts in scenario_view.obstacles(sc, path, run.note)]
    run.route = [list(p) for p in scenario_view.route(sc)]
    scenario_view.check_name(sc, path, run.metrics, run.note)


# ------------------------------------------------------------------------------------------
# frames.log and the DBC


def load_frames(run, path):
    """candump -L lines "(sec.usec) iface ID#DATA". Malformed, remote and CAN FD lines are
    counted and left out."""
    if not path.is_file():
        run.note("frames.log is missing: no phase, gap or frames from the bus")
        return
    t_us, ids, flags, data = [], [], [], []
    bad = fd = 0
    first_bad = None
    with open(path, encoding="ascii", errors="replace") as f:
        for lineno, line in enumerate(f, start=1):
            p = line.split()
            if not p:
                continue
            try:
                if len(p) != 3 or p[0][0] != "(" or p[0][-1] != ")":
                    raise ValueError("not (time) iface frame")
                sec, _, usec = p[0][1:-1].partition(".")
                if not sec.isdigit() or not usec.isdigit() or len(usec) != 6:
                    raise ValueError("bad timestamp")
                ident, sep, payload = p[2].partition("#")
                if not sep:
                    raise ValueError("no '#'")
                if payload.startswith("#") or payload.startswith("R"):
                    fd += 1
                    continue
                if len(ident) not in (3, 8) or len(payload) % 2 or len(payload) > 16:
                    raise ValueError("bad identifier or data length")
                idv = int(ident, 16)
                raw = bytes.fromhex(payload)
            except ValueError as e:
                bad += 1
                if first_bad is None:
                    first_bad = f"line {lineno}: {e}"
                continue
            t_us.append(int(sec) * 1_000_000 + int(usec))
            ids.append(idv)
            flags.append(len(raw) | (0x80 if len(ident) == 8 else 0))
            data.append(raw.ljust(8, b"\0"))
    if bad:
        run.note(f"frames.log: {bad} malformed line(s) left out (first: {first_bad})")
    if fd:
        run.note(f"frames.log: {fd} remote or CAN FD frame(s) left out")
    t = np.array(t_us, dtype=np.int64)
    order = np.argsort(t, kind="stable")
    if np.any(order != np.arange(len(t))):
        run.note("frames.log: timestamps out of order; sorted by time")
    d = np.frombuffer(b"".join(data), dtype=np.uint8).reshape(-1, 8) if data else \
        np.zeros((0, 8), dtype=np.uint8)
    run.frames = {"t_us": t[order], "id": np.array(ids, dtype=np.uint32)[order],
                  "flags": np.array(flags, dtype=np.uint8)[order], "data": d[order]}


def load_dbc(run, path):
    """The message table from the generated DBC: the page decodes frames with it."""
    import contextlib
    import io
    # canmatrix reports the optional formats it lacks when imported
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        import canmatrix.formats
        try:
            db = canmatrix.formats.loadp_flat(str(path))
        except Exception as e:  # noqa: BLE001 - canmatrix raises many kinds
            raise InputError(f"cannot read the DBC {path}: {e}") from e
    msgs = []
    for fr in db.frames:
        sigs = []
        for s in sorted(fr.signals, key=lambda s: s.start_bit):
            if not s.is_little_endian:
                raise InputError(f"{path}: {fr.name}.{s.name} is big-endian; the page decodes "
                                 "little-endian signals only")
            values = {str(int(k)): str(v) for k, v in s.values.items()} if s.values else None
            sigs.append({"name": s.name, "start": int(s.start_bit), "len": int(s.size),
                         "signed": bool(s.is_signed), "scale": float(s.factor),
                         "offset": float(s.offset), "unit": s.unit or "",
                         **({"values": values} if values else {})})
        msgs.append({"name": fr.name, "id": int(fr.arbitration_id.id), "signals": sigs})
    if not msgs:
        raise InputError(f"{path}: no messages")
    run.messages = msgs


def value_names(run, message, signal):
    for m in run.messages:
        if m["name"] == message:
            for s in m["signals"]:
                if s["name"] == signal:
                    return s.get("values", {})
    return {}


# ------------------------------------------------------------------------------------------
# Events


def _event_from(obj, where, run):
    if not isinstance(obj, dict):
        raise InputError(f"{where}: an event must be a JSON object")
    t, tick = obj.get("t_s"), obj.get("tick")
    if tick is not None:
        if isinstance(tick, bool) or not isinstance(tick, int):
            raise InputError(f"{where}: tick must be an integer")
    elif _num(t) is None:
        raise InputError(f"{where}: needs t_s (seconds) or tick")
    kind = obj.get("kind")
    if not isinstance(kind, str) or not kind:
        raise InputError(f"{where}: needs kind (a non-empty string)")
    sev = obj.get("severity", "info")
    if sev not in SEVERITIES:
        raise InputError(f"{where}: severity must be one of {', '.join(SEVERITIES)}")
    agents = []
    if "agent" in obj:
        agents.append(obj["agent"])
    if "agents" in obj:
        if not isinstance(obj["agents"], list):
            raise InputError(f"{where}: agents must be a list of agent IDs")
        agents += obj["agents"]
    for a in agents:
        if isinstance(a, bool) or not isinstance(a, int):
            raise InputError(f"{where}: agent IDs must be integers")
        if a not in run.agents:
            run.note(f"{where}: agent {a} is not in the trace")
    dur = obj.get("duration_s", None)
    if dur is not None and (_num(dur) is None or dur < 0):
        raise InputError(f"{where}: duration_s must be a number >= 0")
    e = {"kind": kind, "severity": sev, "agents": agents,
         "text": str(obj.get("text", kind)), "source": where.split(":")[0]}
    if tick is not None:
        e["tick"] = tick
    else:
        e["t_s"] = float(t)
    if dur is not None:
        e["duration_s"] = float(dur)
    return e


def _events_list(doc, where):
    if isinstance(doc, dict) and "events" in doc:
        doc = doc["events"]
    if not isinstance(doc, list):
        raise InputError(f"{where}: expected a list of events or an object with \"events\"")
    return doc


def load_events(run, extra_paths):
    """External events: metrics.json "events", RUN/events.json and --events files (format in
    docs/REPLAY.md), plus the mission and safety instants metrics.json already has."""
    if "events" in run.metrics:
        for i, e in enumerate(_events_list(run.metrics["events"], "metrics.json")):
            run.events.append(_event_from(e, f"metrics.json: events[{i}]", run))
    paths = [run.dir / "events.json"] if (run.dir / "events.json").is_file() else []
    paths += [Path(p) for p in extra_paths]
    for p in paths:
        try:
            with open(p) as f:
                doc = json.load(f)
        except OSError as e:
            raise InputError(f"cannot open events file {p}: {e.strerror}") from e
        except ValueError as e:
            raise InputError(f"events file {p}: not JSON ({e})") from e
        for i, e in enumerate(_events_list(doc, str(p))):
            run.events.append(_event_from(e, f"{p.name}: events[{i}]", run))

    mission = run.metrics.get("mission") if isinstance(run.metrics.get("mission"), dict) else {}
    for key, text in (("gap_entry_t_s", "queue enters the gap"),
                      ("gap_exit_t_s", "queue leaves the gap"),
                      ("reformation_t_s", "formation regained"),
                      ("destination_t_s", "leader at the destination")):
        t = _num(mission.get(key))
        if t is not None:
            run.events.append({"kind": "mission", "severity": "notice", "agents": [],
                               "text": text, "t_s": t, "source": f"metrics.json mission.{key}"})
    safety = run.metrics.get("safety") if isinstance(run.metrics.get("safety"), dict) else {}
    pair = safety.get("min_separation_pair")
    for what, key, bound_key, agents in (
            ("closest approach", "min_separation", "separation_bound_m",
             pair if isinstance(pair, list) else None),
            ("closest to an obstacle", "min_clearance", "clearance_bound_m",
             [safety.get("min_clearance_agent")])):
        d, t = _num(safety.get(f"{key}_m")), _num(safety.get(f"{key}_t_s"))
        if d is None or t is None or agents is None:
            continue
        bound = _num(safety.get(bound_key))
        bad = bound is not None and d < bound
        run.events.append({"kind": "safety", "severity": "warn" if bad else "info",
                           "agents": [a for a in agents if isinstance(a, int)
                                      and not isinstance(a, bool)],
                           "text": f"{what} {d:.2f} m" + (f" (below {bound:g} m)" if bad else ""),
                           "t_s": t, "source": f"metrics.json safety.{key}_t_s"})


# ------------------------------------------------------------------------------------------


def load_run(directory, scenario=None, events=(), dbc=None, frames=True):
    run = Run(directory)
    d = run.dir
    if not d.is_dir():
        raise InputError(f"run directory {d} does not exist or is not a directory")
    trace = d / "trace.csv"
    if not trace.is_file():
        raise InputError(f"{trace} is missing (is {d} a swarm_sim output directory, run "
                         "without --no-trace?)")
    load_trace(run, trace)
    load_metrics(run, d / "metrics.json")
    load_scenario(run, scenario)
    if dbc is None or not Path(dbc).is_file():
        raise InputError(f"DBC file {dbc} does not exist (pass --dbc)")
    load_dbc(run, Path(dbc))
    if frames:
        load_frames(run, d / "frames.log")
    else:
        run.note("frames left out (--no-frames): no phase, gap or frames from the bus")
    load_events(run, events)
    return run


class _Packer:
    """Columns into one buffer: little-endian, optionally delta-coded along the array, byte
    planes for wide types (the high bytes of small numbers then compress away), and sparse
    (indices and values of the nonzero entries) when that is smaller."""

    def __init__(self):
        self.parts, self.off, self.specs = [], 0, {}

    def _put(self, v, dtype, shuffle=True):
        dt = np.dtype(dtype)
        size = dt.itemsize
        # Stored unsigned; deltas wrap modulo 2^bits and the page's cumulative sum in the
        # signed or unsigned type of the same width undoes that exactly.
        u = (np.asarray(v, dtype=np.int64) & ((1 << (8 * size)) - 1)).astype(f"<u{size}")
        raw = u.view(np.uint8)
        shuffle = shuffle and size > 1
        if shuffle:
            raw = raw.reshape(-1, size).T
        b = np.ascontiguousarray(raw).tobytes()
        spec = {"type": f"{'i' if dt.kind == 'i' else 'u'}{8 * size}", "off": self.off,
                "n": int(u.size), "shuffle": bool(shuffle)}
        self.parts.append(b)
        self.off += len(b)
        return spec

    def add(self, name, values, dtype, delta=False):
        v = np.asarray(values).astype(np.int64).ravel()
        if delta and v.size:
            v = np.diff(v, prepend=0)
        nz = np.flatnonzero(v)
        size = np.dtype(dtype).itemsize
        if nz.size * (4 + size) < v.size * size // 4:
            spec = {"type": f"{'i' if np.dtype(dtype).kind == 'i' else 'u'}{8 * size}",
                    "n": int(v.size), "sparse": {
                        "idx": {**self._put(np.diff(nz, prepend=0), np.uint32), "delta": True},
                        "val": {**self._put(v[nz], dtype), "delta": False}}}
        else:
            spec = self._put(v, dtype)
        spec["delta"] = bool(delta)
        self.specs[name] = spec


def pack(run, title):
    """The payload: a JSON-able header with the base64 of one zlib buffer."""
    p = _Packer()
    T, N = len(run.ticks), len(run.agents)
    p.add("tick", run.ticks, np.int32, delta=True)
    p.add("tms", np.rint(run.t * 1000), np.int32, delta=True)
    for c, (name, dtype, _, delta) in TRACE_COLUMNS.items():
        if name in run.trace_cols:
            p.add(name, run.trace_cols[name], dtype, delta=delta)
    if not run.present.all():
        p.add("present", run.present.astype(np.uint8), np.uint8, delta=True)
    nf = 0
    if run.frames is not None:
        f = run.frames
        nf = len(f["t_us"])
        dt = np.diff(f["t_us"], prepend=0)
        if nf and (dt.max() >= 2**32):
            raise InputError("frames.log: a gap of more than 71 minutes between two frames")
        p.add("f_dt", dt, np.uint32)
        p.add("f_id", f["id"], np.uint32)
        p.add("f_flags", f["flags"], np.uint8, delta=True)
        for j in range(8):
            p.add(f"f_d{j}", f["data"][:, j], np.uint8)
    blob = zlib.compress(b"".join(p.parts), 6)
    step_ms = run.metrics.get("step_ms")
    if _num(step_ms) is None:
        step_ms = float(np.median(np.diff(run.t))) * 1000 if T > 1 else 20.0
    m = run.metrics
    mission = m.get("mission") if isinstance(m.get("mission"), dict) else {}
    header = {
        "format": FORMAT,
        "title": title,
        "run": {"dir": run.dir.name, "scenario": m.get("scenario"),
                "algorithm": m.get("algorithm"), "seed": m.get("seed"),
                "step_ms": step_ms, "scenario_file": str(run.scenario_path)
                if run.scenario_path else None},
        "T": T, "N": N, "agents": run.agents, "frames": nf,
        "obstacles": run.obstacles, "route": run.route,
        "messages": run.messages,
        "events": run.events,
        "mission": {k: mission[k] for k in ("gap_entry_t_s", "gap_exit_t_s", "reformation_t_s",
                                            "destination_t_s") if _num(mission.get(k)) is not None},
        "notes": run.notes,
        "arrays": p.specs,
        "raw_bytes": p.off,
        "blob": base64.b64encode(blob).decode("ascii"),
    }
    return header


def page_html(header, template_dir):
    d = Path(template_dir)
    html = (d / "page.html").read_text(encoding="utf-8")
    css = (d / "replay.css").read_text(encoding="utf-8")
    js = (d / "replay.js").read_text(encoding="utf-8")
    data = json.dumps(header, separators=(",", ":"), ensure_ascii=True).replace("</", "<\\/")
    title = str(header.get("title", "swarm replay")).replace("&", "&amp;").replace("<", "&lt;")
    js = js.replace("</script", "<\\/script")
    for key, val in (("/*REPLAY_CSS*/", css), ("/*REPLAY_JS*/", js),
                     ("REPLAY_TITLE", title), ("/*REPLAY_DATA*/", data)):
        if key not in html:
            raise RuntimeError(f"page template lacks {key}")
        html = html.replace(key, val, 1)
    return html
