"""Expansion: a campaign into runs (scene x replicate x algorithm), each with its concrete
scenario file. Deterministic: the same campaign file, base scenario and campaign seed give
the same files byte for byte, whoever expands them and in whatever order."""

from __future__ import annotations

import copy
import hashlib
import json
import os
import shutil
import subprocess
from dataclasses import asdict, dataclass, field
from typing import Any, Optional

from . import TOOL_VERSION
from . import distributions as dist
from . import geometry
from . import scenario_toml
from .spec import Campaign, CampaignError, display_path, repo_root

PLAN_FILE = "plan.json"
SOURCE_PATHS = ("CMakeLists.txt", "CMakePresets.json", "cmake", "can_protocol", "firmware", "hal",
                "sim_host", "scenarios", "tools")
SCENARIO_DIR = "scenarios"


@dataclass
class Run:
    id: str
    scene: int
    replicate: int
    algorithm: str
    scenario: str                 # path relative to the campaign directory
    digest: str                   # SHA-256 of the scenario file
    duration_s: float
    params: dict[str, Any] = field(default_factory=dict)   # sampled and derived, by name


@dataclass
class Scene:
    index: int
    params: dict[str, Any]
    runs: list[Run]
    texts: dict[str, str]         # run id -> scenario file text


def scene_width(campaign: Campaign) -> int:
    return max(5, len(str(campaign.scenes - 1)))


def run_id(campaign: Campaign, scene: int, replicate: int, algorithm: str) -> str:
    return f"s{scene:0{scene_width(campaign)}d}-r{replicate}-{algorithm}"


def parse_run_id(campaign: Campaign, rid: str) -> tuple[int, int, str]:
    try:
        s, r, a = rid.split("-", 2)
        scene, rep = int(s[1:]), int(r[1:])
        if not (s[0] == "s" and r[0] == "r"):
            raise ValueError
    except (ValueError, IndexError):
        raise CampaignError(f"{rid!r} is not a run id (like s00042-r0-dfrpsr)") from None
    if not 0 <= scene < campaign.scenes or not 0 <= rep < campaign.replicates:
        raise CampaignError(f"{rid}: the campaign has scenes 0..{campaign.scenes - 1} and "
                            f"replicates 0..{campaign.replicates - 1}")
    return scene, rep, a


def _fmt(v: Any) -> str:
    return scenario_toml.value(v)


def build_scene(c: Campaign, index: int) -> Scene:
    """Scene INDEX of campaign C: its parameters and one scenario text per run.
    geometry.GeometryError or CampaignError when the sampled values make no valid scene."""
    params = dist.sample_all(c.parameters(), c.seed, index, c.fixed_value)
    s = copy.deepcopy(c.base)
    notes: dict[tuple, str] = {}
    if c.generator == "gap":
        s.pop("obstacle", None)
        s.setdefault("mission", {}).pop("route", None)
    for name in c.vary:
        table, key = name.split(".", 1)
        if not isinstance(s.setdefault(table, {}), dict):
            raise CampaignError(f"{c.shown}:{c.lines.get(name, 0)}: vary.{name}: the base "
                                f"scenario's {table} is not a table")
        s[table][key] = params[name]
        notes[(table, key)] = f"campaign line {c.lines.get(name, 0)}"
    for b in c.blocks:
        if not params[f"{b.table}[{b.index}].present"]:
            continue
        arr = s.setdefault(b.table, [])
        if not isinstance(arr, list):
            raise CampaignError(f"{c.shown}: vary.{b.table}: the base scenario's {b.table} is "
                                "a table, not an array of tables")
        arr.append({k: params[f"{b.table}[{b.index}].{k}"] for k in b.keys})
        for k in b.keys:
            notes[(b.table, len(arr) - 1, k)] = \
                f"campaign line {c.lines.get(f'{b.table}[{b.index}].{k}', 0)}"
    derived: dict[str, Any] = {}
    if c.generator == "gap":
        g = {k: params.get(f"geometry.{k}", v) for k, v in geometry.DEFAULTS.items()}
        g["_duration_varied"] = "run.duration_s" in c.vary
        try:
            derived = geometry.build(g, s)
        except geometry.GeometryError as e:
            raise geometry.GeometryError(f"scene {index}: {e}") from None
        for i, o in enumerate(s["obstacle"]):
            notes[("obstacle", i, "vertices")] = "geometry"
        notes[("mission", "route")] = "geometry"
        notes[("swarm", "heading_deg")] = "geometry"
        if not g["_duration_varied"]:
            notes[("run", "duration_s")] = "geometry"
    params.update(derived)

    runs, texts = [], {}
    algorithms = c.algorithms or [params["run.algorithm"]]
    sampled = ", ".join(f"{n} = {_fmt(params[n])}" for n in c.varied())
    if c.generator == "gap" and not params.get("geometry.second_gap", geometry.DEFAULTS["second_gap"]):
        # Drawn but unused: None in the results, so the breakdowns count only scenes that
        # have a second gap (the scenario file is the same either way).
        for k in geometry.SPEC:
            if k.startswith("second_gap_") and f"geometry.{k}" in params:
                params[f"geometry.{k}"] = None
    for rep in range(c.replicates):
        if "run.seed" in c.vary:
            seed = params["run.seed"]
        else:
            seed = dist.stream_int(c.seed, index, f"run.seed/r{rep}")
        for alg in algorithms:
            rid = run_id(c, index, rep, alg)
            doc = copy.deepcopy(s)
            doc.setdefault("scenario", {})
            doc["scenario"]["name"] = f"{c.name}-{rid}"
            doc["scenario"]["description"] = f"campaign {c.name}, scene {index}" + (
                f": {sampled}" if sampled else "")
            run = doc.setdefault("run", {})
            run["seed"] = seed
            run["algorithm"] = alg
            n = dict(notes)
            n[("run", "seed")] = "campaign seed stream" if "run.seed" not in c.vary else \
                n.get(("run", "seed"), "")
            # Keys the campaign sets go first in their tables, as a reader expects them.
            doc["scenario"] = {"name": doc["scenario"]["name"],
                               "description": doc["scenario"]["description"],
                               **{k: v for k, v in doc["scenario"].items()
                                  if k not in ("name", "description")}}
            header = [
                f"Generated by tools/swarm_campaign.py (campaign tool {TOOL_VERSION}); do not "
                "edit. Regenerate with:",
                f"  tools/swarm_campaign.py scenario {c.shown} {rid}",
                f"campaign {c.name}: file {c.shown}, seed {c.seed}, scene {index}, "
                f"replicate {rep}, algorithm {alg}",
                f"base scenario: {c.base_shown}",
            ]
            text = scenario_toml.write(doc, header, n)
            digest = hashlib.sha256(text.encode()).hexdigest()
            runs.append(Run(id=rid, scene=index, replicate=rep, algorithm=alg,
                            scenario=f"{SCENARIO_DIR}/{rid}.toml", digest=digest,
                            duration_s=float(doc["run"].get("duration_s", 120.0)),
                            params={k: params[k] for k in sorted(params)}))
            texts[rid] = text
    return Scene(index, params, runs, texts)


def git_identity() -> dict[str, Any]:
    root = repo_root()
    try:
        head = subprocess.run(["git", "-C", root, "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=30).stdout.strip()
        # Uncommitted changes that can change a run: the code, the scenarios, the build (not
        # docs, where generated reports land).
        dirty = subprocess.run(["git", "-C", root, "status", "--porcelain", "--untracked-files=no",
                                "--", *SOURCE_PATHS], capture_output=True, text=True,
                               timeout=30).stdout.strip() != ""
    except (OSError, subprocess.SubprocessError):
        head, dirty = "", False
    return {"commit": head or "unknown", "dirty": dirty}


def file_digest(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def expand(c: Campaign, out_dir: str, sim: str, limit: Optional[int] = None,
           force: bool = False) -> dict[str, Any]:
    """Writes OUT_DIR/plan.json and OUT_DIR/scenarios/*.toml; returns the plan. An existing
    plan of the same campaign is kept (its scenario files are rewritten identically); one of
    another campaign is an error unless FORCE."""
    scenes = c.scenes if limit is None else min(limit, c.scenes)
    plan_path = os.path.join(out_dir, PLAN_FILE)
    if os.path.exists(plan_path):
        old = load_plan(out_dir)
        same = (old["campaign"]["digest"] == c.digest and
                old["campaign"]["base_digest"] == hashlib.sha256(c.base_text.encode()).hexdigest()
                and old["tool_version"] == TOOL_VERSION and old["campaign"]["scenes_planned"] == scenes)
        if not same and not force:
            raise CampaignError(
                f"{display_path(out_dir)} holds a plan of another campaign file, base scenario, "
                f"tool version or --limit ({old['campaign']['file']}); choose another --out, or "
                "--force to replan it (finished runs whose scenario file is unchanged are kept, "
                "so a campaign can grow)")
        if not same:
            shutil.rmtree(os.path.join(out_dir, SCENARIO_DIR), ignore_errors=True)
    os.makedirs(os.path.join(out_dir, SCENARIO_DIR), exist_ok=True)
    runs: list[Run] = []
    skipped = []
    for i in range(scenes):
        try:
            sc = build_scene(c, i)
        except geometry.GeometryError as e:
            # Conditioning on a valid scene: reported, never silently (report "Runs").
            skipped.append({"scene": i, "reason": str(e)})
            continue
        for r in sc.runs:
            path = os.path.join(out_dir, r.scenario)
            _write_if_changed(path, sc.texts[r.id])
            runs.append(r)
    if not runs:
        raise CampaignError(f"{c.shown}: no scene can be built; scene 0: "
                            f"{skipped[0]['reason'] if skipped else '?'}")
    params = c.parameters()
    software = {**git_identity(), "simulator": display_path(sim),
                "simulator_digest": file_digest(sim) if os.path.exists(sim) else "missing"}
    if os.path.exists(plan_path):
        # The runs already made came from this simulator binary: keep the commit it was
        # recorded with (a later commit that leaves the binary alone changes nothing).
        old_sw = load_plan(out_dir).get("software", {})
        if old_sw.get("simulator_digest") == software["simulator_digest"]:
            software = old_sw
    plan = {
        "tool_version": TOOL_VERSION,
        "campaign": {
            "name": c.name, "description": c.description, "file": c.shown, "digest": c.digest,
            "seed": c.seed, "scenes": c.scenes, "scenes_planned": scenes,
            "replicates": c.replicates, "algorithms": c.algorithms or ["(varied)"],
            "base": c.base_shown, "base_digest": hashlib.sha256(c.base_text.encode()).hexdigest(),
            "generator": c.generator,
        },
        "software": software,
        "expanded_by": git_identity(),
        "parameters": {n: params[n].describe() for n in params},
        "varied": c.varied(),
        "report_bins": c.bins,
        "skipped": skipped,
        "runs": [asdict(r) for r in runs],
    }
    _write_if_changed(os.path.join(out_dir, "campaign.toml"), c.text)
    _write_if_changed(os.path.join(out_dir, "base.toml"), c.base_text)
    _write_if_changed(plan_path, json.dumps(plan, indent=1, sort_keys=True) + "\n")
    return plan


def _write_if_changed(path: str, text: str) -> None:
    try:
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return
    except OSError:
        pass
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def load_plan(out_dir: str) -> dict[str, Any]:
    path = os.path.join(out_dir, PLAN_FILE)
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise CampaignError(f"{display_path(path)}: cannot open ({e.strerror}): not a campaign "
                            "directory (run `swarm_campaign.py run` or `expand` first)") from None
    except json.JSONDecodeError as e:
        raise CampaignError(f"{display_path(path)}: broken plan ({e})") from None
