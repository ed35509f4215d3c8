"""The campaign report: results.csv, summary.json, report.md with PNG figures, report.html
(self-contained). Everything here is computed from the plan and the deterministic part of
the run records, so any engine and worker count give the same bytes."""

from __future__ import annotations

import base64
import html
import json
import os
import re
from collections import Counter, defaultdict
from typing import Any, Optional

from . import results, simulator, stats

ALG_NAMES = {"dfrpsr": "DFRPSR", "sense_avoid": "sense & avoid"}
CRITERIA = (
    ("success", "success: regained, destination reached and no bound violated"),
    ("regained", "formation regained"),
    ("destination", "destination reached (leader)"),
    ("bounds_ok", "no bound violated (separation and clearance)"),
    ("passed", "every agent past the obstacles"),
)
DISTRIBUTIONS = (
    ("reformation_after_exit_s", "reformation time after the gap", "s", "lower"),
    ("time_through_gap_s", "time through the gap", "s", "lower"),
    ("extra_path_mean_m", "extra path (mean over followers)", "m", "lower"),
    ("min_separation_m", "minimum separation", "m", "higher"),
    ("min_clearance_m", "minimum clearance", "m", "higher"),
)
PHASES = ("before", "obstacles", "after", "arrived")
PHASE_TEXT = ("before the obstacles", "among them", "after them", "after arrival")
# Derived scene features worth a breakdown of their own (the rest follow from varied values).
DERIVED_BREAKDOWN = ("geometry.below_safe_dist", "geometry.route_blocked")


def alg_name(a: str) -> str:
    return ALG_NAMES.get(a, a)


def met(rec: Optional[dict], criterion: str) -> bool:
    if rec is None:
        return False
    if criterion == "success":
        return results.success(rec)
    if rec.get("status") != simulator.COMPLETED:
        return False
    return bool((rec.get("metrics") or {}).get(criterion))


def counted(rec: Optional[dict]) -> bool:
    """Runs that enter the rates: completed ones and crashes (a crash is a failure of the
    software under test); rejected scenarios are a defect of the generator, listed apart."""
    return rec is not None and rec.get("status") in (simulator.COMPLETED, simulator.CRASHED)


def no_survivor(params: dict) -> bool:
    """Every agent crashes (`crash` faults whose nodes cover 1 .. swarm.agents): no mission is
    possible, whatever the algorithm. Read from the run's sampled values; False when the
    swarm's size or a crash fault's nodes are not among them."""
    n = params.get("swarm.agents")
    if not isinstance(n, int):
        return False
    crashed: set[int] = set()
    i = 0
    while f"fault[{i}].kind" in params:
        if params[f"fault[{i}].kind"] == "crash" and params.get(f"fault[{i}].present", True):
            nodes = params.get(f"fault[{i}].nodes")
            if nodes == "all":
                return True
            crashed.update(nodes if isinstance(nodes, list) else [nodes])
        i += 1
    return all(a in crashed for a in range(1, n + 1))


def _rate(k: int, n: int) -> dict[str, Any]:
    lo, hi = stats.wilson(k, n)
    return {"k": k, "n": n, "rate": (k / n) if n else None, "lo": lo, "hi": hi}


def _r6(x):
    return None if x is None else round(x, 6)


# --- analysis -------------------------------------------------------------------------------------
def analyse(plan: dict, recs: dict[str, dict]) -> dict[str, Any]:
    runs = plan["runs"]
    algorithms = sorted({r["algorithm"] for r in runs}, key=lambda a: (a != "dfrpsr", a))
    by_alg: dict[str, list] = defaultdict(list)
    for r in runs:
        by_alg[r["algorithm"]].append((r, recs.get(r["id"])))
    out: dict[str, Any] = {"algorithms": algorithms, "planned": len(runs)}

    status = {}
    for a in algorithms:
        c = Counter((rec or {}).get("status", "missing") for _, rec in by_alg[a])
        status[a] = dict(sorted(c.items()))
    out["status"] = status

    rates = {}
    for a in algorithms:
        xs = [rec for _, rec in by_alg[a] if counted(rec)]
        rates[a] = {c: _rate(sum(met(rec, c) for rec in xs), len(xs)) for c, _ in CRITERIA}
    out["rates"] = rates
    # Runs no algorithm can win (every agent crashed), and success in the others.
    survivable = {}
    for a in algorithms:
        xs = [rec for r, rec in by_alg[a] if counted(rec)]
        ys = [rec for r, rec in by_alg[a] if counted(rec) and not no_survivor(r["params"])]
        survivable[a] = {"no_survivor": len(xs) - len(ys),
                         "success": _rate(sum(met(rec, "success") for rec in ys), len(ys))}
    out["survivable"] = survivable

    # Paired: the same scene and replicate, flown by DFRPSR and by sense & avoid.
    if "dfrpsr" in algorithms and "sense_avoid" in algorithms:
        key = {}
        for r in runs:
            key.setdefault((r["scene"], r["replicate"]), {})[r["algorithm"]] = recs.get(r["id"])
        pairs = [(v["dfrpsr"], v["sense_avoid"]) for k, v in sorted(key.items())
                 if counted(v.get("dfrpsr")) and counted(v.get("sense_avoid"))]
        paired: dict[str, Any] = {"pairs": len(pairs), "criteria": {}, "metrics": {}}
        for c, _ in CRITERIA:
            t = Counter((met(d, c), met(s, c)) for d, s in pairs)
            both, only_d, only_s, neither = t[(True, True)], t[(True, False)], t[(False, True)], \
                t[(False, False)]
            paired["criteria"][c] = {"both": both, "only_dfrpsr": only_d,
                                     "only_sense_avoid": only_s, "neither": neither,
                                     "mcnemar_p": stats.mcnemar_exact(only_d, only_s)}
        for m, _, _, better in DISTRIBUTIONS:
            diffs = []
            for d, s in pairs:
                x = (d.get("metrics") or {}).get(m)
                y = (s.get("metrics") or {}).get(m)
                if x is not None and y is not None:
                    diffs.append(x - y)
            wins = sum(1 for x in diffs if (x < 0 if better == "lower" else x > 0))
            ties = sum(1 for x in diffs if x == 0)
            paired["metrics"][m] = {"n": len(diffs), "median_diff": _r6(stats.quantile(diffs, .5)),
                                    "dfrpsr_better": wins, "ties": ties}
        out["paired"] = paired

    dists = {}
    for a in algorithms:
        dists[a] = {}
        for m, _, _, _ in DISTRIBUTIONS:
            vals = [(rec.get("metrics") or {}).get(m) for _, rec in by_alg[a]
                    if rec and rec.get("status") == simulator.COMPLETED]
            dists[a][m] = {k: _r6(v) if isinstance(v, float) else v
                           for k, v in stats.summary([v for v in vals if v is not None]).items()}
    out["distributions"] = dists

    classes = {}
    for a in algorithms:
        xs = [(r, rec) for r, rec in by_alg[a] if counted(rec) or
              (rec and rec.get("status") == simulator.REJECTED)]
        n = sum(1 for _, rec in xs if counted(rec))
        prim = Counter()
        combos = Counter()
        flag_count = Counter()
        for _, rec in xs:
            f = results.flags(rec)
            if f:
                prim[f[0]] += 1
                combos[" + ".join(f)] += 1
                for x in f:
                    flag_count[x] += 1
        phases = {}
        for flag, key in (("separation", "min_separation_phase"),
                          ("clearance", "min_clearance_phase"), ("collision", "min_clearance_phase")):
            c = Counter(((rec.get("metrics") or {}).get(key) or "?") for _, rec in xs
                        if flag in results.flags(rec))
            if c:
                phases[flag] = dict(sorted(c.items()))
        classes[a] = {
            "runs": n,
            "phases": phases,
            "primary": {k: _rate(v, n) for k, v in sorted(prim.items(), key=_order)},
            "flags": {k: _rate(v, n) for k, v in sorted(flag_count.items(), key=_order)},
            "combinations": dict(sorted(combos.items(), key=lambda kv: (-kv[1], kv[0]))),
        }
    out["classes"] = classes

    varied = list(plan.get("varied", []))
    names = varied + [d for d in DERIVED_BREAKDOWN if any(d in r["params"] for r in runs)]
    breakdown = {}
    for p in names:
        values = [r["params"].get(p) for r in runs]
        edges = plan.get("report_bins", {}).get(p)
        if edges:
            ints = all(isinstance(v, int) and not isinstance(v, bool) for v in values
                       if v is not None)
            groups = stats.edge_bins(edges, ints and all(isinstance(e, int) for e in edges))
        else:
            groups = stats.bins(values)
        rows = []
        for label, test in groups:
            row = {"bin": label}
            for a in algorithms:
                xs = [rec for r, rec in by_alg[a] if counted(rec) and test(r["params"].get(p))]
                k = sum(results.success(rec) for rec in xs)
                row[a] = _rate(k, len(xs))
                fails = Counter(results.flags(rec)[0] for rec in xs if not results.success(rec))
                row[a]["top_failure"] = (sorted(fails.items(), key=lambda kv: (-kv[1], kv[0]))[0]
                                         if fails else None)
                flagged = Counter(f for rec in xs for f in results.flags(rec))
                row[a]["flags"] = dict(sorted(flagged.items(), key=_order))
            rows.append(row)
        breakdown[p] = rows
    out["breakdown"] = breakdown

    failures = []
    for r in runs:
        rec = recs.get(r["id"])
        if rec is None or not (counted(rec) or rec.get("status") == simulator.REJECTED):
            continue
        f = results.flags(rec)
        if not f:
            continue
        m = rec.get("metrics") or {}
        failures.append({
            "run": r["id"], "algorithm": r["algorithm"], "class": f[0], "flags": f,
            "params": {p: r["params"].get(p) for p in varied},
            "min_separation_m": m.get("min_separation_m"),
            "min_clearance_m": m.get("min_clearance_m"),
            "final_slot_error_max_m": m.get("final_slot_error_max_m"),
            "message": rec.get("message") or "",
        })
    out["failures"] = failures
    unfinished = [r["id"] for r in runs if recs.get(r["id"]) is None or
                  recs[r["id"]].get("status") not in results.FINISHED]
    out["unfinished"] = unfinished
    digests = sorted({rec.get("sim_digest") for rec in recs.values() if rec.get("sim_digest")})
    out["simulator_digests"] = digests
    return out


def _order(kv):
    names = [f for f, _ in results.FLAGS]
    return names.index(kv[0]) if kv[0] in names else len(names)


# --- a document rendered both as Markdown and as HTML --------------------------------------------
class Doc:
    def __init__(self):
        self.blocks: list[tuple] = []

    def h(self, level: int, text: str):
        self.blocks.append(("h", level, text))

    def p(self, text: str):
        self.blocks.append(("p", text))

    def table(self, head: list[str], rows: list[list[str]], align: Optional[str] = None):
        self.blocks.append(("table", head, rows, align or "l" + "r" * (len(head) - 1)))

    def img(self, path: str, alt: str):
        self.blocks.append(("img", path, alt))

    def code(self, text: str):
        self.blocks.append(("code", text))

    def markdown(self, image_prefix: str = "") -> str:
        out = []
        for b in self.blocks:
            if b[0] == "h":
                out.append("#" * b[1] + " " + b[2])
            elif b[0] == "p":
                out.append(b[1])
            elif b[0] == "table":
                head, rows, align = b[1], b[2], b[3]
                out.append("| " + " | ".join(head) + " |")
                out.append("|" + "|".join("---:" if a == "r" else "---" for a in align) + "|")
                for r in rows:
                    out.append("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |")
            elif b[0] == "img":
                out.append(f"![{b[2]}]({image_prefix}{b[1]})")
            elif b[0] == "code":
                out.append("```\n" + b[1] + "\n```")
            out.append("")
        return "\n".join(out)

    def html(self, image_dir: str, title: str) -> str:
        def inline(t: str) -> str:
            t = html.escape(t)
            t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
            t = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", t)
            t = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', t)
            return t

        out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
               f"<title>{html.escape(title)}</title>",
               "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}"
               "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;"
               "padding:2px 6px}td.r{text-align:right}code{background:#f4f4f4}"
               "img{max-width:100%}pre{background:#f4f4f4;padding:.5em}</style></head><body>"]
        for b in self.blocks:
            if b[0] == "h":
                out.append(f"<h{b[1]}>{inline(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                out.append(f"<p>{inline(b[1])}</p>")
            elif b[0] == "table":
                head, rows, align = b[1], b[2], b[3]
                out.append("<table><tr>" + "".join(f"<th>{inline(h)}</th>" for h in head) + "</tr>")
                for r in rows:
                    out.append("<tr>" + "".join(
                        f'<td class="{a}">{inline(c)}</td>' for a, c in zip(align, r)) + "</tr>")
                out.append("</table>")
            elif b[0] == "img":
                with open(os.path.join(image_dir, b[1]), "rb") as f:
                    data = base64.b64encode(f.read()).decode()
                out.append(f'<p><img alt="{html.escape(b[2])}" src="data:image/png;base64,{data}">'
                           "</p>")
            elif b[0] == "code":
                out.append(f"<pre>{html.escape(b[1])}</pre>")
        out.append("</body></html>")
        return "\n".join(out) + "\n"


def _expanded(plan: dict) -> str:
    e = plan.get("expanded_by")
    if not e or e.get("commit") == plan["software"]["commit"]:
        return ""
    return f"; scenario files expanded at commit `{e['commit'][:12]}`" + (
        " with uncommitted changes" if e.get("dirty") else "")


def _pct(r: dict) -> str:
    if not r["n"]:
        return "-"
    return f"{r['k']}/{r['n']} = {100 * r['rate']:.1f} % [{100 * r['lo']:.1f}, {100 * r['hi']:.1f}]"


def _num(v, unit=""):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.2f}{unit}"
    return f"{v}{unit}"


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _short(p: str) -> str:
    return p.split(".", 1)[1] if p.startswith(("geometry.", "swarm.", "mission.")) else p


# --- figures ------------------------------------------------------------------------------------
def figures(s: dict, plan: dict, recs: dict, fig_dir: str) -> list[str]:
    """Writes the PNG figures; returns their file names. Needs matplotlib (Debian's
    python3-matplotlib, for /usr/bin/python3)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(fig_dir, exist_ok=True)
    plt.rcParams.update({"font.size": 8, "figure.dpi": 100})
    meta = {"Software": None}
    colours = {"dfrpsr": "tab:blue", "sense_avoid": "tab:orange"}
    algs = s["algorithms"]
    names = []

    # 1. Rates with Wilson intervals.
    fig, ax = plt.subplots(figsize=(7, 3))
    w = 0.8 / max(1, len(algs))
    for i, a in enumerate(algs):
        xs, ys, lo, hi = [], [], [], []
        for j, (c, _) in enumerate(CRITERIA):
            r = s["rates"][a][c]
            if not r["n"]:
                continue
            xs.append(j + (i - (len(algs) - 1) / 2) * w)
            ys.append(100 * r["rate"])
            lo.append(100 * (r["rate"] - r["lo"]))
            hi.append(100 * (r["hi"] - r["rate"]))
        ax.bar(xs, ys, w, yerr=[lo, hi], capsize=3, label=alg_name(a),
               color=colours.get(a, None))
    ax.set_xticks(range(len(CRITERIA)))
    ax.set_xticklabels([c for c, _ in CRITERIA])
    ax.set_ylabel("runs (%), 95 % Wilson interval")
    ax.set_ylim(0, 105)
    ax.legend(loc="lower left")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(fig_dir, "rates.png"), metadata=meta)
    plt.close(fig)
    names.append("rates.png")

    # 2. Distributions (empirical CDFs).
    fig, axes = plt.subplots(1, len(DISTRIBUTIONS), figsize=(12, 2.8))
    for ax, (m, title, unit, _) in zip(axes, DISTRIBUTIONS):
        every = []
        for a in algs:
            v = sorted((rec.get("metrics") or {}).get(m) for r in plan["runs"]
                       if r["algorithm"] == a and (rec := recs.get(r["id"])) and
                       rec.get("status") == simulator.COMPLETED and
                       (rec.get("metrics") or {}).get(m) is not None)
            every += v
            if v:
                ax.step(v, [(i + 1) / len(v) for i in range(len(v))], where="post",
                        label=alg_name(a), color=colours.get(a))
        # Long tails (a swarm circling the blocks) would squeeze the bulk into one corner.
        log = every and min(every) > 0 and max(every) > 10 * stats.quantile(every, 0.5)
        if log:
            ax.set_xscale("log")
        ax.set_title(title)
        ax.set_xlabel(unit + (" (log scale)" if log else ""))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("share of runs")
    axes[0].legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(os.path.join(fig_dir, "distributions.png"), metadata=meta)
    plt.close(fig)
    names.append("distributions.png")

    # 3. Success by varied parameter.
    params = list(s["breakdown"])
    if params:
        cols = 3
        rows = (len(params) + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=(12, 2.4 * rows), squeeze=False)
        for k, p in enumerate(params):
            ax = axes[k // cols][k % cols]
            rowsd = s["breakdown"][p]
            for i, a in enumerate(algs):
                xs, ys, lo, hi = [], [], [], []
                for j, row in enumerate(rowsd):
                    r = row[a]
                    if not r["n"]:
                        continue
                    xs.append(j + (i - (len(algs) - 1) / 2) * 0.15)
                    ys.append(100 * r["rate"])
                    lo.append(100 * (r["rate"] - r["lo"]))
                    hi.append(100 * (r["hi"] - r["rate"]))
                ax.errorbar(xs, ys, yerr=[lo, hi], fmt="o", ms=3, capsize=2,
                            label=alg_name(a), color=colours.get(a))
            ax.set_xticks(range(len(rowsd)))
            ax.set_xticklabels([row["bin"] for row in rowsd], rotation=30, ha="right",
                               fontsize=6)
            ax.set_ylim(-5, 105)
            ax.set_title(p, fontsize=8)
            ax.grid(alpha=0.3)
        for k in range(len(params), rows * cols):
            axes[k // cols][k % cols].axis("off")
        axes[0][0].set_ylabel("success (%)")
        axes[0][0].legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, "breakdown.png"), metadata=meta)
        plt.close(fig)
        names.append("breakdown.png")

    # 4. Where the failures are: the first two varied numbers, per algorithm.
    numeric = [p for p in plan.get("varied", []) if all(
        isinstance(r["params"].get(p), (int, float)) and not isinstance(r["params"].get(p), bool)
        for r in plan["runs"])]
    prefer = [p for p in ("geometry.gap_width_m", "swarm.agents") if p in numeric]
    pick = (prefer + [p for p in numeric if p not in prefer])[:2]
    if len(pick) == 2:
        fig, axes = plt.subplots(1, len(algs), figsize=(5 * len(algs), 3.5), squeeze=False)
        for ax, a in zip(axes[0], algs):
            for ok, style in ((True, dict(c="tab:green", marker=".", s=8, label="success")),
                              (False, dict(c="tab:red", marker="x", s=14, label="failure"))):
                pts = [(r["params"][pick[0]], r["params"][pick[1]]) for r in plan["runs"]
                       if r["algorithm"] == a and counted(recs.get(r["id"])) and
                       results.success(recs[r["id"]]) == ok]
                if pts:
                    ax.scatter([x for x, _ in pts], [y for _, y in pts], **style)
            ax.set_xlabel(pick[0])
            ax.set_ylabel(pick[1])
            ax.set_title(alg_name(a))
            ax.grid(alpha=0.3)
            ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, "failure_map.png"), metadata=meta)
        plt.close(fig)
        names.append("failure_map.png")
    return names


# --- the document -----------------------------------------------------------------------------------
def document(s: dict, plan: dict, figs: list[str], failures_in_full: bool = True,
             full_report: Optional[str] = None) -> Doc:
    c = plan["campaign"]
    sw = plan["software"]
    algs = s["algorithms"]
    d = Doc()
    d.h(1, f"Campaign `{c['name']}`")
    if c.get("description"):
        d.p(c["description"])
    n_scenes = c["scenes_planned"]
    d.p(f"Campaign file `{c['file']}` (sha256 `{c['digest'][:16]}`), campaign seed {c['seed']}, "
        f"base scenario `{c['base']}`, generator `{c['generator']}`: {n_scenes} scenes"
        + (f" (of {c['scenes']})" if n_scenes != c["scenes"] else "")
        + f" x {c['replicates']} replicate(s) x {len(algs)} algorithm(s) = {s['planned']} runs. "
        f"Simulator `{sw['simulator']}` (sha256 `{sw['simulator_digest'][:16]}`), recorded at "
        f"commit `{sw['commit'][:12]}`" + (" with uncommitted changes" if sw.get("dirty") else "")
        + _expanded(plan) + ". Written by `tools/swarm_campaign.py report`.")
    if len(s["simulator_digests"]) > 1:
        d.p(f"**Mixed simulators:** the runs come from {len(s['simulator_digests'])} different "
            "swarm_sim binaries (kept with --keep-stale).")

    d.h(2, "What varied")
    rows = [[f"`{p}`", plan["parameters"][p]] for p in plan["varied"]]
    d.table(["parameter", "distribution"], rows, "ll")
    const = [p for p in plan["parameters"] if p not in plan["varied"]]
    if const:
        d.p("Fixed: " + ", ".join(f"`{p}` = {plan['parameters'][p]}" for p in const) +
            f". Everything else as in `{c['base']}`.")

    d.h(2, "Runs")
    statuses = sorted({k for a in algs for k in s["status"][a]})
    d.table(["algorithm"] + statuses, [[alg_name(a)] + [str(s["status"][a].get(k, 0))
                                                         for k in statuses] for a in algs])
    skipped = plan.get("skipped", [])
    if skipped:
        d.p(f"**{len(skipped)} of {n_scenes} scenes could not be built** from their sampled "
            "values and are left out (the campaign is conditioned on valid scenes): " +
            "; ".join(x["reason"] for x in skipped) + ".")
    if s["unfinished"]:
        d.p(f"**{len(s['unfinished'])} runs are not finished** (missing, interrupted or timed "
            "out): rerun the same command to resume. They are left out of every number below.")

    d.h(2, "Success rates")
    d.p("Share of runs (completed or crashed; a crash counts as a failure) with 95 % Wilson "
        "score intervals. A run succeeds when the formation is regained, the leader reaches the "
        "destination and no tick breaks `safety.separation_m` or `safety.clearance_m`.")
    d.table(["criterion"] + [alg_name(a) for a in algs],
            [[text] + [_pct(s["rates"][a][cr]) for a in algs] for cr, text in CRITERIA])
    sv = s.get("survivable", {})
    if any(sv[a]["no_survivor"] for a in sv):
        d.p("Runs in which every agent crashes (`crash` faults on every ID up to "
            "`swarm.agents`), so that no algorithm can reach the destination: " +
            ", ".join(f"{alg_name(a)} {sv[a]['no_survivor']}" for a in algs) +
            ". Success in the other runs: " +
            ", ".join(f"{alg_name(a)} {_pct(sv[a]['success'])}" for a in algs) + ".")
    if "rates.png" in figs:
        d.img("rates.png", "success rates with 95 % Wilson intervals")

    if "paired" in s:
        pr = s["paired"]
        d.h(2, "DFRPSR against sense & avoid, paired on the same scenes")
        d.p(f"{pr['pairs']} scenes flown by both (same scenario file apart from the algorithm, "
            "same seed). Discordant pairs decide: exact two-sided McNemar test.")
        d.table(["criterion", "both", "only DFRPSR", "only sense & avoid", "neither",
                 "McNemar p"],
                [[cr, str(x["both"]), str(x["only_dfrpsr"]), str(x["only_sense_avoid"]),
                  str(x["neither"]), f"{x['mcnemar_p']:.3g}"]
                 for cr, x in pr["criteria"].items()])
        rows = []
        for m, title, unit, better in DISTRIBUTIONS:
            x = pr["metrics"][m]
            rows.append([title, str(x["n"]), _num(x["median_diff"], f" {unit}"),
                         f"{x['dfrpsr_better']}/{x['n']}" if x["n"] else "-"])
        d.table(["metric (where both have it)", "pairs", "median DFRPSR - sense & avoid",
                 "DFRPSR better"], rows)

    d.h(2, "Distributions")
    rows = []
    for m, title, unit, _ in DISTRIBUTIONS:
        for a in algs:
            x = s["distributions"][a][m]
            rows.append([title, alg_name(a), str(x["n"])] +
                        [_num(x.get(k)) for k in ("min", "p10", "median", "p90", "max")])
    d.table(["metric", "algorithm", "runs", "min", "p10", "median", "p90", "max"], rows)
    d.p("Completed runs only; times in s, lengths in m. Reformation time is counted from the "
        "last agent's exit; runs that never regained the formation have none.")
    if "distributions.png" in figs:
        d.img("distributions.png", "empirical distributions")

    d.h(2, "Failure classes")
    d.p("A failed run's class is its first flag in this order (a run can have several): " +
        "; ".join(f"`{f}` {t}" for f, t in results.FLAGS) + ".")
    rows = []
    flags_seen = sorted({f for a in algs for f in s["classes"][a]["flags"]},
                        key=lambda f: _order((f, 0)))
    for f in flags_seen:
        rows.append([f"`{f}`"] + [
            (_pct(s["classes"][a]["primary"][f]) if f in s["classes"][a]["primary"] else "0")
            + " / " + (_pct(s["classes"][a]["flags"][f]) if f in s["classes"][a]["flags"] else "0")
            for a in algs])
    if rows:
        d.table(["class"] + [f"{alg_name(a)}: as class / with this flag" for a in algs], rows)
        for a in algs:
            combos = s["classes"][a]["combinations"]
            if combos:
                d.p(f"{alg_name(a)}, flag combinations: " +
                    ", ".join(f"{k} ({v})" for k, v in combos.items()) + ".")
        rows = []
        for a in algs:
            for flag, cnt in s["classes"][a].get("phases", {}).items():
                rows.append([alg_name(a), f"`{flag}`"] +
                            [str(cnt.get(ph, 0)) for ph in PHASES])
        if rows:
            d.p("When the smallest separation or clearance of a run with that flag happened: "
                "before the obstacles' zone, among the obstacles (first agent in to last agent "
                "out), after them, or after the leader's arrival at the destination.")
            d.table(["algorithm", "flag"] + list(PHASE_TEXT), rows)
    else:
        d.p("No run failed.")

    d.h(2, "Success by varied parameter")
    d.p("Each varied parameter (and two derived features: the gap narrower than "
        "`dfrpsr.safe_dist_m`, the straight route blocked by a block) by value, or in ranges "
        "(the campaign file's `[report] bins`, else of about equal counts): success rate with "
        "its 95 % Wilson interval, then how many runs carry each failure flag.")
    for p, rowsd in s["breakdown"].items():
        d.h(3, f"`{p}`")
        rows = []
        for row in rowsd:
            cells = [row["bin"]]
            for a in algs:
                r = row[a]
                fl = r.get("flags") or {}
                cells.append(_pct(r) + ("; " + ", ".join(f"{k} {v}" for k, v in fl.items())
                                        if fl else ""))
            rows.append(cells)
        d.table(["value"] + [alg_name(a) for a in algs], rows)
    if "breakdown.png" in figs:
        d.img("breakdown.png", "success by parameter")
    if "failure_map.png" in figs:
        d.img("failure_map.png", "successes and failures over two varied parameters")

    d.h(2, "Failures")
    fl = s["failures"]
    tool_cmd = f"tools/swarm_campaign.py rerun {c['file']}"
    d.p(f"{len(fl)} failed runs. Each is reproduced, with every output (trace.csv too), by "
        f"`{tool_cmd} RUN` (it regenerates the scenario from the campaign file and runs "
        "swarm_sim on it), or in the campaign's directory by "
        "`swarm_sim --scenario scenarios/RUN.toml --out runs/RUN`.")
    if fl and failures_in_full:
        rows = []
        for f in fl:
            ps = ", ".join(f"{_short(k)}={_value(v)}" for k, v in f["params"].items()
                           if v is not None)
            extra = (f"; {f['message']}" if f["message"] else "")
            rows.append([f"`{f['run']}`", " + ".join(f["flags"]), ps + extra,
                         f"`{tool_cmd} {f['run']}`"])
        d.table(["run", "flags", "scene", "reproduce"], rows, "llll")
    elif fl:
        d.p(f"The full list with every reproduce command: [{full_report}]({full_report}).")
    return d


def write(campaign_dir: str, plan: dict, recs: dict, out_dir: str, html_page: bool = True,
          figures_enabled: bool = True) -> dict[str, Any]:
    """results.csv and summary.json in CAMPAIGN_DIR; report.md, report.html, figures/ in
    OUT_DIR. Returns the summary."""
    s = analyse(plan, recs)
    with open(os.path.join(campaign_dir, "results.csv"), "w", encoding="utf-8") as f:
        f.write(results.csv_text(plan, recs))
    with open(os.path.join(campaign_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(s, f, indent=1, sort_keys=True)
        f.write("\n")
    os.makedirs(out_dir, exist_ok=True)
    if os.path.abspath(out_dir) != os.path.abspath(os.path.join(campaign_dir, "report")):
        # A report written elsewhere (docs/) carries its data along.
        for name in ("results.csv", "summary.json"):
            with open(os.path.join(campaign_dir, name), encoding="utf-8") as f:
                data = f.read()
            with open(os.path.join(out_dir, name), "w", encoding="utf-8") as f:
                f.write(data)
    fig_dir = os.path.join(out_dir, "figures")
    figs = figures(s, plan, recs, fig_dir) if figures_enabled else []
    doc = document(s, plan, figs)
    with open(os.path.join(out_dir, "report.md"), "w", encoding="utf-8") as f:
        f.write(doc.markdown("figures/"))
    if html_page and figures_enabled:
        with open(os.path.join(out_dir, "report.html"), "w", encoding="utf-8") as f:
            f.write(doc.html(fig_dir, f"Campaign {plan['campaign']['name']}"))
    return s


BEGIN = "<!-- campaign-report:begin (generated by tools/swarm_campaign.py report --into) -->"
END = "<!-- campaign-report:end -->"


def into(doc_path: str, campaign_dir: str, plan: dict, recs: dict, out_dir: str) -> None:
    """Replaces the generated section of DOC_PATH (between BEGIN and END) by the report
    without its failure list, figures from OUT_DIR, linking OUT_DIR/report.md for the list."""
    s = analyse(plan, recs)
    rel_out = os.path.relpath(out_dir, os.path.dirname(os.path.abspath(doc_path)))
    doc = document(s, plan, sorted(os.listdir(os.path.join(out_dir, "figures")))
                   if os.path.isdir(os.path.join(out_dir, "figures")) else [],
                   failures_in_full=False, full_report=f"{rel_out}/report.md")
    blocks = []  # one level down: the section lives inside the document
    for b in doc.blocks:
        blocks.append(("h", b[1] + 1, b[2]) if b[0] == "h" else b)
    doc.blocks = blocks
    text = doc.markdown(f"{rel_out}/figures/")
    replace_section(doc_path, "report", plan["campaign"]["name"], "\n\n" + text, BEGIN, END)


def replace_section(doc_path: str, kind: str, name: str, inner: str, begin: str, end: str) -> None:
    """Replaces a generated section of DOC_PATH by INNER: the one marked for this campaign
    (`<!-- campaign-KIND:begin NAME -->` .. `<!-- campaign-KIND:end NAME -->`) when the document
    has it, so one document can hold several campaigns, else the one between BEGIN and END."""
    with open(doc_path, encoding="utf-8") as f:
        old = f.read()
    named = (f"<!-- campaign-{kind}:begin {name} -->", f"<!-- campaign-{kind}:end {name} -->")
    if named[0] in old and named[1] in old:
        begin, end = named
    elif begin not in old or end not in old:
        raise ValueError(f"{doc_path}: no generated section (the lines {begin!r} and {end!r}, "
                         f"or {named[0]!r} and {named[1]!r})")
    head, rest = old.split(begin, 1)
    _, tail = rest.split(end, 1)
    with open(doc_path, "w", encoding="utf-8") as f:
        f.write(head + begin + inner + end + tail)


# --- reference tables of docs/CAMPAIGN.md, generated from their sources ---------------------------
def reference_tables() -> dict[str, str]:
    """Markdown tables whose source of truth is the code: the [geometry] keys, the result
    columns, the failure flags. docs/CAMPAIGN.md holds them between markers; a unit test checks
    they match (`swarm_campaign.py docs --into docs/CAMPAIGN.md` rewrites them)."""
    from . import geometry
    from .scenario_toml import value

    g = ["| key | default | meaning |", "|---|---|---|"]
    for k, (default, what, _) in geometry.SPEC.items():
        g.append(f"| `{k}` | `{value(default)}` | {what} |")
    r = ["| column | meaning |", "|---|---|",
         "| `run`, `scene`, `replicate`, `algorithm` | the run's identity |",
         "| `status` | " + ", ".join(f"`{x}`" for x in (
             simulator.COMPLETED, simulator.REJECTED, simulator.CRASHED, "missing")) + " |",
         "| `exit_code` | swarm_sim's exit status |",
         "| `success` | regained, destination reached and no bound violated |",
         "| `failure`, `flags` | the failed run's class and all its flags (below) |"]
    for k, (what, unit) in simulator.FIELDS.items():
        r.append(f"| `{k}` | {what}" + (f" ({unit})" if unit else "") + " |")
    r += ["| `frames_sha256` | SHA-256 of the run's candump log (frames.log) |",
          "| `message` | swarm_sim's first error line, if any |",
          "| every parameter | its value in the scene, by name (`swarm.agents`, "
          "`geometry.gap_width_m`, ...) and derived ones (`geometry.block_reach_m`, "
          "`geometry.route_blocked`, `geometry.below_safe_dist`, ...) |"]
    f = ["| flag | meaning |", "|---|---|"] + [f"| `{k}` | {t} |" for k, t in results.FLAGS]
    return {"geometry": "\n".join(g), "columns": "\n".join(r), "flags": "\n".join(f)}


def table_markers(name: str) -> tuple[str, str]:
    return (f"<!-- campaign-table:{name}:begin (tools/swarm_campaign.py docs) -->",
            f"<!-- campaign-table:{name}:end -->")


def replace_tables(text: str) -> str:
    for name, table in reference_tables().items():
        b, e = table_markers(name)
        if b not in text or e not in text:
            raise ValueError(f"no {name} table markers ({b})")
        head, rest = text.split(b, 1)
        _, tail = rest.split(e, 1)
        text = head + b + "\n" + table + "\n" + e + tail
    return text
