#!/usr/bin/python3
"""Measures the Slurm engine's overhead per array task on a private one-node cluster (not a
test: a number for docs/CAMPAIGN.md and reports). Runs tests/campaign/data/small.toml with
the local engine (-j 2), then through Slurm with 1 and with 6 runs per array task, and prints
each session's wall time (`swarm_campaign.py throughput`). Needs root (the cluster's daemons).

    /usr/bin/python3 tests/campaign/slurm_overhead.py [--work DIR]
"""

import argparse
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import slurm_cluster  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default="out/slurm_overhead")
    a = ap.parse_args()
    camp = os.path.join(ROOT, "tests", "campaign", "data", "small.toml")
    tool = ["/usr/bin/python3", os.path.join(ROOT, "tools", "swarm_campaign.py")]
    runs = [("local", []), ("slurm1", ["--engine", "slurm", "--runs-per-task", "1"]),
            ("slurm6", ["--engine", "slurm", "--runs-per-task", "6"])]
    for name, _ in runs:
        shutil.rmtree(os.path.join(a.work, name), ignore_errors=True)
    subprocess.run(tool + ["run", camp, "--no-report", "-q", "-j", "2", "-o",
                           os.path.join(a.work, "local")], check=True)
    with slurm_cluster.OneNodeCluster() as c:
        for name, extra in runs[1:]:
            subprocess.run(tool + ["run", camp, "--no-report", "-q", "--poll", "0.2", "-o",
                                   os.path.join(a.work, name)] + extra, env=c.env, check=True)
    for name, _ in runs:
        out = subprocess.run(tool + ["throughput", os.path.join(a.work, name)],
                             capture_output=True, text=True, check=True).stdout
        print(name + ": " + next(line for line in out.splitlines() if "session" in line))
    return 0


if __name__ == "__main__":
    sys.exit(main())
