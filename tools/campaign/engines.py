"""Engines: who runs the planned runs. Each run is one swarm_sim process with the same
arguments whatever runs it, started in the campaign directory with relative paths, so its
outputs (and every error message) are the same bytes under any engine and worker count.

- local: a pool of worker threads, each driving one swarm_sim at a time (default: all cores).
- slurm: `sbatch --array`; each array task runs a slice of the pending runs through
  `swarm_campaign.py worker` into the shared campaign directory; the submitting command waits
  (polling squeue) and shows the same progress bar.
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, wait
from typing import Any, Optional

from . import results, simulator
from .spec import CampaignError, display_path


def execute(campaign_dir: str, run: dict[str, Any], sim: str, sim_digest: str, engine: str,
            timeout_s: float, keep_outputs: bool,
            proc: Optional[simulator.Process] = None) -> dict[str, Any]:
    """Runs one planned run and writes its record (unless it was interrupted or timed out:
    then nothing is written and a resume runs it again). Returns the record."""
    rid = run["id"]
    outcome = simulator.run(os.path.abspath(sim), campaign_dir, run["scenario"],
                            os.path.join(results.RUNS_DIR, rid), run["duration_s"], timeout_s,
                            keep_outputs, proc)
    rec = results.make_record(run, outcome, sim_digest, engine)
    if outcome["status"] not in (simulator.INTERRUPTED, simulator.TIMEOUT):
        results.write(campaign_dir, rid, rec)
    return rec


# --- progress -----------------------------------------------------------------------------------
class Progress:
    """`campaign: [#####-----] 120/600 runs, 3 failed, 0 errors, 2 running, 41 runs/min,
    ETA 11m40s` on stderr: redrawn in place on a terminal, a line every 10 s otherwise."""

    def __init__(self, total: int, already: int, quiet: bool = False, stream=sys.stderr):
        self.total, self.done, self.failed, self.errors, self.running = total, already, 0, 0, 0
        self.start_done = already
        self.t0 = time.monotonic()
        self.last = 0.0
        self.stream = stream
        self.quiet = quiet
        self.tty = stream.isatty()
        self.lock = threading.Lock()

    def update(self, done: Optional[int] = None, failed: Optional[int] = None,
               errors: Optional[int] = None, running: Optional[int] = None,
               force: bool = False) -> None:
        with self.lock:
            if done is not None:
                self.done = done
            if failed is not None:
                self.failed = failed
            if errors is not None:
                self.errors = errors
            if running is not None:
                self.running = running
            now = time.monotonic()
            if self.quiet or (not force and now - self.last < (0.5 if self.tty else 10.0)):
                return
            self.last = now
            self.stream.write(("\r" if self.tty else "") + self.line() + ("" if self.tty else "\n"))
            self.stream.flush()

    def rate(self) -> float:
        dt = time.monotonic() - self.t0
        n = self.done - self.start_done
        return n / dt if dt > 0 and n > 0 else 0.0

    def line(self) -> str:
        width = 24
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        r = self.rate()
        left = self.total - self.done
        eta = _duration(left / r) if r > 0 else "?"
        return (f"campaign: [{bar}] {self.done}/{self.total} runs, {self.failed} failed, "
                f"{self.errors} errors, {self.running} running, {r * 60:.1f} runs/min, "
                f"ETA {eta}   ")

    def finish(self) -> None:
        self.update(force=True)
        if self.tty and not self.quiet:
            self.stream.write("\n")


def _duration(s: float) -> str:
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


def _counts(recs: dict[str, dict]) -> tuple[int, int]:
    failed = sum(1 for r in recs.values() if r.get("status") == simulator.COMPLETED
                 and not results.success(r))
    errors = sum(1 for r in recs.values() if r.get("status") != simulator.COMPLETED)
    return failed, errors


# --- local --------------------------------------------------------------------------------------
def run_local(campaign_dir: str, todo: list[dict], done_recs: dict[str, dict], total: int,
              sim: str, sim_digest: str, jobs: int, timeout_s: float, keep_outputs: bool,
              quiet: bool = False) -> bool:
    """Runs TODO on JOBS workers. Returns False when interrupted (SIGINT/SIGTERM): running
    simulators are killed, their runs left for the next resume."""
    recs = dict(done_recs)
    failed, errors = _counts(recs)
    progress = Progress(total, total - len(todo), quiet)
    progress.update(failed=failed, errors=errors, force=True)
    stop = threading.Event()
    procs: dict[str, simulator.Process] = {}
    lock = threading.Lock()
    running = [0]

    def one(run):
        if stop.is_set():
            return
        p = simulator.Process()
        with lock:
            procs[run["id"]] = p
            running[0] += 1
        progress.update(running=running[0])
        try:
            rec = execute(campaign_dir, run, sim, sim_digest, "local", timeout_s, keep_outputs, p)
        finally:
            with lock:
                procs.pop(run["id"], None)
                running[0] -= 1
        if rec["status"] in (simulator.INTERRUPTED,):
            return
        with lock:
            recs[run["id"]] = rec
            f, e = _counts(recs)
            if rec["status"] == simulator.TIMEOUT:
                e += 1
            n_done = progress.done + 1
        progress.update(done=n_done, failed=f, errors=e, running=running[0])

    def on_signal(signum, frame):
        stop.set()
        with lock:
            for p in procs.values():
                p.kill("interrupted")

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            futures = [pool.submit(one, r) for r in todo]
            try:
                pending = set(futures)
                while pending:  # a progress line also while long runs are running
                    _, pending = wait(pending, timeout=1.0)
                    progress.update(running=running[0])
                for fu in futures:
                    fu.result()
            except BaseException:
                on_signal(None, None)  # an engine error: stop the others, keep what finished
                raise
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    progress.finish()
    return not stop.is_set()


# --- slurm --------------------------------------------------------------------------------------
SLURM_DIR = "slurm"


def _tool() -> str:
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        "swarm_campaign.py")


def write_job(campaign_dir: str, todo: list[dict], runs_per_task: int, sim: str,
              timeout_s: float, keep_outputs: bool) -> tuple[str, str, int]:
    """The task list and job script of one submission; returns (script, tasks file, tasks)."""
    base = os.path.join(campaign_dir, SLURM_DIR)
    os.makedirs(base, exist_ok=True)
    n = 0
    while os.path.exists(os.path.join(base, f"submit{n}")):
        n += 1
    sub = os.path.join(base, f"submit{n}")
    os.makedirs(sub)
    k = max(1, runs_per_task)
    tasks = [[r["id"] for r in todo[i:i + k]] for i in range(0, len(todo), k)]
    tasks_file = os.path.join(sub, "tasks.json")
    with open(tasks_file, "w", encoding="utf-8") as f:
        json.dump({"tasks": tasks}, f, indent=1)
    cmd = [sys.executable, _tool(), "worker", os.path.abspath(campaign_dir),
           "--tasks", os.path.abspath(tasks_file), "--task", "${SLURM_ARRAY_TASK_ID}",
           "--sim", os.path.abspath(sim), "--run-timeout", f"{timeout_s:g}"]
    if keep_outputs:
        cmd.append("--keep-outputs")
    line = " ".join(c if c.startswith("${") else shlex.quote(c) for c in cmd)
    script = os.path.join(sub, "job.sh")
    with open(script, "w", encoding="utf-8") as f:
        f.write("#!/bin/sh\n"
                "# One array task of a campaign: runs its slice of tasks.json into the shared\n"
                "# campaign directory (written by tools/swarm_campaign.py run --engine slurm).\n"
                f"exec {line}\n")
    os.chmod(script, 0o755)
    return script, tasks_file, len(tasks)


def submit(script: str, tasks: int, max_parallel: int, sbatch_args: list[str],
           job_name: str) -> str:
    out_pattern = os.path.join(os.path.dirname(script), "%A_%a.out")
    array = f"0-{tasks - 1}" + (f"%{max_parallel}" if max_parallel > 0 else "")
    cmd = ["sbatch", "--parsable", f"--array={array}", f"--job-name={job_name}",
           "--cpus-per-task=1", f"--output={out_pattern}", *sbatch_args, script]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except FileNotFoundError:
        raise CampaignError("sbatch not found: the slurm engine needs a Slurm client "
                            "(Debian: slurm-client; a one-node cluster: docs/CAMPAIGN.md)") from None
    if p.returncode != 0:
        raise CampaignError(f"sbatch failed ({p.returncode}): {p.stderr.strip()}\n  command: "
                            + " ".join(shlex.quote(c) for c in cmd))
    job = p.stdout.strip().split(";")[0]
    if not job.isdigit():
        raise CampaignError(f"sbatch printed no job id: {p.stdout!r}")
    return job


def job_active(job: str) -> bool:
    p = subprocess.run(["squeue", "-h", "-j", job, "-o", "%i"], capture_output=True, text=True,
                       timeout=120)
    if p.returncode != 0:
        # squeue -j on a job that left the controller's memory fails: it is over.
        return False
    return p.stdout.strip() != ""


def wait_slurm(campaign_dir: str, job: str, todo: list[dict], done_recs: dict[str, dict],
               total: int, poll_s: float, quiet: bool) -> bool:
    """Polls until job JOB has left the queue, showing progress from the result files.
    Returns False on SIGINT/SIGTERM (the job is cancelled)."""
    recs = dict(done_recs)
    progress = Progress(total, total - len(todo), quiet)
    pending = {r["id"]: r for r in todo}
    stopped = threading.Event()

    def on_signal(signum, frame):
        stopped.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while True:
            active = job_active(job)
            for rid in list(pending):
                rec = results.read(campaign_dir, rid)
                if rec is not None and rec.get("scenario_digest") == pending[rid]["digest"] and \
                        rec.get("execution", {}).get("engine") == "slurm":
                    recs[rid] = rec
                    del pending[rid]
            f, e = _counts(recs)
            progress.update(done=total - len(pending), failed=f, errors=e, force=not active)
            if not active or stopped.is_set():
                break
            time.sleep(poll_s)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if stopped.is_set():
        subprocess.run(["scancel", job], capture_output=True, timeout=120)
    progress.finish()
    return not stopped.is_set()


def worker(campaign_dir: str, plan: dict, tasks_file: str, task: int, sim: str,
           sim_digest: str, timeout_s: float, keep_outputs: bool) -> int:
    """One Slurm array task: its runs, in order, skipping finished ones."""
    with open(tasks_file, encoding="utf-8") as f:
        tasks = json.load(f)["tasks"]
    if not 0 <= task < len(tasks):
        raise CampaignError(f"task {task}: {display_path(tasks_file)} has tasks 0..{len(tasks) - 1}")
    by_id = {r["id"]: r for r in plan["runs"]}
    bad = 0
    for rid in tasks[task]:
        run = by_id[rid]
        if results.is_done(results.read(campaign_dir, rid), run, sim_digest):
            continue
        rec = execute(campaign_dir, run, sim, sim_digest, "slurm", timeout_s, keep_outputs)
        print(f"{rid}: {rec['status']}" + (f" ({rec['message']})" if rec["message"] else ""),
              flush=True)
        bad += rec["status"] not in results.FINISHED
    return 1 if bad else 0
