"""The paper's family of scenes: two blocks with a gap between them (and optionally a second
pair further on), a start well before them and a destination beyond, so the only way is
through the gap. With its defaults it rebuilds scenarios/paper.toml's obstacles and route.

Frames: the route frame has its origin at the leader's start, x along the route, y to its
left. A gap's own frame has its origin at the gap's centre, u along the gap's axis (the
direction of passage), v across it. `approach_deg` turns the gap's frame against the route
frame (the swarm meets the gap obliquely); `heading_deg` turns the whole scene about the start.

    block_reach_m (R)         left block: v from +w/2 to R - c_y (its outer end R left of the route)
    ^ y (left)   +-----+      c_y = +offset (side left) or -offset (side right)
    |            |     |      w = gap_width_m, the distance between the blocks' inner faces
    |  start     +-----+ <- gap centre (gap_distance_m + depth_m / 2, c_y)
    o--------->  +-----+                                                ---> destination
                 |     |      right block: v from -(R + c_y) to -w/2
                 +-----+

Every value below is a parameter of [geometry] in a campaign file (docs/CAMPAIGN.md).
"""

from __future__ import annotations

import math
from typing import Any, Optional

# name: (default, what, check) with check(value) -> problem or None. Defaults: the paper
# (scenarios/paper.toml: blocks 10 m deep at x = 106 m, gap 8 m wide centred 5 m right of the
# route, start at x = 59.5 m, blocks reaching 35 m to either side, destination at x = 280 m).
_POS = (lambda v: None if _num(v) and v > 0 else "must be a number above 0")
_NONNEG = (lambda v: None if _num(v) and v >= 0 else "must be a number, 0 or more")
_SIDE = (lambda v: None if v in ("left", "right") else 'must be "left" or "right"')
_BOOL = (lambda v: None if isinstance(v, bool) else "must be true or false")
_AUTO_POS = (lambda v: None if v == "auto" or (_num(v) and v > 0)
             else 'must be "auto" or a number above 0')


def _angle(limit: float):
    return lambda v: None if _num(v) and -limit <= v <= limit else \
        f"must be a number between -{limit:g} and {limit:g}"


SPEC: dict[str, tuple[Any, str, Any]] = {
    "gap_width_m": (8.0, "distance between the two blocks' inner faces", _POS),
    "gap_offset_m": (5.0, "how far the gap's centre lies to the side of the route", _NONNEG),
    "gap_side": ("right", 'the side of the route the gap lies on: "left" or "right"', _SIDE),
    "approach_deg": (0.0, "angle of the gap's axis against the route, counter-clockwise",
                     _angle(60)),
    "depth_m": (10.0, "the blocks' depth along the gap's axis", _POS),
    "gap_distance_m": (46.5, "from the leader's start to the gap's entrance, along the route",
                       _POS),
    "block_reach_m": ("auto", "how far each block reaches to the side of the route; auto: "
                      "beyond the V's half-width and the gap by 18 m", _AUTO_POS),
    "second_gap": (False, "a second pair of blocks further on", _BOOL),
    "second_gap_distance_m": (64.0, "from the first blocks' exit to the second's entrance",
                              _POS),
    "second_gap_width_m": (8.0, "the second gap's width", _POS),
    "second_gap_offset_m": (5.0, "the second gap's offset from the route", _NONNEG),
    "second_gap_side": ("left", "the second gap's side", _SIDE),
    "second_gap_approach_deg": ("same", 'the second gap\'s approach angle; "same": as '
                                "approach_deg (parallel walls)",
                                lambda v: None if v == "same" else _angle(60)(v)),
    "second_gap_depth_m": (10.0, "the second blocks' depth", _POS),
    "run_out_m": ("auto", "from the last block's far side to the destination; auto: 164 m "
                  "(the paper) or, for long swarms, the queue's length or the V's depth + 40 m",
                  _AUTO_POS),
    "duration_margin_s": (30.0, "simulated time beyond the leader's route and a detour around "
                          "each pair of blocks at cruise speed and the tail's catch-up (vary "
                          "run.duration_s to set the duration itself)", _NONNEG),
    "heading_deg": (0.0, "turns the whole scene about the start", _angle(360)),
}
DEFAULTS = {k: v[0] for k, v in SPEC.items()}
REACH_MARGIN_M = 18.0      # the paper: blocks reach 35 m for a V 17.2 m wide each side
PAPER_RUN_OUT_M = 164.0    # the paper: destination 164 m beyond the blocks
LONG_SWARM_RUN_OUT_M = 40.0
# Scenario keys the generator reads: the base scenario must state them (the simulator's
# defaults live only in the simulator) or the campaign must vary them.
NEEDS = ("swarm.agents", "swarm.spacing_m", "swarm.v_angle_deg", "swarm.start",
         "mission.cruise_speed_mps", "vehicle.max_speed_mps", "dfrpsr.queue_spacing_m",
         "dfrpsr.safe_dist_m", "sensor.range_m", "safety.clearance_m")
MAX_COORDINATE_M = 5000.0  # the scenario format's limit
# What build() derives, beside the sampled values (results and breakdowns know them by name).
DERIVED = ("geometry.block_reach_m", "geometry.run_out_m", "geometry.route_length_m",
           "geometry.route_blocked", "geometry.below_safe_dist", "geometry.v_half_width_m")


class GeometryError(ValueError):
    """A scene that cannot be built from the sampled values: the message says why."""


def _num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_domain(key: str, d) -> Optional[str]:
    """Checks what a distribution can produce against the key's valid values (load time)."""
    from .distributions import support
    s = support(d)
    if s is None:
        return None
    values, interval = s
    check = SPEC[key][2]
    for v in values:
        problem = check(v)
        if problem:
            return f"{problem} (the distribution can give {v!r})"
    if interval is not None:
        for v in interval:
            probe = v if math.isfinite(v) else math.copysign(1e300, v)
            problem = check(probe)
            if problem:
                return f"{problem} (the distribution reaches {v:g})"
    return None


# --- small plane geometry ------------------------------------------------------------------------
def _rot(p, a):
    c, s = math.cos(a), math.sin(a)
    return (c * p[0] - s * p[1], s * p[0] + c * p[1])


def _seg_dist(p, a, b) -> float:
    ax, ay = b[0] - a[0], b[1] - a[1]
    L2 = ax * ax + ay * ay
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / L2))
    return math.hypot(p[0] - a[0] - t * ax, p[1] - a[1] - t * ay)


def _inside(p, poly) -> bool:
    inside = False
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if x > p[0]:
                inside = not inside
    return inside


def point_polygon_distance(p, poly) -> float:
    """Distance from P to polygon POLY; 0 inside."""
    if _inside(p, poly):
        return 0.0
    return min(_seg_dist(p, poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly)))


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _segments_cross(a, b, c, d) -> bool:
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    d3, d4 = _cross(a, b, c), _cross(a, b, d)
    return ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0))


def polygon_distance(p, q) -> float:
    """Distance between two polygons; 0 when they overlap."""
    if any(_inside(v, q) for v in p) or any(_inside(v, p) for v in q):
        return 0.0
    for i in range(len(p)):
        for j in range(len(q)):
            if _segments_cross(p[i], p[(i + 1) % len(p)], q[j], q[(j + 1) % len(q)]):
                return 0.0
    return min(min(point_polygon_distance(v, q) for v in p),
               min(point_polygon_distance(v, p) for v in q))


def segment_hits_polygon(a, b, poly) -> bool:
    if _inside(a, poly) or _inside(b, poly):
        return True
    return any(_segments_cross(a, b, poly[i], poly[(i + 1) % len(poly)])
               for i in range(len(poly)))


# --- the V ------------------------------------------------------------------------------------
def slot_offset(slot: int, spacing: float, v_angle_deg: float) -> tuple[float, float]:
    """(forward, left) of V slot SLOT behind the leader: scenarios/README.md's rule (even slots
    left, odd right, slot k at k // 2 spacings back along its leg); fw::slot_offset() is the
    source of truth and the simulator rejects a start that breaks separation or clearance."""
    if slot <= 1:
        return (0.0, 0.0)
    rank = slot // 2
    a = math.radians(v_angle_deg)
    back = rank * spacing * math.cos(a)
    side = rank * spacing * math.sin(a)
    return (-back, side if slot % 2 == 0 else -side)


def _gap_blocks(cx, cy, width, depth, reach, approach_deg):
    """The two blocks of one gap in the route frame, as (name suffix, vertices)."""
    a = math.radians(approach_deg)
    left_v = reach - cy     # how far the left block reaches from the gap's centre
    right_v = reach + cy
    h = width / 2.0
    if left_v < h + 1.0 or right_v < h + 1.0:
        raise GeometryError(f"block_reach_m {reach:g} leaves no room for a block beside a "
                            f"{width:g} m gap {abs(cy):g} m to the side")
    blocks = []
    for name, v0, v1 in (("left block", h, left_v), ("right block", -right_v, -h)):
        local = [(-depth / 2, v0), (depth / 2, v0), (depth / 2, v1), (-depth / 2, v1)]
        pts = []
        for p in local:
            r = _rot(p, a)
            pts.append((cx + r[0], cy + r[1]))
        blocks.append((name, pts))
    return blocks


def build(g: dict[str, Any], s: dict[str, Any]) -> dict[str, Any]:
    """Writes the scene into scenario S (obstacles, route, heading, duration unless S's
    run.duration_s was varied, marked by g['_duration_varied']) and returns the derived
    values (for the breakdown tables). GeometryError when the sampled values make no scene."""
    def get(name):
        table, key = name.split(".")
        try:
            return s[table][key]
        except KeyError:
            raise GeometryError(f"the gap generator needs {name}: state it in the base "
                                "scenario or vary it") from None

    n = int(get("swarm.agents"))
    spacing = float(get("swarm.spacing_m"))
    v_angle = float(get("swarm.v_angle_deg"))
    start = get("swarm.start")
    cruise = float(get("mission.cruise_speed_mps"))
    vmax = float(get("vehicle.max_speed_mps"))
    queue_spacing = float(get("dfrpsr.queue_spacing_m"))
    safe_dist = float(get("dfrpsr.safe_dist_m"))
    sensor_range = float(get("sensor.range_m"))
    clearance = float(get("safety.clearance_m"))
    for k, v in g.items():
        if k in SPEC:
            problem = SPEC[k][2](v)
            if problem:
                raise GeometryError(f"geometry.{k} = {v!r}: {problem}")

    # The V's size decides how far the blocks must reach and how long the run-out is.
    ranks = n // 2
    half_width = ranks * spacing * math.sin(math.radians(v_angle))
    v_depth = ranks * spacing * math.cos(math.radians(v_angle))
    queue_length = (n - 1) * queue_spacing

    def centre_y(offset, side):
        return float(offset) * (1.0 if side == "left" else -1.0)

    gaps = [(float(g["gap_distance_m"]), float(g["gap_width_m"]),
             centre_y(g["gap_offset_m"], g["gap_side"]), float(g["depth_m"]),
             float(g["approach_deg"]))]
    if g["second_gap"]:
        first_exit = gaps[0][0] + gaps[0][3]
        gaps.append((first_exit + float(g["second_gap_distance_m"]),
                     float(g["second_gap_width_m"]),
                     centre_y(g["second_gap_offset_m"], g["second_gap_side"]),
                     float(g["second_gap_depth_m"]),
                     float(g["approach_deg"] if g["second_gap_approach_deg"] == "same"
                           else g["second_gap_approach_deg"])))
    if g["block_reach_m"] == "auto":
        reach = max([half_width] + [abs(cy) + w / 2.0 for _, w, cy, _, _ in gaps]) + REACH_MARGIN_M
        reach = math.ceil(reach * 10.0) / 10.0
    else:
        reach = float(g["block_reach_m"])

    blocks = []
    for i, (entrance, width, cy, depth, approach) in enumerate(gaps):
        suffix = "" if len(gaps) == 1 else f" {i + 1}"
        for name, pts in _gap_blocks(entrance + depth / 2.0, cy, width, depth, reach, approach):
            blocks.append((name + suffix, pts))
    if len(gaps) == 2:
        d = min(polygon_distance(p, q) for _, p in blocks[:2] for _, q in blocks[2:])
        if d < 1.0:
            raise GeometryError(f"the second gap's blocks come within {d:.2f} m of the first's "
                                "(raise second_gap_distance_m or lower the approach angles)")

    far = max(x for _, pts in blocks for x, _ in pts)
    if g["run_out_m"] == "auto":
        run_out = max(PAPER_RUN_OUT_M, queue_length + LONG_SWARM_RUN_OUT_M,
                      v_depth + LONG_SWARM_RUN_OUT_M)
    else:
        run_out = float(g["run_out_m"])
    destination = (round(far + run_out, 6), 0.0)

    # The starting V: clear of the blocks, and the leader sees nothing yet (the paper's leader
    # detects the blocks in flight).
    for _, pts in blocks:
        d = point_polygon_distance((0.0, 0.0), pts)
        if d <= sensor_range:
            raise GeometryError(f"the leader starts {d:.1f} m from a block, within its sensor "
                                f"range {sensor_range:g} m (raise gap_distance_m)")
    for slot in range(2, n + 1):
        p = slot_offset(slot, spacing, v_angle)
        for name, pts in blocks:
            d = point_polygon_distance(p, pts)
            if d < clearance + 1.0:
                raise GeometryError(f"agent {slot} starts {d:.1f} m from the {name} "
                                    f"(raise gap_distance_m or lower approach_deg)")
    # The V hovering at the destination must be clear of the blocks too.
    for slot in range(1, n + 1):
        f, l = slot_offset(slot, spacing, v_angle)
        p = (destination[0] + f, l)
        for name, pts in blocks:
            d = point_polygon_distance(p, pts)
            if d < clearance + 1.0:
                raise GeometryError(f"slot {slot} of the V at the destination is {d:.1f} m from "
                                    f"the {name} (raise run_out_m)")
    route_blocked = any(segment_hits_polygon((0.0, 0.0), destination, pts) for _, pts in blocks)

    # Into the world frame: turn by heading_deg about the start.
    heading = float(g["heading_deg"])
    hr = math.radians(heading)

    def world(p):
        r = _rot(p, hr)
        return [round(start[0] + r[0], 6), round(start[1] + r[1], 6)]

    obstacles = [{"name": name, "vertices": [world(p) for p in pts]} for name, pts in blocks]
    route = [world(destination)]
    for pt in [q for o in obstacles for q in o["vertices"]] + route:
        if abs(pt[0]) > MAX_COORDINATE_M or abs(pt[1]) > MAX_COORDINATE_M:
            raise GeometryError(f"a point of the scene, {pt}, lies beyond +-{MAX_COORDINATE_M:g} m")

    s["obstacle"] = obstacles
    s.setdefault("mission", {})["route"] = route
    s["swarm"]["heading_deg"] = heading
    route_length = math.hypot(destination[0], destination[1])
    # Time enough that "destination reached" measures the swarm, not the run's length: the
    # route at cruise speed, plus a detour around each pair of blocks (a gap below Safe_dist
    # is one obstacle, to be flown around: out to the blocks' reach and back), plus the
    # queue's tail catching up with its slot at full speed, plus a margin.
    detour = 2.0 * reach * len(gaps)
    duration = ((route_length + detour) / cruise + (queue_length + v_depth) / vmax +
                float(g["duration_margin_s"]))
    duration = math.ceil(duration / 10.0) * 10.0  # whole tens of seconds, whole ticks
    if not g.get("_duration_varied"):
        s.setdefault("run", {})["duration_s"] = duration
    return {
        "geometry.block_reach_m": reach,
        "geometry.run_out_m": round(run_out, 6),
        "geometry.route_length_m": round(route_length, 6),
        "geometry.route_blocked": route_blocked,
        "geometry.below_safe_dist": float(g["gap_width_m"]) < safe_dist,
        "geometry.v_half_width_m": round(half_width, 6),
    }
