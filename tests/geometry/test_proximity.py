"""any_within against the numpy expression it replaced (session.blocked's last test)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from teamsearch.geometry.proximity import any_within

points = st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=1, max_size=30)


@given(pts=points, centres=st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
                                    max_size=30), reach=st.floats(0.01, 1.0))
def test_any_within_is_the_box_filter_and_distance_test_of_numpy(
    pts: list[tuple[float, float]], centres: list[tuple[float, float]], reach: float
) -> None:
    p = np.array(pts, dtype=np.float64)
    c = np.array(centres, dtype=np.float64).reshape(-1, 2)
    lo, hi = p.min(axis=0) - reach, p.max(axis=0) + reach
    near = c[np.all((c >= lo) & (c <= hi), axis=1)]
    d2 = (p[:, None, 0] - near[None, :, 0]) ** 2 + (p[:, None, 1] - near[None, :, 1]) ** 2
    expected = bool(len(near)) and bool(d2.min() < reach * reach)
    assert any_within(p, c, reach) == expected
