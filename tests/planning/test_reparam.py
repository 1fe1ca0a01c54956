"""Re-parameterisation by speed and horizon."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from teamsearch.planning.reparam import path_length_m, reparameterize, reparameterize_for


def test_paper_example_ten_metres_ds_two_gives_five_points() -> None:
    s = reparameterize([[0.0, 0.0], [4.0, 0.0], [4.0, 6.0]], 2.0, 1.0, 100.0)
    assert s.tolist() == [[2.0, 0.0], [4.0, 0.0], [4.0, 2.0], [4.0, 4.0], [4.0, 6.0]]


def test_horizon_cuts_and_end_point_added() -> None:
    s = reparameterize([[0.0, 0.0], [10.0, 0.0]], 1.0, 1.0, 3.5)
    assert s[:, 0].tolist() == [1.0, 2.0, 3.0]
    s = reparameterize([[0.0, 0.0], [2.5, 0.0]], 1.0, 1.0, 10.0)
    assert s[:, 0].tolist() == [1.0, 2.0, 2.5]
    assert reparameterize([[1.0, 1.0]], 1.0, 1.0, 1.0).shape == (0, 2)
    r = reparameterize_for([[0.0, 0.0], [3.0, 0.0]], 0.5, 0.7, 2.0, 10.0)
    assert r.ds_m == 1.0 and r.fov_half_width_m == 0.7 and len(r.samples_xy) == 3


def test_bad_speed_rejected() -> None:
    with pytest.raises(ValueError, match="speed_mps"):
        reparameterize([[0, 0], [1, 0]], 0.0, 1.0, 1.0)


@given(st.lists(st.tuples(st.floats(-20, 20), st.floats(-20, 20)), min_size=2, max_size=8),
       st.floats(0.1, 3.0), st.floats(0.1, 2.0), st.floats(0.1, 20.0))
def test_samples_are_spaced_by_ds_along_the_path(
    pts: list[tuple[float, float]], v: float, dt: float, h: float
) -> None:
    path = np.array(pts)
    s = reparameterize(path, v, dt, h)
    total = path_length_m(path)
    n_expected = int(np.floor(min(total, v * h) / (v * dt) + 1e-9))
    assert n_expected <= len(s) <= n_expected + 1
    # consecutive samples are no farther apart than ds (chords never exceed arc length)
    prev = np.concatenate([path[:1], s])
    assert np.all(np.hypot(*np.diff(prev, axis=0).T) <= v * dt + 1e-6)
