"""The sweep layer: the planner's searched layer for detectors weaker than its floor."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.geometry import Frame
from teamsearch.sensing import Observation, SensorSpec
from teamsearch.session.layers import SearchedLayer, SweepLayer

FRAME = Frame(0.0, 0.0, 1.0, 4, 4)
looks = st.lists(st.tuples(st.floats(0.0, 1.0),
                           st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3)),
                                    min_size=1, max_size=6)), max_size=12)


def _obs(pd: float, cells: list[tuple[int, int]]) -> Observation:
    return Observation("r", 1.5, 1.5, SensorSpec(1.0, 1.5, pd), cells, [False] * len(cells),
                       detected=False)


@settings(max_examples=60, deadline=None)
@given(looks, st.floats(0.05, 1.0))
def test_a_sweep_never_lags_the_true_layer_and_restarts_onto_it(
        sequence: list[tuple[float, list[tuple[int, int]]]], floor: float) -> None:
    true, sweep = SearchedLayer(FRAME), SweepLayer(FRAME, floor)
    for pd, cells in sequence:
        obs = [_obs(pd, cells)]
        true.integrate(obs)
        sweep.integrate(obs)
        # a look counts with max(Pd, floor) ≥ Pd: the sweep is never behind the truth
        assert np.all(sweep.probability >= true.probability - 1e-12)
        assert np.all((sweep.probability >= 0) & (sweep.probability <= 1))
    sweep.restart(true)
    assert np.allclose(sweep.probability, true.probability)
    # with every Pd at or above the floor the two layers are the same
    same_true, same_sweep = SearchedLayer(FRAME), SweepLayer(FRAME, floor)
    for pd, cells in sequence:
        obs = [_obs(max(pd, floor), cells)]
        same_true.integrate(obs)
        same_sweep.integrate(obs)
    assert np.allclose(same_sweep.probability, same_true.probability)


def test_one_weak_look_sweeps_a_cell_as_a_floor_look_would() -> None:
    sweep = SweepLayer(FRAME, 0.5)
    sweep.integrate([_obs(0.001, [(1, 1), (1, 1), (2, 3)])])  # (1, 1) listed twice: once
    p = sweep.probability
    assert p[1, 1] == 0.5 and p[2, 3] == 0.5 and p.sum() == 1.0
    assert sweep.unsearched_mask(0.5)[0, 0] and not sweep.unsearched_mask(0.5)[1, 1]
