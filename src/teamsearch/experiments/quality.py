"""Search-quality statistics a search researcher expects, from a bench's results rows.

- :func:`time_quantiles`: median, p90 and the worst episode of the time to find, an episode
  that did not find the target counting as never (so a p90 or worst it reaches is ``None``).
- :func:`survival_curve`: ``S(t) = P(not found by t)``, the empirical share of episodes whose
  time to find exceeds ``t`` (never found: ``∞``); non-increasing, in [0, 1].
- :func:`paired_bootstrap`: mean of the paired differences ``a_k − b_k`` (same episode seed:
  same target and starts) and of the ratio of means ``Σa / Σb``, each with a seeded percentile
  bootstrap interval (resampling episodes).
- :func:`compare`: every planner against each reference baseline, per (world, team, start).
- :func:`aggregate`: per (planner, team, start), over worlds, the geometric mean of the
  per-world ratio of mean times to find against the best frontier baseline of that world
  (the one with the lowest mean), the same for p90, success and ``exhausted`` episodes.

Reference: B. Efron, R. Tibshirani, *An Introduction to the Bootstrap*, 1993 (percentile
interval, paired resampling).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PairedDifference",
    "aggregate",
    "cell_labels",
    "compare",
    "paired_bootstrap",
    "survival_curve",
    "time_quantiles",
]

Row = Mapping[str, Any]


def _times(rows: Sequence[Row]) -> NDArray[np.float64]:
    """Time to find per row, ``inf`` where the target was not found."""
    return np.array([float(r["time_to_find_s"]) if r.get("found") and
                     r.get("time_to_find_s") is not None else math.inf for r in rows])


def time_quantiles(times: Iterable[float]) -> dict[str, float | None]:
    """``{median, p90, worst}`` of times to find (``inf`` = never found → ``None`` when the
    quantile reaches it). Quantiles by linear interpolation (numpy's default).

    >>> time_quantiles([1.0, 2.0, 3.0, 4.0, float("inf")])
    {'median': 3.0, 'p90': None, 'worst': None}
    >>> time_quantiles([float(t) for t in range(1, 11)])["p90"]
    9.1
    """
    t = np.sort(np.asarray(list(times), dtype=np.float64))
    if t.size == 0:
        return {"median": None, "p90": None, "worst": None}

    def q(p: float) -> float | None:
        pos = p * (t.size - 1)
        lo, hi = math.floor(pos), math.ceil(pos)
        if not math.isfinite(t[hi]):
            return None
        return float(t[lo] + (t[hi] - t[lo]) * (pos - lo))

    return {"median": q(0.5), "p90": q(0.9), "worst": q(1.0)}


def survival_curve(times: Iterable[float], grid_s: ArrayLike) -> NDArray[np.float64]:
    """``S(t) = #{k : T_k > t} / n`` at each ``t`` of ``grid_s`` (``T_k = inf``: never found).

    >>> survival_curve([1.0, 2.0, float("inf")], [0.0, 1.0, 1.5, 5.0]).tolist()
    [1.0, 0.6666666666666666, 0.6666666666666666, 0.3333333333333333]
    """
    t = np.asarray(list(times), dtype=np.float64)
    g = np.asarray(grid_s, dtype=np.float64)
    if t.size == 0:
        return np.full(g.shape, np.nan)
    t.sort()
    return (t.size - np.searchsorted(t, g, side="right")) / t.size


@dataclass(frozen=True)
class PairedDifference:
    """A paired comparison of two planners over the episodes both finished with a find.

    Attributes:
        n: pairs used.
        mean_diff_s: mean of ``a − b``, s.
        diff_low_s, diff_high_s: its bootstrap interval.
        ratio: ``mean(a) / mean(b)``.
        ratio_low, ratio_high: its bootstrap interval.
        confidence: interval level.
    """

    n: int
    mean_diff_s: float | None
    diff_low_s: float | None
    diff_high_s: float | None
    ratio: float | None
    ratio_low: float | None
    ratio_high: float | None
    confidence: float

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON-ready mapping."""
        return dict(self.__dict__)


def paired_bootstrap(
    a: ArrayLike, b: ArrayLike, *, seed: int = 0, resamples: int = 2000,
    confidence: float = 0.95,
) -> PairedDifference:
    """Mean paired difference ``a − b`` and ratio of means, with percentile bootstrap intervals
    from one seeded generator (the same inputs and seed give the same intervals).

    Pairs with a non-finite member (an episode that did not find) are left out.

    >>> d = paired_bootstrap([2.0, 3.0, 4.0], [1.0, 2.0, 3.0])
    >>> d.n, d.mean_diff_s, d.diff_low_s, d.diff_high_s, d.ratio
    (3, 1.0, 1.0, 1.0, 1.5)
    """
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    if x.shape != y.shape:
        raise ValueError(f"paired samples differ in length: {x.shape} vs {y.shape}")
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    n = int(x.size)
    if n == 0:
        return PairedDifference(0, None, None, None, None, None, None, confidence)
    d = x - y
    ratio = float(x.sum() / y.sum()) if y.sum() > 0 else None
    if n < 2:
        return PairedDifference(1, float(d.mean()), None, None, ratio, None, None, confidence)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(resamples, n))
    boot_d = d[idx].mean(axis=1)
    lo_q, hi_q = 50 * (1 - confidence), 50 * (1 + confidence)
    dl, dh = np.percentile(boot_d, [lo_q, hi_q])
    rl = rh = None
    ys = y[idx].sum(axis=1)
    if (ys > 0).all():
        boot_r = x[idx].sum(axis=1) / ys
        rl, rh = (float(v) for v in np.percentile(boot_r, [lo_q, hi_q]))
    return PairedDifference(n, float(d.mean()), float(min(dl, d.mean())),
                            float(max(dh, d.mean())), ratio, rl, rh, confidence)


def cell_labels(scenario: str, start: str | None = None) -> tuple[str, str]:
    """``(world, start)`` of a results row's scenario: a suite cell ``suite/world/start``
    names both; otherwise the scenario itself and ``start`` (or ``-``).

    >>> cell_labels("quality-v1/willow/entry"), cell_labels("paper-13m-3r-v1")
    (('willow', 'entry'), ('paper-13m-3r-v1', '-'))
    """
    parts = scenario.split("/")
    if len(parts) == 3 and parts[2] in ("entry", "random"):
        return parts[1], parts[2]
    return scenario, start or "-"


def _by_cell(rows: Iterable[Row]) -> dict[tuple[str, int], dict[str, dict[int, Row]]]:
    cells: dict[tuple[str, int], dict[str, dict[int, Row]]] = {}
    for r in rows:
        key = (str(r["scenario"]), int(r["agents"]))
        cells.setdefault(key, {}).setdefault(str(r["planner"]), {})[int(r["episode"])] = r
    return cells


def compare(rows: Iterable[Row], baselines: Sequence[str], *, seed: int = 0,
            confidence: float = 0.95) -> list[dict[str, Any]]:
    """Every other planner against each baseline, per (scenario, team size): the
    :class:`PairedDifference` of the time to find over the episodes both found."""
    out: list[dict[str, Any]] = []
    for (scenario, agents), planners in _by_cell(rows).items():
        for base in baselines:
            if base not in planners:
                continue
            for planner, eps in planners.items():
                if planner == base:
                    continue
                common = sorted(set(eps) & set(planners[base]))
                a = _times([eps[k] for k in common])
                b = _times([planners[base][k] for k in common])
                d = paired_bootstrap(a, b, seed=seed, confidence=confidence)
                out.append({"scenario": scenario, "agents": agents, "planner": planner,
                            "baseline": base, "episodes": len(common), **d.to_dict()})
    return out


def _geomean(values: Sequence[float]) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x) and x > 0]
    if not v or len(v) != len(values):
        return None
    return float(math.exp(sum(math.log(x) for x in v) / len(v)))


FACTORS: tuple[str, ...] = ("speed_efficiency", "sweep_efficiency", "order_factor")
"""The factors of :class:`~teamsearch.sim.metrics.TimeDecomposition` a bench reports."""


def aggregate(groups: Sequence[Mapping[str, Any]], frontier_baselines: Sequence[str],
              start: str | None = None) -> list[dict[str, Any]]:
    """Per (planner, team size, start) over worlds: ``ratio_of_means`` and ``p90_ratio`` (the
    geometric means over worlds of the planner's mean / p90 time to find divided by the best
    frontier baseline's of that world; ``None`` when some world has no finite value),
    ``worlds``, ``episodes``, ``success_rate``, ``exhausted``, and the geometric means over
    worlds of the time decomposition's factors (``speed_efficiency``, ``sweep_efficiency``,
    ``order_factor``; :class:`~teamsearch.sim.metrics.TimeDecomposition`).

    ``groups`` are :func:`~teamsearch.experiments.bench.summarize_rows` statistics.
    """
    cells: dict[tuple[str, int, str], dict[str, Mapping[str, Any]]] = {}
    for g in groups:
        world, st = cell_labels(str(g["scenario"]), start)
        cells.setdefault((world, int(g["agents"]), st), {})[str(g["planner"])] = g
    acc: dict[tuple[str, int, str], dict[str, Any]] = {}
    for (_world, agents, st), planners in cells.items():
        bases = [planners[b] for b in frontier_baselines if b in planners]
        means = [b["time_to_find_s"]["mean"] for b in bases if b["time_to_find_s"]["mean"]]
        p90s = [b["time_to_find_s"].get("p90") for b in bases]
        best_mean = min(means) if means else None
        best_p90 = min(p for p in p90s if p) if any(p90s) else None
        for planner, g in planners.items():
            a = acc.setdefault((planner, agents, st), {
                "planner": planner, "agents": agents, "start": st, "worlds": 0,
                "episodes": 0, "found": 0, "exhausted": 0, "_r": [], "_p": [],
                **{f"_{k}": [] for k in FACTORS}})
            t = g["time_to_find_s"]
            a["worlds"] += 1
            a["episodes"] += int(g["episodes"])
            a["found"] += int(g["found"])
            a["exhausted"] += int(g.get("exhausted") or 0)
            a["_r"].append(t["mean"] / best_mean if t.get("mean") and best_mean else None)
            p90 = t.get("p90")
            a["_p"].append(p90 / best_p90 if p90 and best_p90 else None)
            factors = g.get("time_decomposition") or {}
            for k in FACTORS:
                a[f"_{k}"].append(factors.get(k))
    out = []
    for a in acc.values():
        for k in FACTORS:
            a[k] = _geomean(a.pop(f"_{k}"))
        r, p = a.pop("_r"), a.pop("_p")
        a["ratio_of_means"] = _geomean(r)
        a["p90_ratio"] = _geomean(p)
        a["success_rate"] = a["found"] / a["episodes"] if a["episodes"] else None
        out.append(a)
    return sorted(out, key=lambda a: (a["start"], a["agents"], a["ratio_of_means"] or 1e9))
