"""Per-run result records: written atomically as CAMPAIGN/runs/<run>/result.json by whichever
engine ran the run, read back for resuming and aggregation.

A record has a deterministic part (what the run produced: status, metrics, the digest of its
CAN log) and an `execution` part (wall and CPU time, host, engine) that differs between runs
of the same scenario and never enters results.csv, summary.json or the report."""

from __future__ import annotations

import csv
import io
import json
import os
import socket
import time
from typing import Any, Iterable, Optional

from . import simulator

RUNS_DIR = "runs"
# A finished run is not run again on resume. Interrupted, timed-out, output-error and
# incomplete runs are retried (they say nothing about the scenario).
FINISHED = {simulator.COMPLETED, simulator.REJECTED, simulator.CRASHED}

# Failure flags, most severe first; a failed run's class is its first flag.
FLAGS = (
    ("rejected", "the simulator rejected the scenario (a generator defect)"),
    ("crashed", "the simulator crashed or wrote no usable metrics"),
    ("collision", "an agent inside an obstacle (clearance 0)"),
    ("clearance", "closer to an obstacle than safety.clearance_m"),
    ("separation", "two agents closer than safety.separation_m"),
    ("not_through", "some agent never got past the obstacles"),
    ("no_destination", "the leader did not reach the destination"),
    ("not_regained", "the formation was not regained by the end"),
)
FLAG_TEXT = dict(FLAGS)


def result_path(campaign_dir: str, rid: str) -> str:
    return os.path.join(campaign_dir, RUNS_DIR, rid, "result.json")


def run_dir(campaign_dir: str, rid: str) -> str:
    return os.path.join(campaign_dir, RUNS_DIR, rid)


def flags(rec: dict[str, Any]) -> list[str]:
    """What went wrong in one run (empty: a success)."""
    st = rec.get("status")
    if st == simulator.REJECTED:
        return ["rejected"]
    if st != simulator.COMPLETED:
        return ["crashed"]
    m = rec.get("metrics") or {}
    out = []
    clr = m.get("min_clearance_m")
    if clr is not None and clr <= 0.0:
        out.append("collision")
    elif m.get("clearance_violation_ticks"):
        out.append("clearance")
    if m.get("separation_violation_ticks"):
        out.append("separation")
    if not m.get("passed"):
        out.append("not_through")
    if not m.get("destination"):
        out.append("no_destination")
    if not m.get("regained"):
        out.append("not_regained")
    return out


def success(rec: dict[str, Any]) -> bool:
    return rec.get("status") == simulator.COMPLETED and not flags(rec)


def write(campaign_dir: str, rid: str, rec: dict[str, Any]) -> None:
    path = result_path(campaign_dir, rid)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = f"{path}.tmp.{socket.gethostname()}.{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(rec, f, indent=1, sort_keys=True)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read(campaign_dir: str, rid: str) -> Optional[dict[str, Any]]:
    try:
        with open(result_path(campaign_dir, rid), encoding="utf-8") as f:
            rec = json.load(f)
        return rec if isinstance(rec, dict) else None
    except (OSError, json.JSONDecodeError):
        return None


def is_done(rec: Optional[dict[str, Any]], run: dict[str, Any], sim_digest: str,
            keep_stale: bool = False) -> bool:
    """Whether RUN needs no (re)run: finished, of the same scenario file, and (unless
    KEEP_STALE) by the same simulator binary."""
    if rec is None or rec.get("status") not in FINISHED:
        return False
    if rec.get("scenario_digest") != run["digest"]:
        return False
    return keep_stale or rec.get("sim_digest") == sim_digest


def make_record(run: dict[str, Any], outcome: dict[str, Any], sim_digest: str,
                engine: str) -> dict[str, Any]:
    return {
        "run": run["id"], "scene": run["scene"], "replicate": run["replicate"],
        "algorithm": run["algorithm"], "scenario_digest": run["digest"],
        "sim_digest": sim_digest, "status": outcome["status"],
        "exit_code": outcome["exit_code"], "message": outcome["message"],
        "metrics": outcome["metrics"], "frames_digest": outcome["frames_digest"],
        "execution": {"wall_s": outcome["wall_s"], "cpu_s": outcome["cpu_s"],
                      "host": socket.gethostname(), "engine": engine,
                      "finished_unix": round(time.time(), 3)},
    }


def load_all(campaign_dir: str, runs: Iterable[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    out = {}
    for r in runs:
        rec = read(campaign_dir, r["id"])
        if rec is not None:
            out[r["id"]] = rec
    return out


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(round(v, 9))
    return str(v)


def csv_text(plan: dict[str, Any], recs: dict[str, dict[str, Any]]) -> str:
    """results.csv: one row per planned run in plan order, the deterministic part only."""
    params = sorted({k for r in plan["runs"] for k in r["params"]})
    head = (["run", "scene", "replicate", "algorithm", "status", "exit_code", "success",
             "failure", "flags"] + list(simulator.FIELDS) + ["frames_sha256", "message"] + params)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    for r in plan["runs"]:
        rec = recs.get(r["id"])
        if rec is None:
            row = [r["id"], r["scene"], r["replicate"], r["algorithm"], "missing", "", "", "", ""]
            row += [""] * (len(simulator.FIELDS) + 2)
        else:
            f = flags(rec)
            m = rec.get("metrics") or {}
            row = [r["id"], r["scene"], r["replicate"], r["algorithm"], rec["status"],
                   _cell(rec.get("exit_code")), _cell(not f), f[0] if f else "", " ".join(f)]
            row += [_cell(m.get(k)) for k in simulator.FIELDS]
            row += [rec.get("frames_digest") or "", rec.get("message") or ""]
        row += [_cell(r["params"].get(p)) for p in params]
        w.writerow(row)
    return buf.getvalue()
