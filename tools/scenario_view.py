"""A scenario file as the figures and the replay page see it: its obstacles, route and name.

Shared by tools/swarm_report.py and tools/replay/run_data.py, so that both draw the same
obstacles from the same file and say the same thing about a file they cannot use. The
simulator's own reader (sim_host/src/scenario.cpp) is the authority on what a scenario means;
this one only draws it, so it skips what it cannot draw and says why (`note`).
"""

import math
import traceback
import sys


class InputError(Exception):
    """Missing or unusable input: exit status 2."""


def number(v):
    """v as a float if it is a finite number (not a bool), else None."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def point(p):
    """[x, y] as a tuple of floats, or None if it is not two finite numbers."""
    if isinstance(p, list) and len(p) == 2 and number(p[0]) is not None \
            and number(p[1]) is not None:
        return (float(p[0]), float(p[1]))
    return None


def read(path):
    """The parsed TOML of a scenario file; InputError if it cannot be opened or parsed."""
    import tomllib
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except OSError as e:
        raise InputError(f"cannot open scenario {path}: {e.strerror}") from e
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"scenario {path}: {e}") from e


def obstacles(sc, path, note):
    """[(name, [(x, y), ...])] of every [[obstacle]] with at least three usable vertices; the
    others are noted and left out."""
    out = []
    obs = sc.get("obstacle", [])
    if not isinstance(obs, list):
        note(f"{path}: [[obstacle]] is not an array of tables; no obstacles drawn")
        obs = []
    for i, ob in enumerate(obs):
        verts = ob.get("vertices") if isinstance(ob, dict) else None
        pts = [point(p) for p in verts] if isinstance(verts, list) else []
        if len(pts) < 3 or any(p is None for p in pts):
            note(f"{path}: obstacle[{i}] has no usable vertices; not drawn")
            continue
        name = ob.get("name") if isinstance(ob.get("name"), str) and ob.get("name") else \
            f"obstacle[{i}]"
        out.append((name, pts))
    return out


def route(sc):
    """The mission's waypoints that are points."""
    mission = sc.get("mission") if isinstance(sc.get("mission"), dict) else {}
    r = mission.get("route", [])
    return [p for p in (point(q) for q in r) if p is not None] if isinstance(r, list) else []


def check_name(sc, path, metrics, note):
    """Note a scenario file whose name is not the one metrics.json was written by."""
    name = sc.get("scenario", {}).get("name") if isinstance(sc.get("scenario"), dict) else None
    mname = metrics.get("scenario") if isinstance(metrics, dict) else None
    if isinstance(name, str) and isinstance(mname, str) and name != mname:
        note(f'scenario file {path} is "{name}" but metrics.json says "{mname}"')


def run_main(main, prog):
    """Exit with main()'s status: 130 on Ctrl-C, 1 with the traceback on anything unexpected."""
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
    except SystemExit:
        raise
    except BaseException:  # noqa: BLE001 - last resort: exit status 1 with the traceback
        traceback.print_exc()
        print(f"{prog}: error: unexpected failure (see the traceback above)", file=sys.stderr)
        sys.exit(1)
