"""tools/swarm_campaign.py: the command line. See docs/CAMPAIGN.md, or --help."""

from __future__ import annotations

import argparse
import json
import os
import re
import shlex
import socket
import sys
import time
from typing import Any, Optional

from . import engines, geometry, plan as planner, results, simulator, spec

EXIT_OK, EXIT_RUNS, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
SESSIONS = "sessions.jsonl"


def _root() -> str:
    return spec.repo_root()


def default_sim() -> str:
    return os.path.join(_root(), simulator.DEFAULT_SIM)


def default_out(name: str) -> str:
    return os.path.join("out", "campaigns", name)


def _err(msg: str) -> None:
    print(f"swarm_campaign: {msg}", file=sys.stderr)


def _need_sim(sim: str) -> str:
    if not (os.path.isfile(sim) and os.access(sim, os.X_OK)):
        raise spec.CampaignError(f"{sim}: no simulator there (build it: cmake --build --preset "
                                 "default --target swarm_sim; or pass --sim)")
    return sim


def _origin(campaign_dir: str, message: str) -> str:
    """Where a rejected key of a generated scenario came from (its line's comment)."""
    m = re.match(r"(scenarios/[^:]+\.toml):(\d+):", message)
    if not m:
        return ""
    try:
        with open(os.path.join(campaign_dir, m.group(1)), encoding="utf-8") as f:
            lines = f.read().splitlines()
        no = int(m.group(2)) - 1
        line = lines[no]
        if line.startswith("[") and no + 1 < len(lines):
            line = lines[no + 1]  # a table's header: its first key's origin
    except (OSError, IndexError):
        return ""
    c = re.search(r"# (campaign line (\d+)|geometry|campaign seed stream)$", line)
    if not c:
        return ""
    if c.group(2):
        try:
            with open(os.path.join(campaign_dir, planner.PLAN_FILE), encoding="utf-8") as f:
                name = json.load(f)["campaign"]["file"]
        except (OSError, ValueError, KeyError):
            name = "the campaign file"
        return f" (the value comes from {name}:{c.group(2)})"
    return f" (the value comes from the {c.group(1)})"


def _expand(args, camp: spec.Campaign, out: str) -> dict:
    plan = planner.expand(camp, out, args.sim, args.limit, getattr(args, "force", False))
    if plan["skipped"] and not getattr(args, "quiet", False):
        sk = plan["skipped"]
        _err(f"warning: {len(sk)} of {plan['campaign']['scenes_planned']} scenes cannot be "
             "built and are left out (listed in the report), e.g. " +
             "; ".join(x["reason"] for x in sk[:3]))
    return plan


def _check_first(out: str, plan: dict, sim: str) -> None:
    """Validates the first scene's files before the campaign starts (a bad key fails fast)."""
    first = [r for r in plan["runs"] if r["scene"] == plan["runs"][0]["scene"]]
    for r in first:
        msg = simulator.check(sim, out, r["scenario"], os.path.join(results.RUNS_DIR, ".check"))
        if msg is not None:
            raise spec.CampaignError(f"the simulator rejects a generated scenario: {msg}"
                                     f"{_origin(out, msg)}")


def _todo(out: str, plan: dict, sim_digest: str, keep_stale: bool, retry_crashed: bool):
    done, todo, stale = {}, [], 0
    for r in plan["runs"]:
        rec = results.read(out, r["id"])
        if results.is_done(rec, r, sim_digest, keep_stale) and not (
                retry_crashed and rec["status"] == simulator.CRASHED):
            done[r["id"]] = rec
        else:
            if rec is not None and rec.get("status") in results.FINISHED:
                stale += 1
            todo.append(r)
    return done, todo, stale


def _session(out: str, entry: dict) -> None:
    with open(os.path.join(out, SESSIONS), "a", encoding="utf-8") as f:
        f.write(json.dumps(entry, sort_keys=True) + "\n")


def _report(out: str, plan: dict, report_dir: Optional[str], html: bool = True,
            figures: bool = True, quiet: bool = False) -> dict:
    from . import report
    recs = results.load_all(out, plan["runs"])
    rd = report_dir or os.path.join(out, "report")
    try:
        s = report.write(out, plan, recs, rd, html, figures)
    except ImportError as e:
        _err(f"figures need matplotlib ({e}); run with /usr/bin/python3 (Debian's "
             "python3-matplotlib) or pass --no-figures")
        s = report.write(out, plan, recs, rd, html, False)
    if not quiet:
        for a in s["algorithms"]:
            r = s["rates"][a]["success"]
            print(f"campaign: {report.alg_name(a)}: {r['k']}/{r['n']} runs succeeded"
                  + (f" ({100 * r['rate']:.1f} %, 95 % CI {100 * r['lo']:.1f}..{100 * r['hi']:.1f})"
                     if r["n"] else ""))
        print(f"campaign: report {os.path.join(rd, 'report.md')}, results "
              f"{os.path.join(out, 'results.csv')}")
    return s


# --- commands ---------------------------------------------------------------------------------------
def cmd_run(args) -> int:
    camp = spec.load(args.campaign)
    out = args.out or default_out(camp.name)
    sim = _need_sim(args.sim)
    plan = _expand(args, camp, out)
    sim_digest = plan["software"]["simulator_digest"]
    _check_first(out, plan, sim)
    done, todo, stale = _todo(out, plan, sim_digest, args.keep_stale, args.retry_crashed)
    total = len(plan["runs"])
    if not args.quiet:
        print(f"campaign: {camp.name}: {total} runs in {out}; {len(done)} finished before"
              + (f", {stale} stale (another scenario file or simulator binary) to rerun"
                 if stale else "")
              + f", {len(todo)} to run ({args.engine})", flush=True)
    started = time.time()
    ok = True
    if todo and args.engine == "local":
        ok = engines.run_local(out, todo, done, total, sim, sim_digest, args.jobs,
                               args.run_timeout, args.keep_outputs, args.quiet)
    elif todo and args.engine == "slurm":
        script, tasks_file, n_tasks = engines.write_job(out, todo, args.runs_per_task, sim,
                                                        args.run_timeout, args.keep_outputs)
        job = engines.submit(script, n_tasks, args.max_parallel, args.sbatch_arg,
                             f"campaign-{camp.name}")
        if not args.quiet:
            print(f"campaign: submitted Slurm job {job}: {n_tasks} array tasks of up to "
                  f"{args.runs_per_task} runs ({script})", flush=True)
        if args.no_wait:
            print(f"campaign: not waiting; when it is done: tools/swarm_campaign.py report {out}")
            return EXIT_OK
        ok = engines.wait_slurm(out, job, todo, done, total, args.poll, args.quiet)
    ended = time.time()
    recs = results.load_all(out, plan["runs"])
    executed = [r for r in todo if r["id"] in recs and
                recs[r["id"]].get("execution", {}).get("finished_unix", 0) >= started]
    if todo:
        _session(out, {"engine": args.engine, "jobs": args.jobs if args.engine == "local" else None,
                       "host": socket.gethostname(), "nproc": os.cpu_count(),
                       "started_unix": round(started, 3), "ended_unix": round(ended, 3),
                       "executed": len(executed),
                       "cpu_s": round(sum(recs[r["id"]]["execution"]["cpu_s"] for r in executed), 3),
                       "interrupted": not ok, "nice": os.nice(0),
                       "load_average_end": round(os.getloadavg()[0], 2)})
    if not ok:
        _err(f"interrupted; {len(executed)} runs finished in this session. Resume with the same "
             "command.")
        return EXIT_INTERRUPTED
    if not args.no_report:
        _report(out, plan, None, figures=not args.no_figures, quiet=args.quiet)
    bad = [r for r in plan["runs"] if r["id"] not in recs or
           recs[r["id"]]["status"] != simulator.COMPLETED]
    if bad:
        _err(f"{len(bad)} runs did not complete (statuses: " + ", ".join(
            sorted({recs[r['id']]['status'] if r['id'] in recs else 'missing' for r in bad})) +
             "); see results.csv")
        return EXIT_RUNS
    if args.strict and any(not results.success(recs[r["id"]]) for r in plan["runs"]):
        _err("--strict: some runs failed")
        return EXIT_RUNS
    return EXIT_OK


def cmd_expand(args) -> int:
    camp = spec.load(args.campaign)
    out = args.out or default_out(camp.name)
    plan = _expand(args, camp, out)
    print(f"campaign: {len(plan['runs'])} scenario files in {os.path.join(out, planner.SCENARIO_DIR)}")
    if args.check:
        sim = _need_sim(args.sim)
        bad = 0
        for i, r in enumerate(plan["runs"]):
            msg = simulator.check(sim, out, r["scenario"], os.path.join(results.RUNS_DIR, ".check"))
            if msg is not None:
                bad += 1
                print(f"{msg}{_origin(out, msg)}", file=sys.stderr)
        print(f"campaign: swarm_sim accepts {len(plan['runs']) - bad} of {len(plan['runs'])}")
        return EXIT_RUNS if bad else EXIT_OK
    return EXIT_OK


def cmd_report(args) -> int:
    plan = planner.load_plan(args.dir)
    _report(args.dir, plan, args.out, not args.no_html, not args.no_figures)
    if args.into:
        from . import report
        recs = results.load_all(args.dir, plan["runs"])
        report.into(args.into, args.dir, plan, recs, args.out or os.path.join(args.dir, "report"))
        print(f"campaign: wrote the report section of {args.into}")
    return EXIT_OK


def cmd_reextract(args) -> int:
    """Rereads every completed run's metrics.json through simulator.extract(): after a change
    of the coupling (new fields, a changed swarm_sim output), without rerunning anything."""
    plan = planner.load_plan(args.dir)
    changed = 0
    for r in plan["runs"]:
        rec = results.read(args.dir, r["id"])
        if rec is None or rec.get("status") != simulator.COMPLETED:
            continue
        try:
            with open(os.path.join(results.run_dir(args.dir, r["id"]), "metrics.json"),
                      encoding="utf-8") as f:
                m = simulator.extract(json.load(f))
        except (OSError, ValueError) as e:
            _err(f"{r['id']}: {e}")
            continue
        if m != rec.get("metrics"):
            rec["metrics"] = m
            results.write(args.dir, r["id"], rec)
            changed += 1
    print(f"campaign: {changed} run records updated from their metrics.json")
    return EXIT_OK


def cmd_status(args) -> int:
    plan = planner.load_plan(args.dir)
    recs = results.load_all(args.dir, plan["runs"])
    digest = plan["software"]["simulator_digest"]
    from collections import Counter
    c = Counter()
    for r in plan["runs"]:
        rec = recs.get(r["id"])
        if rec is None:
            c["missing"] += 1
        elif not results.is_done(rec, r, digest):
            c[f"{rec['status']} (to rerun)" if rec["status"] in results.FINISHED else rec["status"]] += 1
        elif results.success(rec):
            c["succeeded"] += 1
        else:
            c[f"failed ({results.flags(rec)[0]})"] += 1
    print(f"{plan['campaign']['name']}: {len(plan['runs'])} runs: " +
          ", ".join(f"{v} {k}" for k, v in sorted(c.items())))
    return EXIT_OK


def cmd_scenario(args) -> int:
    camp = spec.load(args.campaign)
    scene, rep, alg = planner.parse_run_id(camp, args.run)
    try:
        sc = planner.build_scene(camp, scene)
    except geometry.GeometryError as e:
        raise spec.CampaignError(f"{camp.shown}: {e}") from None
    text = sc.texts.get(args.run)
    if text is None:
        raise spec.CampaignError(f"{args.run}: no such run (algorithms: "
                                 f"{', '.join(r.algorithm for r in sc.runs if r.replicate == rep)})")
    if args.output:
        with open(args.output, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return EXIT_OK


def cmd_rerun(args) -> int:
    camp = spec.load(args.campaign)
    sim = _need_sim(args.sim)
    out = args.out or os.path.join("out", "campaign-rerun", camp.name, args.run)
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "scenario.toml")
    args.output = path
    cmd_scenario(args)
    cmd = simulator.command(sim, path, out, full=True)
    print("$ " + " ".join(shlex.quote(c) for c in cmd), flush=True)
    os.execv(sim, cmd)


def cmd_worker(args) -> int:
    plan = planner.load_plan(args.dir)
    sim = _need_sim(args.sim)
    digest = planner.file_digest(sim)
    if digest != plan["software"]["simulator_digest"]:
        _err(f"warning: {sim} is not the simulator the plan names (sha256 differs)")
    task = int(args.task)
    return engines.worker(args.dir, plan, args.tasks, task, sim, digest, args.run_timeout,
                          args.keep_outputs)


def throughput_text(campaign_dir: str, plan: dict, nodes: int, cores: int, runs: int) -> str:
    recs = results.load_all(campaign_dir, plan["runs"])
    sessions = []
    try:
        with open(os.path.join(campaign_dir, SESSIONS), encoding="utf-8") as f:
            sessions = [json.loads(line) for line in f if line.strip()]
    except OSError:
        pass
    done = [r for r in recs.values() if r.get("status") in results.FINISHED]
    cpu = [r["execution"]["cpu_s"] for r in done]
    wall = [r["execution"]["wall_s"] for r in done]
    lines = [f"Campaign `{plan['campaign']['name']}`, {len(done)} finished runs, commit "
             f"`{plan['software']['commit'][:12]}`" +
             (" (uncommitted changes)" if plan["software"].get("dirty") else "") + "."]
    if not done:
        return lines[0] + "\n"
    from . import stats
    mean_cpu = sum(cpu) / len(cpu)
    lines.append("")
    lines.append(f"- swarm_sim CPU time per run (user + system): mean {mean_cpu:.2f} s, median "
                 f"{stats.quantile(cpu, .5):.2f} s, p90 {stats.quantile(cpu, .9):.2f} s, max "
                 f"{max(cpu):.2f} s; wall time per run: mean {sum(wall) / len(wall):.2f} s.")
    interrupted = [s for s in sessions if s.get("interrupted")]
    for s in sessions:
        span = s["ended_unix"] - s["started_unix"]
        if s["executed"] and span > 0 and not s.get("interrupted"):
            lines.append(
                f"- session on `{s['host']}` ({s['nproc']} cores, engine {s['engine']}"
                + (f", {s['jobs']} workers" if s.get("jobs") else "") + f", nice {s.get('nice', 0)}"

                + f"): {s['executed']} runs in {span:.0f} s wall = "
                f"**{3600 * s['executed'] / span:.0f} runs/hour**.")
    if interrupted:
        lines.append(f"- ({len(interrupted)} interrupted session(s) not listed: their wall time "
                     "includes the wait for the interruption.)")
    lines.append(f"- CPU-bound capacity of one {cores}-core machine like this one, from the CPU "
                 f"time per run: {cores * 3600 / mean_cpu:.0f} runs/hour (the sessions above "
                 "shared the machine: their wall-clock rate is lower).")
    core_h = mean_cpu * runs / 3600.0
    cluster_s = mean_cpu * runs / (nodes * cores)
    per_task = max(1, -(-runs // 1000))  # Slurm's default MaxArraySize is 1001
    tasks = -(-runs // per_task)
    lines.append(
        f"- {runs} runs of this mix need {core_h:.0f} core-hours; on {nodes} nodes of "
        f"{cores} cores like these (one run per core, CPU-bound, results on a shared file "
        f"system) about **{_hours(cluster_s)}** ({nodes * cores * 3600 / mean_cpu:.0f} "
        f"runs/hour), as `--runs-per-task {per_task}`: {tasks} array tasks of about "
        f"{per_task * mean_cpu / 60:.0f} CPU-minutes each (Slurm's default MaxArraySize is "
        f"1001), so the per-task start-up of a second or two does not count; the slowest run "
        f"took {max(cpu):.0f} s.")
    return "\n".join(lines) + "\n"


def _hours(s: float) -> str:
    return f"{s / 3600:.1f} hours" if s >= 3600 else f"{s / 60:.0f} minutes"


TP_BEGIN = "<!-- campaign-throughput:begin (generated by tools/swarm_campaign.py throughput --into) -->"
TP_END = "<!-- campaign-throughput:end -->"


def cmd_throughput(args) -> int:
    plan = planner.load_plan(args.dir)
    text = throughput_text(args.dir, plan, args.nodes, args.cores, args.runs)
    if args.into:
        from . import report  # imported here, as in _report: it pulls in the plotting stack
        try:
            report.replace_section(args.into, "throughput", plan["campaign"]["name"],
                                   "\n\n" + text + "\n", TP_BEGIN, TP_END)
        except ValueError as e:
            raise spec.CampaignError(str(e)) from None
    sys.stdout.write(text)
    return EXIT_OK


def cmd_docs(args) -> int:
    from . import report
    with open(args.into, encoding="utf-8") as f:
        old = f.read()
    try:
        new = report.replace_tables(old)
    except ValueError as e:
        raise spec.CampaignError(f"{args.into}: {e}") from None
    if new != old:
        with open(args.into, "w", encoding="utf-8") as f:
            f.write(new)
    print(f"campaign: reference tables of {args.into} " + ("rewritten" if new != old else
                                                          "up to date"))
    return EXIT_OK


# --- parser ---------------------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="swarm_campaign.py",
        description="Monte Carlo campaigns over swarm_sim: expand a campaign file into scenario "
                    "files, run them (locally or as a Slurm job array), aggregate and report. "
                    "Format and examples: docs/CAMPAIGN.md.",
        epilog="Exit status: 0 done (failed missions are results, not errors), 1 some runs did "
               "not complete (or --strict and some failed), 2 usage or campaign file error, "
               "130 interrupted (resume with the same command).",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common_sim(q):
        q.add_argument("--sim", default=default_sim(),
                       help="swarm_sim binary (default: build/default/sim_host/swarm_sim)")

    r = sub.add_parser("run", help="expand, run what is not finished, report")
    r.add_argument("campaign", help="campaign file (TOML)")
    r.add_argument("-o", "--out", help="campaign directory (default out/campaigns/NAME)")
    r.add_argument("--engine", choices=("local", "slurm"), default="local")
    r.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1,
                   help="local engine: parallel simulators (default: all cores)")
    common_sim(r)
    r.add_argument("--limit", type=int, help="only the first LIMIT scenes (a quick look)")
    r.add_argument("--force", action="store_true",
                   help="replan a directory that holds another version of the campaign (or "
                        "another --limit): finished runs of unchanged scenario files are kept")
    r.add_argument("--keep-outputs", action="store_true",
                   help="keep every run's frames.log (deleted after hashing by default)")
    r.add_argument("--keep-stale", action="store_true",
                   help="keep results of another simulator binary instead of rerunning them")
    r.add_argument("--retry-crashed", action="store_true", help="rerun crashed runs too")
    r.add_argument("--run-timeout", type=float, default=3600.0,
                   help="seconds of wall time before a run is killed (retried on resume); 0: none")
    r.add_argument("--no-report", action="store_true",
                   help="do not aggregate at the end (`report DIR` does it later)")
    r.add_argument("--no-figures", action="store_true",
                   help="aggregate without figures and HTML (no matplotlib needed)")
    r.add_argument("--strict", action="store_true", help="exit 1 when any run failed")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress")
    s = r.add_argument_group("slurm engine")
    s.add_argument("--runs-per-task", type=int, default=10,
                   help="runs per array task (default 10)")
    s.add_argument("--max-parallel", type=int, default=0,
                   help="at most this many array tasks at once (sbatch --array=...%%M)")
    s.add_argument("--sbatch-arg", action="append", default=[],
                   help="extra sbatch argument, repeatable (e.g. --sbatch-arg=--partition=debug)")
    s.add_argument("--poll", type=float, default=5.0, help="seconds between squeue polls")
    s.add_argument("--no-wait", action="store_true", help="submit and return")
    r.set_defaults(fn=cmd_run)

    e = sub.add_parser("expand", help="write the plan and the scenario files only")
    e.add_argument("campaign")
    e.add_argument("-o", "--out")
    e.add_argument("--limit", type=int)
    e.add_argument("--force", action="store_true")
    e.add_argument("--check", action="store_true",
                   help="have swarm_sim validate every scenario file (no simulation)")
    common_sim(e)
    e.set_defaults(fn=cmd_expand)

    rp = sub.add_parser("report", help="aggregate a campaign directory: results.csv, "
                                       "summary.json, report.md/.html with figures")
    rp.add_argument("dir", help="campaign directory")
    rp.add_argument("-o", "--out", help="report directory (default DIR/report)")
    rp.add_argument("--no-html", action="store_true")
    rp.add_argument("--no-figures", action="store_true")
    rp.add_argument("--into", metavar="DOC",
                    help="also replace the generated section of DOC (docs/CAMPAIGN.md)")
    rp.set_defaults(fn=cmd_report)

    st = sub.add_parser("status", help="how many runs are finished, failed, missing")
    st.add_argument("dir")
    st.set_defaults(fn=cmd_status)

    rx = sub.add_parser("reextract", help="reread the runs' metrics.json into their records "
                                          "(after a change of tools/campaign/simulator.py)")
    rx.add_argument("dir")
    rx.set_defaults(fn=cmd_reextract)

    sc = sub.add_parser("scenario", help="print one generated scenario file")
    sc.add_argument("campaign")
    sc.add_argument("run", help="run id, e.g. s00042-r0-dfrpsr")
    sc.add_argument("-o", "--output", help="write to this file instead of stdout")
    sc.set_defaults(fn=cmd_scenario)

    rr = sub.add_parser("rerun", help="regenerate one run's scenario and fly it with every output")
    rr.add_argument("campaign")
    rr.add_argument("run")
    rr.add_argument("-o", "--out", help="output directory (default out/campaign-rerun/NAME/RUN)")
    common_sim(rr)
    rr.set_defaults(fn=cmd_rerun)

    w = sub.add_parser("worker", help="(Slurm array task) run one task's slice")
    w.add_argument("dir")
    w.add_argument("--tasks", required=True)
    w.add_argument("--task", required=True)
    w.add_argument("--run-timeout", type=float, default=3600.0)
    w.add_argument("--keep-outputs", action="store_true")
    common_sim(w)
    w.set_defaults(fn=cmd_worker)

    t = sub.add_parser("throughput", help="runs per hour measured, and a cluster estimate")
    t.add_argument("dir")
    t.add_argument("--nodes", type=int, default=100)
    t.add_argument("--cores", type=int, default=2, help="cores per node (default 2, as here)")
    t.add_argument("--runs", type=int, default=100_000)
    t.add_argument("--into", metavar="DOC")
    t.set_defaults(fn=cmd_throughput)
    dc = sub.add_parser("docs", help="rewrite the reference tables of docs/CAMPAIGN.md")
    dc.add_argument("--into", default=os.path.join(_root(), "docs", "CAMPAIGN.md"))
    dc.set_defaults(fn=cmd_docs)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    for k in ("jobs", "limit", "runs_per_task"):
        v = getattr(args, k, None)
        if v is not None and v < 1:
            _err(f"--{k.replace('_', '-')} must be 1 or more")
            return EXIT_USAGE
    try:
        return args.fn(args)
    except spec.CampaignError as e:
        _err(str(e))
        return EXIT_USAGE
    except KeyboardInterrupt:
        _err("interrupted")
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK
