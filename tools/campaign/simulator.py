"""Everything the campaign tool knows about swarm_sim: its command line, its exit statuses and
the metrics.json keys it reads. Nothing else in tools/campaign touches the simulator, so a
change of swarm_sim's CLI or outputs is adapted here.

Read defensively: an exit status this module does not know, with a complete metrics.json, is
a completed run whose status is recorded (swarm_sim is gaining a distinct status for a broken
safety bound); a missing key reads as None.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import signal
import subprocess
import threading
import time
from typing import Any, Optional

# sim_host/app/swarm_sim.cpp
EXIT_OK = 0
EXIT_USAGE = 2          # bad flags or a scenario that cannot be used: file:line: key: message
EXIT_OUTPUT = 3         # an output file could not be written
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130
# Exit statuses that end a run that did complete, with metrics written (a safety bound
# broken, once swarm_sim reports it by status). Unknown statuses with complete metrics are
# treated the same way, so this set only documents what is known.
COMPLETED_EXITS = {EXIT_OK, 7}  # 7: a safety bound broken (h/cli, issue 9 section 6)

DEFAULT_SIM = "build/default/sim_host/swarm_sim"

# Run statuses (results.py decides which are finished).
COMPLETED = "completed"     # ran to the end; metrics read
REJECTED = "rejected"       # exit 2: the simulator refused the scenario (a generator defect)
CRASHED = "crashed"         # internal error, a fatal signal, or no usable metrics
OUTPUT_ERROR = "output_error"
INTERRUPTED = "interrupted"
TIMEOUT = "timeout"
INCOMPLETE = "incomplete"   # metrics written, but the run stopped before its end


def command(sim: str, scenario: str, out_dir: str, full: bool = False) -> list[str]:
    """The swarm_sim command of one run. FULL: every output (trace.csv too), for reproduction."""
    cmd = [sim, "--scenario", scenario, "--out", out_dir]
    if not full:
        cmd += ["--no-trace", "--quiet"]
    return cmd


def check_command(sim: str, scenario: str, out_dir: str) -> list[str]:
    """Loads and validates SCENARIO, simulating next to nothing: swarm_sim wants at least half
    a step (run.step_ms is at most 255 ms), so 0.255 s, 13 ticks at 20 ms."""
    return [sim, "--scenario", scenario, "--out", out_dir, "--duration", "0.255", "--no-trace",
            "--quiet"]


def check(sim: str, cwd: str, scenario: str, scratch_rel: str) -> Optional[str]:
    """None when swarm_sim accepts SCENARIO (relative to CWD), else its message
    (file:line: key: ...)."""
    p = subprocess.run(check_command(sim, scenario, scratch_rel), cwd=cwd, capture_output=True,
                       text=True, timeout=120)
    shutil.rmtree(os.path.join(cwd, scratch_rel), ignore_errors=True)
    if p.returncode in (0, 7):  # 7: ran, and broke a bound: the file was accepted
        return None
    return _first_line(p.stderr) or f"exit status {p.returncode}"


def _sha256_file(path: str) -> Optional[str]:
    try:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
        return h.hexdigest()
    except OSError:
        return None


class Process:
    """One running swarm_sim, killable from another thread (interrupt, timeout)."""

    def __init__(self):
        self.popen: Optional[subprocess.Popen] = None
        self.killed_for: Optional[str] = None
        self._lock = threading.Lock()

    def kill(self, why: str) -> None:
        with self._lock:
            self.killed_for = self.killed_for or why
            if self.popen is not None and self.popen.returncode is None:
                try:
                    self.popen.send_signal(signal.SIGKILL)
                except ProcessLookupError:
                    pass


def run(sim: str, cwd: str, scenario: str, out_rel: str, duration_s: float, timeout_s: float,
        keep_outputs: bool = False, proc: Optional[Process] = None) -> dict[str, Any]:
    """Runs SCENARIO into OUT_REL (emptied first), both relative to CWD, where swarm_sim is
    started: its messages and metrics then name the same paths wherever the campaign directory
    is. Returns status, exit_code, message, metrics (the extract() of metrics.json, or None),
    frames_digest (SHA-256 of the candump log, then deleted unless KEEP_OUTPUTS), wall_s and
    cpu_s (user + system of swarm_sim)."""
    out_dir = os.path.join(cwd, out_rel)
    shutil.rmtree(out_dir, ignore_errors=True)
    os.makedirs(out_dir)
    proc = proc or Process()
    stderr_path = os.path.join(out_dir, "stderr.txt")
    t0 = time.monotonic()
    with open(stderr_path, "wb") as err:
        with proc._lock:
            if proc.killed_for:
                return {"status": INTERRUPTED, "exit_code": None, "message": proc.killed_for,
                        "metrics": None, "frames_digest": None, "wall_s": 0.0, "cpu_s": 0.0}
            try:
                proc.popen = subprocess.Popen(command(sim, scenario, out_rel), cwd=cwd,
                                              stdout=subprocess.DEVNULL, stderr=err,
                                              stdin=subprocess.DEVNULL)
            except OSError as e:  # the binary gone or being relinked: this run, not the tool
                return {"status": CRASHED, "exit_code": None,
                        "message": f"cannot start {sim}: {e.strerror or e}", "metrics": None,
                        "frames_digest": None, "wall_s": 0.0, "cpu_s": 0.0}
        timer = threading.Timer(timeout_s, proc.kill, args=(f"timeout after {timeout_s:g} s",)) \
            if timeout_s > 0 else None
        if timer:
            timer.daemon = True
            timer.start()
        try:
            _, wstatus, usage = os.wait4(proc.popen.pid, 0)
        finally:
            if timer:
                timer.cancel()
        proc.popen.returncode = os.waitstatus_to_exitcode(wstatus)
    wall = time.monotonic() - t0
    code = proc.popen.returncode
    with open(stderr_path, encoding="utf-8", errors="replace") as f:
        stderr = f.read()
    out: dict[str, Any] = {"exit_code": code, "wall_s": round(wall, 3),
                           "cpu_s": round(usage.ru_utime + usage.ru_stime, 3),
                           "metrics": None, "frames_digest": None, "message": ""}
    metrics_path = os.path.join(out_dir, "metrics.json")
    raw = None
    try:
        with open(metrics_path, encoding="utf-8") as f:
            raw = json.load(f)
    except (OSError, json.JSONDecodeError):
        raw = None
    first_error = _first_line(stderr)
    if proc.killed_for:
        out["status"] = TIMEOUT if proc.killed_for.startswith("timeout") else INTERRUPTED
        out["message"] = proc.killed_for
    elif code == EXIT_USAGE:
        out["status"], out["message"] = REJECTED, first_error
    elif code == EXIT_OUTPUT:
        out["status"], out["message"] = OUTPUT_ERROR, first_error
    elif code == EXIT_INTERRUPTED or code in (-signal.SIGINT, -signal.SIGTERM, -signal.SIGKILL,
                                              -signal.SIGHUP):
        out["status"], out["message"] = INTERRUPTED, first_error or f"exit status {code}"
    elif raw is None or not isinstance(raw, dict):
        out["status"] = CRASHED
        out["message"] = first_error or (f"killed by signal {-code}" if code < 0
                                         else f"exit status {code} and no metrics.json")
    elif not _complete(raw, duration_s):
        out["status"] = INCOMPLETE if code != EXIT_INTERNAL else CRASHED
        out["message"] = first_error or (f"exit status {code}: simulated "
                                         f"{raw.get('simulated_s')} of {duration_s:g} s")
    else:
        out["status"] = COMPLETED
        out["message"] = "" if code in COMPLETED_EXITS else (first_error or f"exit status {code}")
    if raw is not None and out["status"] == COMPLETED:
        out["metrics"] = extract(raw)
    out["frames_digest"] = _sha256_file(os.path.join(out_dir, "frames.log")) \
        if out["status"] == COMPLETED else None
    if not keep_outputs:
        for name in ("frames.log", "trace.csv"):
            try:
                os.remove(os.path.join(out_dir, name))
            except OSError:
                pass
    return out


def _first_line(text: str) -> str:
    for line in text.splitlines():
        line = line.strip()
        if line:
            return line.replace("swarm_sim: ", "", 1)[:500]
    return ""


def _complete(m: dict, duration_s: float) -> bool:
    sim_s = m.get("simulated_s")
    step_ms = m.get("step_ms") or 20
    if not isinstance(sim_s, (int, float)):
        return False
    if m.get("interrupted") is True or m.get("complete") is False:
        return False
    run = m.get("run")  # h/cli's run identity: end is "complete", "interrupted", "stopped", ...
    if isinstance(run, dict) and "end" in run and run["end"] != "complete":
        return False
    return sim_s >= duration_s - step_ms / 1000.0 * 0.5 - 1e-9


def _get(m: Any, *path, default=None) -> Any:
    for p in path:
        if isinstance(m, dict) and p in m:
            m = m[p]
        elif isinstance(m, list) and isinstance(p, int) and -len(m) <= p < len(m):
            m = m[p]
        else:
            return default
    return m


def _num(v: Any) -> Optional[float]:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return v


# The values a run contributes to the campaign, by name: (description, unit). results.py
# writes them in this order; report.py reads them by name.
FIELDS: dict[str, tuple[str, str]] = {
    "regained": ("formation regained (every agent within the slot tolerance from some time "
                 "after the gap to the end)", ""),
    "destination": ("the leader reached its destination", ""),
    "passed": ("every agent got past the obstacles", ""),
    "bounds_ok": ("no tick below safety.separation_m or safety.clearance_m", ""),
    "reformation_t_s": ("time the formation was regained", "s"),
    "reformation_after_exit_s": ("reformation time after the last agent left the obstacles", "s"),
    "time_through_gap_s": ("first agent in to last agent out of the obstacles' zone", "s"),
    "destination_t_s": ("time the leader reached the destination", "s"),
    "extra_path_mean_m": ("followers' path beyond the leader's, mean over followers", "m"),
    "extra_path_max_m": ("followers' path beyond the leader's, largest", "m"),
    "min_separation_m": ("smallest distance between two agents", "m"),
    "min_clearance_m": ("smallest distance between an agent and an obstacle", "m"),
    "separation_violation_ticks": ("agent-pair ticks below safety.separation_m", ""),
    "clearance_violation_ticks": ("agent ticks below safety.clearance_m", ""),
    "min_separation_t_s": ("when the smallest separation happened", "s"),
    "min_separation_pair": ("the two agents (ids, as a-b)", ""),
    "min_separation_phase": ("where: before the obstacles, among them (first agent in to last "
                             "out), after them, after the leader's arrival", ""),
    "min_clearance_t_s": ("when the smallest clearance happened", "s"),
    "min_clearance_agent": ("the agent", ""),
    "min_clearance_phase": ("where, as for the separation", ""),
    "final_slot_error_max_m": ("largest slot error at the end", "m"),
    "leader_lost_steps": ("controller steps without the leader, summed over agents", ""),
    "rx_rejected": ("frames rejected by receivers (CRC, counter, ...), summed", ""),
    "tx_refused": ("frames the controllers could not send, summed", ""),
    "overruns": ("controller step overruns, summed", ""),
    "bus_dropped": ("frames dropped by the bus model (queue overflow)", ""),
    "bus_load": ("mean bus load", ""),
    "frames": ("frames on the bus", ""),
}


def extract(m: dict) -> dict[str, Any]:
    """The FIELDS of one metrics.json (sim_host/src/run_recorder.cpp, mission_metrics.cpp)."""
    mission = _get(m, "mission", default={})
    safety = _get(m, "safety", default={})
    diag = _get(m, "agent_diagnostics", default=[]) or []
    agents = _get(mission, "agents", default=[]) or []
    extra = [_num(_get(a, "extra_path_m")) for a in agents[1:]]
    extra = [e for e in extra if e is not None]
    sep_ticks = _get(safety, "separation_violation_ticks")
    clr_ticks = _get(safety, "clearance_violation_ticks")
    min_sep = _num(_get(safety, "min_separation_m"))
    min_clr = _num(_get(safety, "min_clearance_m"))
    if sep_ticks is None and min_sep is not None:  # derive when the counter is missing
        sep_ticks = int(min_sep < (_num(_get(safety, "separation_bound_m")) or 0.0))
    if clr_ticks is None and min_clr is not None:
        clr_ticks = int(min_clr < (_num(_get(safety, "clearance_bound_m")) or 0.0))

    def total(key):
        vals = [_get(a, key) for a in diag]
        if key == "rx_rejected":
            vals = [sum(v.values()) if isinstance(v, dict) else v for v in vals]
        vals = [v for v in vals if isinstance(v, (int, float)) and not isinstance(v, bool)]
        return sum(vals) if vals else None

    bus = _get(m, "bus", default={})
    entry = _num(_get(mission, "gap_entry_t_s"))
    exit_ = _num(_get(mission, "gap_exit_t_s"))
    arrival = _num(_get(mission, "destination_t_s"))

    def phase(t):
        if t is None:
            return None
        if arrival is not None and t > arrival:
            return "arrived"
        if entry is None or t < entry:
            return "before"
        if exit_ is None or t <= exit_:
            return "obstacles"
        return "after"

    pair = _get(safety, "min_separation_pair")
    sep_t = _num(_get(safety, "min_separation_t_s"))
    clr_t = _num(_get(safety, "min_clearance_t_s"))
    dropped = [_get(bus, "tx_dropped"), _get(bus, "rx_dropped")]
    return {
        "regained": _get(mission, "formation_regained") is True,
        "destination": _num(_get(mission, "destination_t_s")) is not None,
        # min_clearance_m is written only when there are obstacles to get past.
        "passed": _get(mission, "gap_exit_t_s") is not None or min_clr is None,
        "bounds_ok": (sep_ticks or 0) == 0 and (clr_ticks or 0) == 0,
        "reformation_t_s": _num(_get(mission, "reformation_t_s")),
        "reformation_after_exit_s": _num(_get(mission, "reformation_after_exit_s")),
        "time_through_gap_s": _num(_get(mission, "time_through_gap_s")),
        "destination_t_s": _num(_get(mission, "destination_t_s")),
        "extra_path_mean_m": round(sum(extra) / len(extra), 6) if extra else None,
        "extra_path_max_m": max(extra) if extra else None,
        "min_separation_m": min_sep,
        "min_clearance_m": min_clr,
        "separation_violation_ticks": sep_ticks,
        "clearance_violation_ticks": clr_ticks,
        "min_separation_t_s": sep_t,
        "min_separation_pair": "-".join(str(x) for x in pair) if isinstance(pair, list) else None,
        "min_separation_phase": phase(sep_t),
        "min_clearance_t_s": clr_t,
        "min_clearance_agent": _get(safety, "min_clearance_agent"),
        "min_clearance_phase": phase(clr_t) if min_clr is not None else None,
        "final_slot_error_max_m": _num(_get(m, "formation", "final_slot_error_max_m")),
        "leader_lost_steps": total("leader_lost_steps"),
        "rx_rejected": total("rx_rejected"),
        "tx_refused": total("tx_refused"),
        "overruns": total("overruns"),
        "bus_dropped": sum(d for d in dropped if isinstance(d, int)) if any(
            isinstance(d, int) for d in dropped) else None,
        "bus_load": _num(_get(bus, "load")),
        "frames": _get(bus, "frames"),
    }
