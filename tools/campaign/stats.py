"""The statistics of a campaign report, from the standard library only (so a cluster node
without numpy can aggregate). tests/campaign/stats_test.py checks them against scipy and
published values."""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence

Z95 = 1.959963984540054  # the 0.975 quantile of the standard normal


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for K successes in N trials (Wilson 1927; Newcombe 1998, method 3).
    N = 0 gives the uninformative [0, 1]."""
    if n <= 0:
        return (0.0, 1.0)
    if not 0 <= k <= n:
        raise ValueError(f"wilson: {k} successes in {n} trials")
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2.0 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom
    # k = 0 and k = n give exactly 0 and 1; rounding would leave a hair outside.
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return (lo, hi)


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar test: B and C are the discordant pairs (one algorithm succeeded,
    the other failed); p = P(at least as unbalanced | each discordant pair is a fair coin)."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n
    return min(1.0, 2.0 * tail)


def quantile(values: Sequence[float], q: float) -> Optional[float]:
    """Linear interpolation between order statistics (numpy's default, R type 7)."""
    v = sorted(values)
    if not v:
        return None
    pos = q * (len(v) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def summary(values: Sequence[float]) -> dict[str, Any]:
    v = [x for x in values if x is not None]
    if not v:
        return {"n": 0}
    return {"n": len(v), "min": min(v), "p10": quantile(v, 0.1), "median": quantile(v, 0.5),
            "p90": quantile(v, 0.9), "max": max(v), "mean": sum(v) / len(v)}


def _nice(x: float) -> float:
    """X rounded to 2 significant digits (bin edges people can read)."""
    if x == 0 or not math.isfinite(x):
        return x
    e = math.floor(math.log10(abs(x))) - 1
    return round(x, -e) if e < 0 else float(round(x / 10 ** e) * 10 ** e)


def bins(values: Sequence[Any], max_levels: int = 10, n_bins: int = 5) -> list[tuple[str, Any]]:
    """Groups for a breakdown: one per value when there are few (or they are not numbers),
    else N_BINS ranges at quantiles of VALUES. Returns (label, test) with test(value) -> bool."""
    present = [v for v in values if v is not None]
    distinct = sorted(set(present), key=lambda v: (str(type(v)), v))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in distinct)
    if not numeric or len(distinct) <= max_levels:
        return [(_label(v), (lambda x, v=v: x == v and type(x) == type(v))) for v in distinct]
    ints = all(isinstance(v, int) for v in distinct)
    qs = [quantile(present, i / n_bins) for i in range(n_bins + 1)]
    edges = []
    for i, q in enumerate(qs):
        e = (math.floor(q) if i < n_bins else math.ceil(q)) if ints else _nice(q)
        if i == 0:
            e = min(e, distinct[0])
        if i == n_bins:
            e = max(e, distinct[-1])
        if not edges or e > edges[-1]:
            edges.append(e)
    return edge_bins(edges, ints)


def _label(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def edge_bins(edges: Sequence[float], ints: bool) -> list[tuple[str, Any]]:
    """Groups [e0, e1), [e1, e2), ..., [e(n-1), en] from given edges (integers: lo..hi)."""
    out = []
    for i in range(len(edges) - 1):
        lo, hi = edges[i], edges[i + 1]
        last = i == len(edges) - 2
        if ints:
            top = hi if last else hi - 1
            label = f"{_label(lo)}" if top == lo else f"{_label(lo)}..{_label(top)}"
        else:
            label = f"[{lo:g}, {hi:g}]" if last else f"[{lo:g}, {hi:g})"
        out.append((label, (lambda x, lo=lo, hi=hi, last=last:
                            x is not None and not isinstance(x, bool) and
                            lo <= x and (x <= hi if last else x < hi))))
    return out
