#!/usr/bin/python3
"""Cleans up after a one-node test cluster whose owner died without stopping it (killed by a
CTest timeout, SIGKILL, a crash): slurm_cluster.py starts this detached from the test.

    slurm_reaper.py OWNER_PID OWNER_START_TICKS CLUSTER_DIR

It polls until the owner is gone or CLUSTER_DIR is (a normal stop removes it). Then it kills,
by their pids, the cluster's daemons (pid files in CLUSTER_DIR, checked against their command
lines) and every process whose environment names CLUSTER_DIR/slurm.conf: job step daemons,
the jobs they ran, the tool that submitted them (the daemons die with their parent already;
the rest would linger), and removes CLUSTER_DIR.
"""

import os
import shutil
import signal
import sys
import time


def start_ticks(pid: int):
    """The process's start time (field 22 of /proc/PID/stat): tells a reused pid apart."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def cmdline(pid: int) -> bytes:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read()
    except OSError:
        return b""


def ours(cluster_dir: str) -> list[int]:
    out = []
    conf = f"SLURM_CONF={os.path.join(cluster_dir, 'slurm.conf')}".encode()
    for name in ("slurmd.pid", "slurmctld.pid", "munged.pid"):
        try:
            with open(os.path.join(cluster_dir, name)) as f:
                pid = int(f.read().strip())
        except (OSError, ValueError):
            continue
        if cluster_dir.encode() in cmdline(pid):
            out.append(pid)
    for p in filter(str.isdigit, os.listdir("/proc")):
        pid = int(p)
        if pid == os.getpid():
            continue
        try:
            with open(f"/proc/{pid}/environ", "rb") as f:
                if conf in f.read().split(b"\0"):
                    out.append(pid)
        except OSError:
            pass
    return out


def main() -> int:
    owner, ticks, cluster_dir = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    while os.path.isdir(cluster_dir) and start_ticks(owner) == ticks:
        time.sleep(0.5)
    if not os.path.isdir(cluster_dir):
        return 0  # stopped normally
    for _ in range(3):
        for pid in ours(cluster_dir):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        time.sleep(0.5)
    shutil.rmtree(cluster_dir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
