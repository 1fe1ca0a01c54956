"""Search-quality statistics: quantiles, survival, paired bootstrap, comparisons, aggregate."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.experiments.bench import summarize_rows
from teamsearch.experiments.quality import (
    aggregate,
    compare,
    paired_bootstrap,
    survival_curve,
    time_quantiles,
)

INF = math.inf
times_st = st.lists(st.one_of(st.floats(0.0, 1e4), st.just(INF)), min_size=1, max_size=60)


@given(times=times_st, grid=st.lists(st.floats(0.0, 2e4), min_size=1, max_size=30))
def test_survival_is_a_non_increasing_probability(times: list[float], grid: list[float]) -> None:
    g = np.sort(np.asarray(grid))
    s = survival_curve(times, g)
    assert ((s >= 0) & (s <= 1)).all()
    assert (np.diff(s) <= 1e-12).all()
    # past the last find only the never-found episodes remain; before any find, all of them
    unfound = sum(not math.isfinite(t) for t in times) / len(times)
    assert survival_curve(times, [2e4])[0] == pytest.approx(unfound)
    assert survival_curve(times, [-1.0])[0] == 1.0


@given(times=times_st)
def test_quantiles_are_ordered_and_none_once_they_reach_an_unfound_episode(
    times: list[float],
) -> None:
    q = time_quantiles(times)
    finite = sorted(t for t in times if math.isfinite(t))
    if len(finite) == len(times):
        assert q["worst"] == max(times)
        assert q["median"] is not None and q["p90"] is not None
        assert min(times) <= q["median"] <= q["p90"] <= q["worst"]
    else:
        assert q["worst"] is None
    if q["p90"] is not None and q["median"] is not None:
        assert q["median"] <= q["p90"]


pairs_st = st.lists(st.tuples(st.floats(0.1, 500.0), st.floats(0.1, 500.0)), min_size=2,
                    max_size=40)


@settings(max_examples=60)
@given(pairs=pairs_st, seed=st.integers(0, 2**31))
def test_bootstrap_interval_holds_the_point_estimate_and_is_seeded(
    pairs: list[tuple[float, float]], seed: int
) -> None:
    a, b = [p[0] for p in pairs], [p[1] for p in pairs]
    d = paired_bootstrap(a, b, seed=seed, resamples=300)
    assert d.n == len(pairs)
    assert d.mean_diff_s == pytest.approx(float(np.mean(np.subtract(a, b))))
    assert d.diff_low_s is not None and d.diff_high_s is not None
    assert d.diff_low_s <= d.mean_diff_s <= d.diff_high_s
    # the interval stays inside the range of the differences (resampled means cannot leave it)
    diffs = np.subtract(a, b)
    assert diffs.min() - 1e-9 <= d.diff_low_s and d.diff_high_s <= diffs.max() + 1e-9
    assert d.ratio == pytest.approx(sum(a) / sum(b))
    assert paired_bootstrap(a, b, seed=seed, resamples=300) == d


def test_bootstrap_of_a_constant_shift_is_exact_and_drops_unfound_pairs() -> None:
    b = [10.0, 20.0, 35.0, 12.0]
    d = paired_bootstrap([*(x - 3.0 for x in b), INF], [*b, 5.0])
    assert d.n == 4
    assert (d.mean_diff_s, d.diff_low_s, d.diff_high_s) == pytest.approx((-3.0, -3.0, -3.0))
    assert paired_bootstrap([INF], [1.0]).n == 0
    with pytest.raises(ValueError):
        paired_bootstrap([1.0], [1.0, 2.0])


def _rows(scenario: str, planner: str, times: list[float | None], agents: int = 3
          ) -> list[dict[str, Any]]:
    return [{"scenario": scenario, "planner": planner, "agents": agents, "episode": k,
             "found": t is not None, "time_to_find_s": t,
             "end_reason": "found" if t is not None else "exhausted",
             "find_bound_s": 2.0} for k, t in enumerate(times)]


def test_compare_pairs_episodes_by_index() -> None:
    rows = (_rows("w", "ours", [5.0, 8.0, None]) + _rows("w", "nearest-frontier",
                                                         [10.0, 9.0, 12.0]))
    (c,) = compare(rows, ["nearest-frontier"])
    assert (c["planner"], c["baseline"], c["episodes"], c["n"]) == ("ours", "nearest-frontier",
                                                                    3, 2)
    assert c["mean_diff_s"] == pytest.approx(-3.0)
    assert c["ratio"] == pytest.approx(13.0 / 19.0)


def test_aggregate_is_the_geometric_mean_of_per_world_ratios_to_the_best_baseline() -> None:
    rows = (_rows("s/a/entry", "ours", [5.0, 5.0]) + _rows("s/a/entry", "nearest-frontier",
                                                           [10.0, 10.0])
            + _rows("s/a/entry", "coordinated-frontier", [20.0, 20.0])
            + _rows("s/b/entry", "ours", [8.0, None]) + _rows("s/b/entry", "nearest-frontier",
                                                              [6.0, 2.0]))
    groups = summarize_rows(rows)
    agg = {a["planner"]: a for a in aggregate(groups, ["nearest-frontier",
                                                      "coordinated-frontier"])}
    ours = agg["ours"]
    # world a: 5 / 10; world b: 8 / 4 (mean over found episodes): geometric mean 1.0
    assert ours["ratio_of_means"] == pytest.approx(1.0)
    assert ours["p90_ratio"] is None  # world b's p90 reaches the unfound episode
    assert (ours["worlds"], ours["episodes"], ours["found"], ours["exhausted"]) == (2, 4, 3, 1)
    assert ours["success_rate"] == pytest.approx(0.75)
    assert agg["nearest-frontier"]["ratio_of_means"] == pytest.approx(1.0)
    g = next(g for g in groups if g["planner"] == "ours" and g["scenario"] == "s/a/entry")
    assert g["find_efficiency"] == pytest.approx(2.0 / 5.0)
    assert g["time_to_find_s"]["p90"] == pytest.approx(5.0)
    assert next(g for g in groups if g["scenario"] == "s/b/entry"
                and g["planner"] == "ours")["find_efficiency"] is None
