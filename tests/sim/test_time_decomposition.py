"""The time decomposition T / T_lb = (1 / speed) × (1 / sweep) × order of every episode."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from teamsearch.experiments.bench import pooled_decomposition
from teamsearch.sim import Simulator, get_scenario
from teamsearch.sim.metrics import COVERAGE_GOAL, TimeDecomposition, time_decomposition


@pytest.mark.parametrize(("scenario", "planner", "seed"), [
    ("paper-13m-2r-v1", "hierarchical", 0),
    ("demo-3r-v1", "nearest-frontier", 3),
    ("paper-13m-1r-v1", "coordinated-frontier", 1),
])
def test_factors_of_a_recorded_episode_match_its_history(scenario: str, planner: str,
                                                         seed: int) -> None:
    spec = get_scenario(scenario)
    sim = Simulator(spec, planner, seed, record_history=True)
    result = sim.run(max_time_s=30.0)
    d = result.decomposition
    assert d is not None and result.history is not None
    t = result.time_to_find_s if result.found else result.sim_time_s
    # T_lb of the find: half the area over the team's sweep rate (T_lb of coverage / 2·0.95)
    speeds = [a.max_speed_mps for a in spec.agents]
    widths = [a.fov_half_width_m for a in spec.agents]
    rate = sum(2 * a * v for a, v in zip(widths, speeds, strict=True))
    area = result.t_lb_s * rate / COVERAGE_GOAL
    assert d.time_ratio == pytest.approx(t / (0.5 * area / rate))
    # the distance each robot drove, from the recorded poses (every step)
    poses = result.history.poses
    stop = int(np.searchsorted(result.history.times_s, t + 1e-9))
    driven = np.hypot(*np.diff(poses[:stop, :, :2], axis=0).transpose(2, 0, 1)).sum(axis=0)
    assert d.speed_efficiency == pytest.approx(driven.sum() / (t * sum(speeds)), rel=1e-6)
    seen = np.interp(t, result.coverage_curve[:, 0], result.coverage_curve[:, 1]) * area
    swept = sum(2 * a * x for a, x in zip(widths, driven, strict=True))
    assert d.sweep_efficiency == pytest.approx(seen / swept, rel=1e-6)
    # the three factors multiply back to T / T_lb, and no robot outruns its top speed
    assert d.order_factor is not None
    assert (1 / d.speed_efficiency) * (1 / d.sweep_efficiency) * d.order_factor == \
        pytest.approx(d.time_ratio, rel=1e-12)
    assert 0 < d.speed_efficiency <= 1 + 1e-9
    summary = result.to_summary()
    assert summary["speed_efficiency"] == d.speed_efficiency
    assert summary["order_factor"] == d.order_factor


def test_coverage_mode_decomposes_the_time_to_95_percent_over_its_own_bound() -> None:
    spec = get_scenario("paper-13m-3r-v1").with_mode("coverage")
    result = Simulator(spec, "hierarchical", 2).run(max_time_s=120.0)
    assert result.end_reason == "covered" and result.time_to_95_coverage_s is not None
    d = result.decomposition
    assert d is not None
    assert d.time_ratio == pytest.approx(result.time_to_95_coverage_s / result.t_lb_s)


finite = st.floats(0.1, 100.0, allow_nan=False)


@given(st.lists(st.tuples(finite, finite, finite, finite, finite), min_size=1, max_size=6))
def test_pooled_factors_multiply_to_the_mean_ratio(episodes: list[tuple[float, ...]]) -> None:
    parts = [time_decomposition(t, b, [d1, d2], [1.0, 0.5], [2.0, 1.0], seen)
             for t, b, d1, d2, seen in episodes]
    pooled = TimeDecomposition.pooled(parts)
    assert pooled is not None
    mean_ratio = float(np.mean([t / b for t, b, *_ in episodes]))
    assert pooled.time_ratio == pytest.approx(mean_ratio)
    assert pooled.speed_efficiency is not None and pooled.sweep_efficiency is not None
    assert pooled.order_factor is not None
    product = pooled.order_factor / (pooled.speed_efficiency * pooled.sweep_efficiency)
    assert math.isclose(product, mean_ratio, rel_tol=1e-9)
    # a results row keeps the sums: the bench's pooled figures are the same
    rows = [{f"decomposition_{k}": v for k, v in p.to_dict().items()} for p in parts]
    by_rows = pooled_decomposition(rows)
    assert by_rows["order_factor"] == pytest.approx(pooled.order_factor)
    assert by_rows["speed_efficiency"] == pytest.approx(pooled.speed_efficiency)


def test_a_group_with_an_episode_missing_its_sums_reports_no_factors() -> None:
    rows = [{f"decomposition_{k}": v for k, v in time_decomposition(
        10.0, 5.0, [3.0], [1.0], [1.0], 4.0).to_dict().items()}, {"found": False}]
    assert pooled_decomposition(rows)["speed_efficiency"] is None
    with pytest.raises(ValueError, match="t_lb_s"):
        time_decomposition(1.0, 0.0, [1.0], [1.0], [1.0], 1.0)
