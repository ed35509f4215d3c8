"""What varies in a campaign: a value or a distribution per parameter, sampled deterministically.

Every draw comes from a hash stream: the k-th uniform number of parameter NAME in scene S of a
campaign with seed C is SHA-256("C/S/NAME/k") read as a 53-bit fraction. So a scene does not
depend on the order of the file, on other scenes, on how many parameters there are, or on the
Python version, and adding a parameter does not move any other parameter's values.

A distribution is written as a TOML value (see docs/CAMPAIGN.md):

    7                                   a constant (any TOML value; arrays are constants too)
    { value = [1, 2] }                  a constant, explicitly
    { uniform = [lo, hi] }              real, uniform on [lo, hi)
    { log_uniform = [lo, hi] }          real, log-uniform, 0 < lo
    { normal = [mean, sd], clip = [lo, hi] }   real, Gaussian (clip optional)
    { int_uniform = [lo, hi] }          integer, uniform on lo..hi inclusive
    { choice = [a, b, c], weights = [..] }     one of the values (weights optional)
    { bernoulli = p }                   true with probability p
    { mixture = [ { weight = w, <one of the above> }, ... ] }

Modifiers on any of them: `times = "table.key"` multiplies by another parameter's value (for
example a speed as a multiple of the cruise speed), `step = q` rounds the result to a multiple of
q (readable scenario files, and equal values for the breakdown tables).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any, Callable, Optional

KINDS = ("value", "uniform", "log_uniform", "normal", "int_uniform", "choice", "bernoulli",
         "mixture")
MODIFIERS = ("times", "step", "clip", "weights", "weight")


class DistributionError(ValueError):
    """A distribution that cannot be used; the message names what is wrong (no location)."""


def uniform01(campaign_seed: int, scene: int, name: str, k: int) -> float:
    """The k-th uniform number in [0, 1) of parameter NAME in SCENE: 53 bits of SHA-256."""
    h = hashlib.sha256(f"{campaign_seed}/{scene}/{name}/{k}".encode()).digest()
    return (int.from_bytes(h[:8], "big") >> 11) / float(1 << 53)


def stream_int(campaign_seed: int, scene: int, name: str, bits: int = 31) -> int:
    """A non-negative integer of BITS bits from the same streams (simulator seeds)."""
    h = hashlib.sha256(f"{campaign_seed}/{scene}/{name}/int".encode()).digest()
    return int.from_bytes(h[:8], "big") >> (64 - bits)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _pair(spec: dict, key: str) -> tuple[float, float]:
    v = spec[key]
    if not (isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v)):
        raise DistributionError(f"'{key}' needs two numbers [a, b] (got {v!r})")
    a, b = float(v[0]), float(v[1])
    if not (math.isfinite(a) and math.isfinite(b)):
        raise DistributionError(f"'{key}' needs finite numbers (got {v!r})")
    return a, b


def _round_step(x: float, step: float) -> float:
    # round() to 12 digits removes the binary noise of k * step (7.300000000000001 -> 7.3).
    return round(round(x / step) * step, 12)


@dataclass
class Distribution:
    kind: str
    args: Any = None                    # per kind: the constant, (lo, hi), values, p, components
    weights: Optional[list[float]] = None
    clip: Optional[tuple[float, float]] = None
    step: Optional[float] = None
    times: Optional[str] = None
    components: list["Distribution"] = field(default_factory=list)

    # --- sampling ----------------------------------------------------------------------------
    def sample(self, u: Callable[[int], float]) -> Any:
        """One value; u(k) is the k-th uniform of this parameter's stream. `times` is applied
        by the caller (it needs the other parameter); `step` is applied in finish()."""
        k = self.kind
        if k == "value":
            return self.args
        if k == "uniform":
            lo, hi = self.args
            return lo + (hi - lo) * u(0)
        if k == "log_uniform":
            lo, hi = self.args
            return math.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * u(0))
        if k == "normal":
            mean, sd = self.args
            x = NormalDist(mean, sd).inv_cdf(min(max(u(0), 2.0**-53), 1.0 - 2.0**-53))
            if self.clip is not None:
                x = min(max(x, self.clip[0]), self.clip[1])
            return x
        if k == "int_uniform":
            lo, hi = self.args
            return lo + min(int(u(0) * (hi - lo + 1)), hi - lo)
        if k == "bernoulli":
            return u(0) < self.args
        if k == "choice":
            return self.args[_pick(self.weights, u(0))]
        if k == "mixture":
            c = self.components[_pick(self.weights, u(0))]
            return c.finish(c.sample(lambda j: u(1 + j)))
        raise AssertionError(k)

    def finish(self, x: Any) -> Any:
        """Applies `step` (after `times`) and trims binary noise off reals."""
        if isinstance(x, float):
            if self.step is not None:
                return _round_step(x, self.step)
            return round(x, 9)
        return x

    # --- description, for the report ---------------------------------------------------------
    def describe(self) -> str:
        k = self.kind
        if k == "value":
            s = _fmt(self.args)
        elif k in ("uniform", "log_uniform", "int_uniform"):
            s = f"{k} {_fmt(self.args[0])}..{_fmt(self.args[1])}"
        elif k == "normal":
            s = f"normal({_fmt(self.args[0])}, {_fmt(self.args[1])})"
            if self.clip is not None:
                s += f" clipped to {_fmt(self.clip[0])}..{_fmt(self.clip[1])}"
        elif k == "bernoulli":
            s = f"true with p = {_fmt(self.args)}"
        elif k == "choice":
            s = "one of " + ", ".join(_fmt(v) for v in self.args)
            if self.weights is not None:
                s += " (weights " + ", ".join(_fmt(w) for w in self.weights) + ")"
        else:
            total = sum(self.weights)
            s = "mixture of " + "; ".join(
                f"{100.0 * w / total:.0f} % {c.describe()}" for w, c in zip(self.weights,
                                                                          self.components))
        if self.times is not None:
            s += f", times {self.times}"
        if self.step is not None:
            s += f", step {_fmt(self.step)}"
        return s

    def is_constant(self) -> bool:
        return self.kind == "value"

    def references(self) -> list[str]:
        return [self.times] if self.times else []


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, str):
        return f'"{v}"'
    return str(v)


def _pick(weights: Optional[list[float]], u: float) -> int:
    if weights is None:
        raise AssertionError("weights are filled in by parse()")
    total = sum(weights)
    acc = 0.0
    for i, w in enumerate(weights):
        acc += w
        if u * total < acc:
            return i
    return len(weights) - 1


def parse(value: Any, component: bool = False) -> Distribution:
    """A Distribution from its TOML value; DistributionError says what is wrong."""
    if not isinstance(value, dict):
        return Distribution("value", value)
    keys = set(value)
    kinds = [k for k in KINDS if k in keys]
    unknown = sorted(keys - set(KINDS) - set(MODIFIERS))
    if unknown:
        raise DistributionError(
            f"unknown distribution key '{unknown[0]}' (known: {', '.join(KINDS + MODIFIERS)})")
    if len(kinds) != 1:
        raise DistributionError(
            "a distribution needs exactly one of " + ", ".join(KINDS) +
            (f" (got {', '.join(kinds)})" if kinds else ""))
    if "weight" in keys:
        raise DistributionError("'weight' belongs to a component of a mixture")
    if component and "times" in keys:
        raise DistributionError("'times' belongs on the mixture, not on one of its components")
    kind = kinds[0]
    d = Distribution(kind)
    if kind == "value":
        d.args = value["value"]
    elif kind in ("uniform", "log_uniform"):
        lo, hi = _pair(value, kind)
        if lo > hi:
            raise DistributionError(f"'{kind}': the lower bound {lo:g} is above the upper {hi:g}")
        if kind == "log_uniform" and lo <= 0:
            raise DistributionError("'log_uniform' needs 0 < lo")
        d.args = (lo, hi)
    elif kind == "normal":
        mean, sd = _pair(value, kind)
        if sd <= 0:
            raise DistributionError("'normal' needs a positive standard deviation")
        d.args = (mean, sd)
    elif kind == "int_uniform":
        v = value[kind]
        if not (isinstance(v, list) and len(v) == 2 and all(
                isinstance(x, int) and not isinstance(x, bool) for x in v)):
            raise DistributionError(f"'int_uniform' needs two integers [lo, hi] (got {v!r})")
        if v[0] > v[1]:
            raise DistributionError(f"'int_uniform': {v[0]} is above {v[1]}")
        d.args = (v[0], v[1])
    elif kind == "bernoulli":
        p = value[kind]
        if not _is_number(p) or not 0.0 <= p <= 1.0:
            raise DistributionError(f"'bernoulli' needs a probability in [0, 1] (got {p!r})")
        d.args = float(p)
    elif kind == "choice":
        v = value[kind]
        if not isinstance(v, list) or not v:
            raise DistributionError("'choice' needs a non-empty array of values")
        d.args = list(v)
        d.weights = _weights(value, len(v))
    elif kind == "mixture":
        v = value[kind]
        if not isinstance(v, list) or not v or not all(isinstance(c, dict) for c in v):
            raise DistributionError("'mixture' needs an array of inline tables, each with a "
                                    "'weight' and a distribution")
        for i, c in enumerate(v):
            if "weight" not in c:
                raise DistributionError(f"mixture component {i} has no 'weight'")
            sub = parse({k: x for k, x in c.items() if k != "weight"}, component=True)
            d.components.append(sub)
        d.weights = [_weight(c["weight"], f"mixture component {i}") for i, c in enumerate(v)]
        if sum(d.weights) <= 0:
            raise DistributionError("the mixture's weights sum to 0")
    if "weights" in keys and kind != "choice":
        raise DistributionError("'weights' belongs to 'choice'")
    if "clip" in keys:
        if kind != "normal":
            raise DistributionError("'clip' belongs to 'normal'")
        lo, hi = _pair(value, "clip")
        if lo > hi:
            raise DistributionError("'clip': the lower bound is above the upper")
        d.clip = (lo, hi)
    if "step" in keys:
        s = value["step"]
        if not _is_number(s) or not s > 0:
            raise DistributionError(f"'step' needs a positive number (got {s!r})")
        if kind in ("int_uniform", "bernoulli", "choice", "value"):
            raise DistributionError(f"'step' does not apply to '{kind}'")
        d.step = float(s)
    if "times" in keys:
        t = value["times"]
        if not isinstance(t, str) or t.count(".") != 1:
            raise DistributionError(f"'times' names another parameter as \"table.key\" (got {t!r})")
        numeric = kind not in ("bernoulli", "choice", "value") or (
            kind == "choice" and all(_is_number(x) for x in d.args)) or (
            kind == "value" and _is_number(d.args))
        if not numeric:
            raise DistributionError("'times' needs a numeric distribution")
        d.times = t
    return d


def _weight(w: Any, what: str) -> float:
    if not _is_number(w) or w < 0 or not math.isfinite(w):
        raise DistributionError(f"{what}: a weight must be a non-negative number (got {w!r})")
    return float(w)


def _weights(value: dict, n: int) -> list[float]:
    if "weights" not in value:
        return [1.0] * n
    w = value["weights"]
    if not isinstance(w, list) or len(w) != n:
        raise DistributionError(f"'weights' needs {n} numbers, one per value")
    ws = [_weight(x, "weights") for x in w]
    if sum(ws) <= 0:
        raise DistributionError("the weights sum to 0")
    return ws


def sample_all(params: dict[str, Distribution], campaign_seed: int, scene: int,
               fixed: Callable[[str], Any]) -> dict[str, Any]:
    """Every parameter's value in SCENE, `times` resolved (the spec rejects cycles); a `times`
    that names a parameter which does not vary reads its value through fixed(name)."""
    raw = {name: d.sample(lambda k, n=name: uniform01(campaign_seed, scene, n, k))
           for name, d in params.items()}
    done: dict[str, Any] = {}

    def resolve(name: str) -> Any:
        if name in done:
            return done[name]
        if name not in params:
            return fixed(name)
        d = params[name]
        x = raw[name]
        if d.times is not None:
            x = float(x) * float(resolve(d.times))
        done[name] = d.finish(x)
        return done[name]

    for name in params:
        resolve(name)
    return done


def support(d: Distribution) -> Optional[tuple[list[Any], Optional[tuple[float, float]]]]:
    """What D can produce, for range checks at load time: (the discrete values, the real
    interval or None); None when it cannot be known here (`times`)."""
    if d.times is not None:
        return None
    k = d.kind
    if k == "value":
        return [d.args], None
    if k in ("uniform", "log_uniform", "int_uniform"):
        return [], (float(d.args[0]), float(d.args[1]))
    if k == "normal":
        return [], d.clip if d.clip is not None else (-math.inf, math.inf)
    if k == "bernoulli":
        return [True, False], None
    if k == "choice":
        return list(d.args), None
    values: list[Any] = []
    lo, hi, any_interval = math.inf, -math.inf, False
    for c in d.components:
        s = support(c)
        if s is None:
            return None
        values += s[0]
        if s[1] is not None:
            any_interval = True
            lo, hi = min(lo, s[1][0]), max(hi, s[1][1])
    return values, ((lo, hi) if any_interval else None)
