#!/usr/bin/python3
"""The Slurm engine on a private one-node cluster (slurm_cluster.py): the campaign of
tests/campaign/data/small.toml run as a job array gives the same bytes as the local engine
(the reference left by campaign_engine_test.py), and a rerun through Slurm resumes.

    campaign_slurm_test.py --root REPO --sim swarm_sim --reference DIR --work DIR

Exit 77 (CTest: skipped) when not root: the cluster's daemons run as root.
"""

import argparse
import glob
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import slurm_cluster  # noqa: E402
from campaign_engine_test import check, failures, same  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--sim", required=True)
    ap.add_argument("--reference", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    if os.geteuid() != 0:
        print("skipped: the one-node Slurm cluster needs root")
        return 77
    root = os.path.abspath(a.root)
    camp = os.path.join(root, "tests", "campaign", "data", "small.toml")
    work = os.path.abspath(a.work)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    out = os.path.join(work, "slurm")
    ref = os.path.abspath(a.reference)
    check(os.path.exists(os.path.join(ref, "results.csv")), f"local reference in {ref}")
    tool = ["/usr/bin/python3", os.path.join(root, "tools", "swarm_campaign.py")]
    sim = ["--sim", os.path.abspath(a.sim)]

    cluster = slurm_cluster.OneNodeCluster()
    try:
        with cluster:
            check(sorted(cluster.running()) == ["munged", "slurmctld", "slurmd"],
                  f"cluster up in {cluster.dir}")
            p = subprocess.run(tool + ["run", camp, "-o", out, "--engine", "slurm",
                                       "--runs-per-task", "3", "--poll", "0.5"] + sim,
                               env=cluster.env, capture_output=True, text=True, timeout=600)
            check(p.returncode == 0, f"slurm engine exits 0 (got {p.returncode}: "
                                     f"{p.stdout[-400:]} {p.stderr[-800:]})")
            check("submitted Slurm job" in p.stdout, "submitted as a job array")
            with open(os.path.join(out, "plan.json")) as f:
                n_runs = len(json.load(f)["runs"])
            logs = glob.glob(os.path.join(out, "slurm", "submit0", "*.out"))
            check(len(logs) == (n_runs + 2) // 3, f"{len(logs)} array task logs "
                                                  f"({(n_runs + 2) // 3} tasks of 3 runs)")
            engines = set()
            for rp in glob.glob(os.path.join(out, "runs", "*", "result.json")):
                with open(rp) as f:
                    engines.add(json.load(f)["execution"]["engine"])
            check(engines == {"slurm"}, f"every run ran in an array task ({engines})")
            same(ref, out, "Slurm against local")

            lost = sorted(glob.glob(os.path.join(out, "runs", "*", "result.json")))[2:4]
            for rp in lost:
                os.remove(rp)
            p = subprocess.run(tool + ["run", camp, "-o", out, "--engine", "slurm", "--no-figures",
                                       "--runs-per-task", "3", "--poll", "0.5"] + sim,
                               env=cluster.env, capture_output=True, text=True, timeout=600)
            check(p.returncode == 0 and f"{n_runs - 2} finished before, 2 to run" in p.stdout,
                  f"resume through Slurm runs the 2 lost runs ({p.stdout.splitlines()[:1]})")
            check(len(glob.glob(os.path.join(out, "slurm", "submit1", "*.out"))) == 1,
                  "as one array task")
            same(ref, out, "Slurm after resuming", figures=False)
    except slurm_cluster.ClusterError as e:
        check(False, f"cluster: {e}")
    check(cluster.running() == [] and cluster._steps() == [],
          "daemons and job steps stopped")
    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
