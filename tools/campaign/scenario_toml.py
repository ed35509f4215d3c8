"""Writes a scenario (a dict as tomllib reads it) as a TOML file in the scenario format's
layout: one key per line, so the simulator's file:line:key errors point at one value. The
simulator validates what is written; this module only makes it syntactically TOML."""

from __future__ import annotations

import json
import math
import re
from typing import Any

# The order of scenarios/*.toml; other tables follow in their own order.
TABLE_ORDER = ("scenario", "run", "swarm", "vehicle", "mission", "sensor", "localization",
               "bus", "dfrpsr", "safety")
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".eEn") else r + ".0"
    if isinstance(v, str):
        return json.dumps(v)  # JSON's escapes are TOML basic-string escapes
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML: {v!r}")


def write(doc: dict[str, Any], header: list[str], notes: dict[tuple, str]) -> str:
    """The TOML text of DOC. HEADER lines become leading comments; NOTES maps (table, key) or
    (table, index, key) to a comment at the end of that key's line (where a value came from)."""
    out = [f"# {h}" if h else "#" for h in header]
    plain = [t for t in TABLE_ORDER if isinstance(doc.get(t), dict)]
    plain += [t for t, v in doc.items() if isinstance(v, dict) and t not in TABLE_ORDER]
    arrays = [t for t, v in doc.items() if isinstance(v, list)]
    for t, v in doc.items():
        if not isinstance(v, (dict, list)):
            raise TypeError(f"top-level key {t!r} is not a table")

    def line(k, v, note):
        s = f"{key(k)} = {value(v)}"
        return s + (f"  # {note}" if note else "")

    for t in plain:
        out += ["", f"[{key(t)}]"]
        for k, v in doc[t].items():
            out.append(line(k, v, notes.get((t, k))))
    for t in arrays:
        for i, block in enumerate(doc[t]):
            out += ["", f"[[{key(t)}]]"]
            for k, v in block.items():
                out.append(line(k, v, notes.get((t, i, k))))
    return "\n".join(out) + "\n"
