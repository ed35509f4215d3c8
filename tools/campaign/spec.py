"""The campaign file (TOML): what is flown, how often, and what varies. Format: docs/CAMPAIGN.md.

Errors name the file, the line and the key, like the simulator's scenario errors:
    campaigns/x.toml:12: vary.swarm.agents: unknown distribution key 'unifrom' (...)
"""

from __future__ import annotations

import difflib
import hashlib
import os
import re
import tomllib
from dataclasses import dataclass, field
from typing import Any, Optional

from . import distributions as dist
from . import geometry

ALGORITHMS = ("dfrpsr", "sense_avoid")
GENERATORS = ("gap", "none")
CAMPAIGN_KEYS = ("name", "description", "seed", "scenes", "replicates", "algorithms", "base",
                 "generator")
TOP_TABLES = ("campaign", "geometry", "vary", "report")
REPORT_KEYS = ("bins",)
# Keys the campaign itself decides (per run), never varied.
OWNED = {"scenario.name": "the campaign names every scenario",
         "run.algorithm": "set [campaign] algorithms instead (every scene is flown by each)"}
# Keys the gap generator decides from [geometry].
GAP_OWNED = {"mission.route": "the generator puts the destination beyond the blocks",
             "swarm.heading_deg": "vary geometry.heading_deg (it turns the whole scene)",
             "obstacle": "the generator builds the blocks from [geometry]"}
MAX_SCENES = 10_000_000
MAX_REPLICATES = 1000


class CampaignError(Exception):
    """A campaign file that cannot be used: the message is file:line: key: what."""


def repo_root() -> str:
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def display_path(path: str) -> str:
    """PATH relative to the repository when inside it (reports and commands read the same
    wherever the campaign ran), else absolute."""
    a = os.path.abspath(path)
    root = repo_root()
    if a == root or a.startswith(root + os.sep):
        return os.path.relpath(a, root)
    return a


class Locator:
    """Line numbers of tables and keys in a TOML text (tomllib keeps no positions)."""

    _header = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
    _key = re.compile(r"^\s*([A-Za-z0-9_\-.\"' ]+?)\s*=")

    def __init__(self, text: str):
        self.keys: dict[tuple[str, Optional[int]], int] = {}
        self.tables: dict[tuple[str, Optional[int]], int] = {}
        counts: dict[str, int] = {}
        table, index = "", None
        for no, line in enumerate(text.splitlines(), 1):
            m = self._header.match(line)
            if m:
                table = _norm(m.group(2))
                if m.group(1) == "[[":
                    index = counts.get(table, 0)
                    counts[table] = index + 1
                else:
                    index = None
                self.tables.setdefault((table, index), no)
                continue
            m = self._key.match(line)
            if m:
                full = ".".join(p for p in (table, _norm(m.group(1))) if p)
                self.keys.setdefault((full, index), no)

    def line(self, path: str, index: Optional[int] = None) -> Optional[int]:
        """The line of key PATH ("vary.swarm.agents"), else of its nearest table header."""
        if (path, index) in self.keys:
            return self.keys[(path, index)]
        p = path
        while p:
            if (p, index) in self.tables:
                return self.tables[(p, index)]
            p = p.rpartition(".")[0]
        return None


def _norm(key: str) -> str:
    return ".".join(part.strip().strip("\"'") for part in key.split("."))


def _suggest(name: str, known) -> str:
    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


@dataclass
class Block:
    """One [[vary.TABLE]] block: appended to the scenario's [[TABLE]] array when present."""
    table: str
    index: int
    keys: dict[str, dist.Distribution]
    present: dist.Distribution


@dataclass
class Campaign:
    path: str                   # as given
    shown: str                  # repository-relative when inside it
    text: str
    digest: str                 # SHA-256 of the file
    name: str
    description: str
    seed: int
    scenes: int
    replicates: int
    algorithms: list[str]       # every scene flown by each (paired); empty: run.algorithm varies
    base_path: str              # resolved
    base_shown: str
    base: dict
    base_text: str
    generator: str
    geometry: dict[str, dist.Distribution] = field(default_factory=dict)   # "geometry.KEY"
    vary: dict[str, dist.Distribution] = field(default_factory=dict)       # "TABLE.KEY"
    blocks: list[Block] = field(default_factory=list)
    lines: dict[str, int] = field(default_factory=dict)                    # parameter -> line
    bins: dict[str, list[float]] = field(default_factory=dict)  # report: breakdown edges

    def parameters(self) -> dict[str, dist.Distribution]:
        """Every sampled parameter (geometry and scenario keys) by its name."""
        out = dict(self.geometry)
        out.update(self.vary)
        for b in self.blocks:
            out[f"{b.table}[{b.index}].present"] = b.present
            for k, d in b.keys.items():
                out[f"{b.table}[{b.index}].{k}"] = d
        return out

    def varied(self) -> list[str]:
        """Names of the parameters that are not constant, in file order."""
        return [n for n, d in self.parameters().items() if not d.is_constant()]

    def fixed_value(self, name: str) -> Any:
        """The value of a parameter that does not vary: from the base scenario, or the
        generator's default."""
        table, _, key = name.partition(".")
        if table == "geometry":
            return geometry.DEFAULTS[key]
        v = self.base.get(table, {})
        if isinstance(v, dict) and key in v:
            return v[key]
        raise CampaignError(f"{self.shown}: {name}: named by 'times' but neither varied nor set "
                            f"in the base scenario {self.base_shown}")


def load(path: str) -> Campaign:
    """Reads and checks a campaign file; CampaignError on the first problem found."""
    shown = display_path(path)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise CampaignError(f"{shown}: cannot open ({e.strerror})") from None
    text = raw.decode("utf-8", errors="replace")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+), column (\d+)", str(e))
        where = f"{m.group(1)}:{m.group(2)}" if m else "?"
        raise CampaignError(f"{shown}:{where}: {str(e).split(' (at')[0]}") from None
    loc = Locator(text)

    def fail(key: str, what: str, index: Optional[int] = None):
        line = loc.line(key, index)
        raise CampaignError(f"{shown}:{line}: {key}: {what}" if line else f"{shown}: {key}: {what}")

    for t in doc:
        if t not in TOP_TABLES:
            fail(t, "unknown table" + _suggest(t, TOP_TABLES))
    c = doc.get("campaign")
    if not isinstance(c, dict):
        raise CampaignError(f"{shown}: [campaign]: required table is missing")
    for k in c:
        if k not in CAMPAIGN_KEYS:
            fail(f"campaign.{k}", "unknown key" + _suggest(k, CAMPAIGN_KEYS))

    def need(key: str, types, what: str):
        if key not in c:
            fail(f"campaign.{key}", "required key is missing")
        v = c[key]
        if not isinstance(v, types) or isinstance(v, bool):
            fail(f"campaign.{key}", f"must be {what} (got {v!r})")
        return v

    name = need("name", str, "a string")
    if not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        fail("campaign.name", f"letters, digits, '_', '-' and '.' only (got {name!r}): it names "
                              "directories and scenarios")
    seed = need("seed", int, "an integer")
    if seed < 0:
        fail("campaign.seed", f"must be 0 or more (got {seed})")
    scenes = need("scenes", int, "an integer")
    if not 1 <= scenes <= MAX_SCENES:
        fail("campaign.scenes", f"must be between 1 and {MAX_SCENES} (got {scenes})")
    replicates = c.get("replicates", 1)
    if not isinstance(replicates, int) or isinstance(replicates, bool) or not (
            1 <= replicates <= MAX_REPLICATES):
        fail("campaign.replicates", f"must be an integer between 1 and {MAX_REPLICATES} "
                                    f"(got {replicates!r})")
    description = c.get("description", "")
    if not isinstance(description, str):
        fail("campaign.description", "must be a string")
    base_rel = need("base", str, "a string (the base scenario file)")
    generator_name = c.get("generator", "gap")
    if generator_name not in GENERATORS:
        fail("campaign.generator", f"must be one of {', '.join(GENERATORS)} (got {generator_name!r})")

    base_path = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), base_rel))
    try:
        with open(base_path, "rb") as f:
            base_text = f.read().decode("utf-8", errors="replace")
        base = tomllib.loads(base_text)
    except OSError as e:
        fail("campaign.base", f"cannot open {display_path(base_path)} ({e.strerror})")
    except tomllib.TOMLDecodeError as e:
        fail("campaign.base", f"{display_path(base_path)} is not valid TOML: {e}")

    camp = Campaign(path=path, shown=shown, text=text,
                    digest=hashlib.sha256(raw).hexdigest(), name=name, description=description,
                    seed=seed, scenes=scenes, replicates=replicates, algorithms=[],
                    base_path=base_path, base_shown=display_path(base_path), base=base,
                    base_text=base_text, generator=generator_name)

    # --- geometry -----------------------------------------------------------------------------
    g = doc.get("geometry", {})
    if not isinstance(g, dict):
        fail("geometry", "must be a table")
    if g and generator_name != "gap":
        fail("geometry", "belongs to generator = \"gap\"")
    for k, v in g.items():
        key = f"geometry.{k}"
        if k not in geometry.DEFAULTS:
            fail(key, "unknown key" + _suggest(k, geometry.DEFAULTS))
        d = _parse(v, key, fail)
        problem = geometry.check_domain(k, d)
        if problem:
            fail(key, problem)
        camp.geometry[key] = d
        camp.lines[key] = loc.line(key) or 0

    # --- vary ---------------------------------------------------------------------------------
    vary = doc.get("vary", {})
    if not isinstance(vary, dict):
        fail("vary", "must be a table")
    owned = dict(OWNED)
    if generator_name == "gap":
        owned.update(GAP_OWNED)
    for table, body in vary.items():
        if table in ("geometry", "campaign"):
            fail(f"vary.{table}", f"[{table}] is a table of its own, not a scenario table")
        if table in owned:
            fail(f"vary.{table}", f"cannot be varied: {owned[table]}")
        if isinstance(body, list):  # [[vary.TABLE]] blocks
            for i, blk in enumerate(body):
                keys = {}
                present = dist.Distribution("value", True)
                for k, v in blk.items():
                    key = f"vary.{table}.{k}"
                    if isinstance(v, dict) and not _is_dist(v):
                        fail(key, "a value inside a block must be a value or a distribution", i)
                    d = _parse(v, key, fail, i)
                    if k == "present":
                        if d.kind not in ("value", "bernoulli") or (
                                d.kind == "value" and not isinstance(d.args, bool)):
                            fail(key, "must be true, false or { bernoulli = p }", i)
                        present = d
                    else:
                        if d.times:
                            fail(key, "'times' is not supported inside a block", i)
                        keys[k] = d
                    camp.lines[f"{table}[{i}].{k}"] = loc.line(key, i) or 0
                camp.blocks.append(Block(table, i, keys, present))
            continue
        if not isinstance(body, dict):
            fail(f"vary.{table}", "must be a table of keys ([vary.TABLE]) or blocks "
                                  "([[vary.TABLE]])")
        for k, v in body.items():
            name = f"{table}.{k}"
            key = f"vary.{name}"
            if name in owned:
                fail(key, f"cannot be varied: {owned[name]}")
            if isinstance(v, dict) and not _is_dist(v):
                fail(key, "a scenario key's value must be a value or a distribution "
                          "(an inline table with one of: " + ", ".join(dist.KINDS) + ")")
            camp.vary[name] = _parse(v, key, fail)
            camp.lines[name] = loc.line(key) or 0

    # --- algorithms ----------------------------------------------------------------------------
    if "algorithms" in c:
        algs = c["algorithms"]
        if not (isinstance(algs, list) and algs and all(isinstance(a, str) for a in algs)):
            fail("campaign.algorithms", "must be a non-empty array of strings")
        for a in algs:
            if a not in ALGORITHMS:
                fail("campaign.algorithms", f"unknown algorithm {a!r}" + _suggest(a, ALGORITHMS))
        if len(set(algs)) != len(algs):
            fail("campaign.algorithms", "names an algorithm twice")
        camp.algorithms = list(algs)
    elif "run.algorithm" not in camp.vary:
        camp.algorithms = ["dfrpsr"]
    if "run.algorithm" in camp.vary and camp.algorithms:
        fail("vary.run.algorithm", "either vary run.algorithm or list [campaign] algorithms")
    if replicates > 1 and "run.seed" in camp.vary:
        fail("vary.run.seed", "with replicates > 1 the campaign draws one seed per replicate")

    # --- report -------------------------------------------------------------------------------
    rep = doc.get("report", {})
    if not isinstance(rep, dict):
        fail("report", "must be a table")
    for k in rep:
        if k not in REPORT_KEYS:
            fail(f"report.{k}", "unknown key" + _suggest(k, REPORT_KEYS))
    bins = rep.get("bins", {})
    if not isinstance(bins, dict):
        fail("report.bins", 'must be a table of edges: { "swarm.agents" = [2, 5, 9, 17, 33, 65] }')
    known = set(camp.parameters()) | set(geometry.DERIVED)
    for name, edges in bins.items():
        if name not in known:
            fail("report.bins", f"{name!r} is neither varied nor derived" + _suggest(name, known))
        if not (isinstance(edges, list) and len(edges) >= 2 and all(
                dist._is_number(e) for e in edges) and all(
                a < b for a, b in zip(edges, edges[1:]))):
            fail("report.bins", f"{name}: needs two or more increasing numbers (got {edges!r})")
        camp.bins[name] = edges

    # --- references ------------------------------------------------------------------------------
    params = camp.parameters()
    for n, d in params.items():
        for ref in d.references():
            if ref not in params:
                try:
                    v = camp.fixed_value(ref)
                except CampaignError:
                    fail(_key_of(n), f"'times' names {ref}: neither varied nor in the base "
                                     "scenario")
                if not dist._is_number(v):
                    fail(_key_of(n), f"'times' names {ref}, which is not a number ({v!r})")
    for n in params:  # cycles
        seen, cur = [n], n
        while params.get(cur) is not None and params[cur].times:
            cur = params[cur].times
            if cur in seen:
                fail(_key_of(n), "'times' references form a cycle: " + " -> ".join(seen + [cur]))
            seen.append(cur)
    return camp


def _key_of(param: str) -> str:
    return param if param.startswith("geometry.") else f"vary.{param}"


def _is_dist(v: dict) -> bool:
    return any(k in v for k in dist.KINDS)


def _parse(v: Any, key: str, fail, index: Optional[int] = None) -> dist.Distribution:
    try:
        return dist.parse(v)
    except dist.DistributionError as e:
        fail(key, str(e), index)
        raise AssertionError  # fail() raised
