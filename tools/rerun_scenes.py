#!/usr/bin/python3
"""Reruns a list of a campaign's scenes with one swarm_sim and tallies success with the
campaign's own flags (tools/campaign/results.py), against the campaign's results.csv.

    nice -n 5 tools/rerun_scenes.py tools/campaigns/paper_family_faults.toml \\
        --sim build/default/sim_host/swarm_sim -o /tmp/eval_after -j 2 \\
        --against docs/campaign/paper_family_faults/results.csv 55 178 594 630

Scenes are numbers (the DFRPSR run of each, --algorithm to change) or run ids; @FILE reads
them from a file, one a line. Prints one line per run (flags, min separation and clearance)
and the tally: successes, and against results.csv the scenes gained and lost.

Exit status: 0 every run completed (a failed mission is a result, not an error), 1 some run did
not complete (crashed, timed out, rejected: its status is printed), 2 usage, campaign or list
error, or no such swarm_sim.
"""

import argparse
import concurrent.futures
import csv
import os
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from campaign import plan as planner, results, simulator, spec  # noqa: E402


def run_ids(args) -> list[str]:
    items = []
    for a in args.scenes:
        if a.startswith("@"):
            with open(a[1:], encoding="utf-8") as f:
                items += [w for line in f for w in line.split() if not w.startswith("#")]
        else:
            items.append(a)
    return [f"s{int(s):05d}-r0-{args.algorithm}" if s.isdigit() else s for s in items]


def fly(camp, rid: str, sim: str, out: str) -> tuple[str, dict]:
    scene, _, _ = planner.parse_run_id(camp, rid)
    text = planner.build_scene(camp, scene).texts[rid]
    d = os.path.join(out, rid)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "scenario.toml"), "w", encoding="utf-8") as f:
        f.write(text)
    duration = tomllib.loads(text)["run"]["duration_s"]
    rec = simulator.run(os.path.abspath(sim), d, "scenario.toml", "out", duration, 0.0)
    return rid, rec


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("campaign")
    p.add_argument("scenes", nargs="+")
    p.add_argument("--sim", default="build/default/sim_host/swarm_sim")
    p.add_argument("-o", "--out", required=True)
    p.add_argument("-j", "--jobs", type=int, default=1)
    p.add_argument("--algorithm", default="dfrpsr")
    p.add_argument("--against", help="a results.csv of the same campaign")
    args = p.parse_args()
    if not (os.path.isfile(args.sim) and os.access(args.sim, os.X_OK)):
        print(f"rerun_scenes.py: --sim {args.sim}: not an executable file", file=sys.stderr)
        return 2
    try:
        camp = spec.load(args.campaign)
        ids = run_ids(args)
        for rid in ids:
            planner.parse_run_id(camp, rid)
    except (OSError, ValueError, spec.CampaignError) as e:
        print(f"rerun_scenes.py: {e}", file=sys.stderr)
        return 2
    before = {}
    if args.against:
        with open(args.against, encoding="utf-8") as f:
            before = {r["run"]: r["success"] == "true" for r in csv.DictReader(f)}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        done = dict(ex.map(lambda r: fly(camp, r, args.sim, args.out), ids))
    ok = gained = lost = incomplete = 0
    min_sep = min_clr = float("inf")
    for rid in ids:
        rec = done[rid]
        fl = results.flags(rec)
        m = rec.get("metrics") or {}
        good = results.success(rec)
        if rec.get("status") != simulator.COMPLETED:
            incomplete += 1
            print(f"{rid} did not complete: {rec.get('status')} {rec.get('message') or ''}")
            continue
        ok += good
        was = before.get(rid)
        gained += bool(good and was is False)
        lost += bool(not good and was is True)
        sep, clr = m.get("min_separation_m"), m.get("min_clearance_m")
        min_sep = min(min_sep, sep if sep is not None else min_sep)
        min_clr = min(min_clr, clr if clr is not None else min_clr)
        was_s = "" if was is None else (" (was success)" if was else " (was failure)")
        print(f"{rid} {'success' if good else ' '.join(fl)}{was_s} sep {sep} clr {clr} "
              f"exit {m.get('time_through_gap_s')} dest {m.get('destination_t_s')}")
    print(f"{ok}/{len(ids)} succeed; against {args.against or '-'}: gained {gained}, lost {lost}; "
          f"lowest separation {min_sep:.3f} m, clearance {min_clr:.3f} m"
          + (f"; {incomplete} did not complete" if incomplete else ""))
    return 1 if incomplete else 0


if __name__ == "__main__":
    sys.exit(main())
