"""Detections with a position: the belief peaks where the detector saw the target."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.belief import TargetBelief
from teamsearch.geometry import Frame
from teamsearch.sensing import Observation, SensorSpec, visible_cells

FRAME = Frame(0.0, 0.0, 0.25, 40, 40)  # 10 m × 10 m


def _walls() -> np.ndarray:
    walls = np.zeros(FRAME.shape, dtype=bool)
    walls[20, 5:35] = True
    walls[5:15, 28] = True
    return walls


def _observe(walls: np.ndarray, x: float, y: float, spec: SensorSpec,
             detection_xy: tuple[float, float] | None) -> Observation:
    cells, occ = visible_cells(walls, FRAME, x, y, spec.fov_half_width_m, spec.range_m)
    return Observation("r1", x, y, spec, cells, occ, detected=detection_xy is not None,
                       detection_xy=detection_xy)


def test_repeated_detections_peak_at_the_reported_point() -> None:
    walls = _walls()
    spec = SensorSpec(2.0, 3.0, 0.9, 0.01, detection_sigma_m=0.5)
    belief = TargetBelief.uniform(FRAME, ~walls)
    rng = np.random.default_rng(3)
    target = np.array([3.1, 2.3])
    spreads = []
    for _ in range(6):
        z = target + rng.normal(0.0, 0.5, 2)
        belief.update([_observe(walls, 2.0, 2.0, spec, (float(z[0]), float(z[1])))], walls)
        mx, my = belief.mean_xy()
        xs, ys = FRAME.cell_centers()
        p = belief.probabilities
        spreads.append(float(np.sqrt((p * ((xs - mx) ** 2 + (ys - my) ** 2)).sum())))
    mx, my = belief.mean_xy()
    assert np.hypot(mx - target[0], my - target[1]) < 0.5
    assert np.hypot(*(np.array(belief.map_xy()) - target)) < 1.0
    assert spreads[-1] < 0.5 * spreads[0]  # repeated detections sharpen it


def test_a_detection_without_position_model_stays_flat_over_the_view() -> None:
    walls = _walls()
    spec = SensorSpec(2.0, 3.0, 0.9, 0.01)  # no detection_sigma_m: the paper's detector
    belief = TargetBelief.uniform(FRAME, ~walls)
    obs = _observe(walls, 2.0, 2.0, spec, (3.0, 2.0))
    belief.update([obs], walls)
    values = belief.probabilities[obs.cells[:, 0], obs.cells[:, 1]][~obs.occupied]
    assert np.ptp(values) < 1e-12


def test_a_report_outside_every_view_weighs_as_a_false_alarm() -> None:
    walls = _walls()
    spec = SensorSpec(1.0, 1.5, 0.9, 0.05, detection_sigma_m=0.3)
    far = TargetBelief.uniform(FRAME, ~walls)
    far.update([_observe(walls, 2.0, 2.0, spec, (8.0, 8.0))], walls)
    # A false alarm says "the target in view was missed": P(z | x ∈ V) / P(z | x ∉ V) =
    # (1 − Pd)·Pfa / Pfa, the update of a look that saw nothing with a perfect-Pfa detector.
    nothing = TargetBelief.uniform(FRAME, ~walls)
    nothing.update([_observe(walls, 2.0, 2.0, SensorSpec(1.0, 1.5, 0.9, 0.0), None)], walls)
    np.testing.assert_allclose(far.probabilities, nothing.probabilities, rtol=1e-9)


_xy = st.floats(0.2, 9.8, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(
        st.tuples(_xy, _xy, st.booleans(), _xy, _xy), min_size=1, max_size=8),
    pd=st.floats(0.3, 1.0),
    pfa=st.floats(0.0, 0.2),
    sigma=st.floats(0.05, 3.0),
)
def test_belief_stays_normalised_and_off_walls_after_any_detections(
    steps: list[tuple[float, float, bool, float, float]], pd: float, pfa: float, sigma: float,
) -> None:
    walls = _walls()
    belief = TargetBelief.uniform(FRAME, ~walls)
    spec = SensorSpec(1.5, 2.5, pd, pfa, detection_sigma_m=sigma)
    for x, y, detect, zx, zy in steps:
        if walls[FRAME.point_to_cell(x, y)]:
            continue
        belief.update([_observe(walls, x, y, spec, (zx, zy) if detect else None)], walls)
        p = belief.probabilities
        assert np.all(p >= 0.0) and np.all(np.isfinite(p))
        assert abs(float(p.sum()) - 1.0) < 1e-9
        assert float(p[walls].sum()) == 0.0


BIG = Frame(0.0, 0.0, 0.25, 80, 80)  # 20 m × 20 m


@settings(max_examples=40, deadline=None)
@given(
    sigma=st.floats(0.25, 2.0),
    fx=st.floats(0.0, 1.0),
    fy=st.floats(0.0, 1.0),
    pd=st.floats(0.3, 1.0),
    pfa=st.floats(0.0, 0.2),
)
def test_located_detection_likelihood_integrates_to_the_detection_probability(
    sigma: float, fx: float, fy: float, pd: float, pfa: float,
) -> None:
    """Summed over the cells of a view that holds the whole Gaussian (5σ from every edge),
    ``Σ_x P(z | x) = Pd · Σ φ_σ(z − x) δ² + (1 − Pd) · Pfa = Pd + (1 − Pd) · Pfa``: the
    Gaussian integrates to 1 (its normaliser is 1 / (2πσ²)). With a uniform prior over the
    N cells, all in view, the filter's evidence ``Σ_x b(x) P(z | x)`` is that sum over N."""
    margin = 5.0 * sigma
    z = (margin + fx * (BIG.width_m - 2 * margin), margin + fy * (BIG.height_m - 2 * margin))
    rows, cols = np.indices(BIG.shape)
    everything = np.stack([rows.ravel(), cols.ravel()], axis=1)
    spec = SensorSpec(10.0, 30.0, pd, pfa, detection_sigma_m=sigma)
    obs = Observation("r1", 10.0, 10.0, spec, everything, np.zeros(BIG.size, bool),
                      detected=True, detection_xy=z)
    belief = TargetBelief.uniform(BIG)
    result = belief.update([obs])
    assert result.evidence * BIG.size == pytest.approx(pd + (1.0 - pd) * pfa, rel=1e-4)
    # The detector's report is unbiased: with Pfa = 0 the posterior is that Gaussian around z.
    if pfa == 0.0:
        assert belief.mean_xy() == pytest.approx(z, abs=1e-4)
