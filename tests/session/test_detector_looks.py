"""Negative information only from looks a detector made (issue 16, item 0), without ROS.

A camera detector reports at its own rate; the session senses at another. The belief may be
corrected only with the detector's looks (:class:`DetectorLooks`), and a found target stays
found in one-time search and tracked in continuous search. The house is a held-out HouseExpo
plan (report half of quality-v1).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from teamsearch.belief import StaticMotion
from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.registry import make_planner
from teamsearch.planning.types import RobotSpec
from teamsearch.sensing import Observation, SensorSpec, visible_cells
from teamsearch.session import DetectorLooks, SearchSession, SessionConfig

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
HOUSE = DATA / "floorplans" / "houseexpo_png" / "5c4be780b96b712ac871b4812ed81222.png"
SENSOR = SensorSpec(1.0, 1.5, detection_probability=1.0, detection_sigma_m=0.3)
SPEC = RobotSpec("alpha", 1.0, 1.0, 1.5, 0.2, 1)
DETECTOR_HZ = 10.0
SENSE_HZ = 2.0
SPEED_MPS = 0.5
DETECTOR_REACH_M = 0.7
"""The person detector fires only when the target is this close (the person must fill enough
of the image), inside the configured 1 m view: the team's view still covers the target for a
while after the last report, as with a real camera."""


@pytest.fixture(scope="module")
def house() -> OccupancyMap:
    return load_map(HOUSE, resolution_m=0.1)


def _corridor(house: OccupancyMap) -> tuple[np.ndarray, tuple[float, float]]:
    """A straight 6 m drive along the longest clear row of the house (0.4 m from any wall),
    and a target 0.6 m beside its first third."""
    clear = ndimage.distance_transform_edt(house.free_mask) * house.frame.resolution_m >= 0.6
    best = (0, 0, 0)
    for r in range(clear.shape[0]):
        run = 0
        for c in range(clear.shape[1]):
            run = run + 1 if clear[r, c] else 0
            if run > best[0]:
                best = (run, r, c)
    run, r, c_end = best
    res = house.frame.resolution_m
    assert run * res >= 6.0, "the house has no 6 m clear row"
    (x0, y0), (x1, _) = house.frame.cell_to_world([[r, c_end - run + 1], [r, c_end - run + 60]])
    n = round((x1 - x0) / (SPEED_MPS / DETECTOR_HZ)) + 1
    path = np.column_stack([np.linspace(x0, x1, n), np.full(n, y0)])
    return path, (float(x0 + 2.0), float(y0 + 0.6))


def _view(session: SearchSession, walls: np.ndarray, xy: np.ndarray,
          detection: tuple[float, float] | None = None) -> Observation:
    cells, occ = visible_cells(walls, session.frame, float(xy[0]), float(xy[1]),
                               SENSOR.fov_half_width_m, SENSOR.range_m)
    return Observation("alpha", float(xy[0]), float(xy[1]), SENSOR, cells, occ,
                       detected=detection is not None, detection_xy=detection)


def _in_view(walls: np.ndarray, house: OccupancyMap, xy: np.ndarray,
             target: tuple[float, float], reach_m: float = SENSOR.fov_half_width_m) -> bool:
    cells, _ = visible_cells(walls, house.frame, float(xy[0]), float(xy[1]), reach_m,
                             SENSOR.range_m)
    cell = house.frame.world_to_cell_unchecked(np.array([target]))[0]
    return bool(np.any((cells[:, 0] == cell[0]) & (cells[:, 1] == cell[1])))


def _drive(house: OccupancyMap, *, every_step_is_a_look: bool, decay_half_life_s: float | None
           ) -> tuple[list[float], list[float], SearchSession]:
    """Drive past the target: the detector reports it at 10 Hz while it is in view (positives
    only), the session senses at 2 Hz. Returns the estimate's distance to the last report and
    the probability within 1 m after each sensing step since the first report."""
    walls = house.occupied_mask
    session = SearchSession(house.frame, [SPEC], make_planner("hierarchical"),
                            np.random.default_rng(0), motion=StaticMotion(0.0),
                            config=SessionConfig(decay_half_life_s=decay_half_life_s,
                                                 found_probability=0.9),
                            known_map=house)
    ledger = DetectorLooks({"alpha": None})
    ledger.start("alpha", 0.0)
    path, target = _corridor(house)
    rng = np.random.default_rng(3)
    per_sense = int(DETECTOR_HZ / SENSE_HZ)
    last_report: tuple[float, float] | None = None
    errors: list[float] = []
    concentration: list[float] = []
    poses: dict[float, np.ndarray] = {}
    for i, xy in enumerate(path):
        t = i / DETECTOR_HZ
        poses[round(t, 6)] = xy
        if _in_view(walls, house, xy, target, DETECTOR_REACH_M):
            z = (target[0] + 0.05 * rng.standard_normal(), target[1] + 0.05 * rng.standard_normal())
            ledger.positive("alpha", t, z, received_s=t + 0.03)
            last_report = z
        if i % per_sense or i == 0:
            continue
        looks = [_view(session, walls, poses[round(look.t_s, 6)],
                       look.detections_xy[0] if look.detections_xy else None)
                 for look in ledger.take("alpha", t)]
        current = _view(session, walls, xy)
        if every_step_is_a_look and not looks:
            looks = [current]  # the old rule: a sensing step without a message saw nothing
        fused = session.integrate([current], 1.0 / SENSE_HZ, looks=looks)
        if fused.found_now:
            session.mark_found(t)
        if last_report is not None:
            est = session.estimate()
            errors.append(math.dist(est.mean_xy, last_report))
            concentration.append(est.probability_within_radius)
    assert last_report is not None and not _in_view(walls, house, path[-1], target)
    return errors, concentration, session


@pytest.mark.parametrize("decay_half_life_s", [None, 30.0], ids=["one-time", "continuous"])
def test_gaps_between_a_detectors_messages_do_not_erase_the_target(
        house: OccupancyMap, decay_half_life_s: float | None) -> None:
    errors, concentration, session = _drive(house, every_step_is_a_look=False,
                                            decay_half_life_s=decay_half_life_s)
    assert session.found_s is not None
    assert max(errors) < 1.0, errors
    assert concentration[-1] >= 0.9
    if decay_half_life_s is not None:
        assert session.tracking()  # continuous search: the team keeps converging on it


def test_the_old_rule_erases_the_target(house: OccupancyMap) -> None:
    """Counting every sensing step without a message as a look that saw nothing (the rule
    before) loses the target once the robot drives on: the test above can fail."""
    errors, concentration, _ = _drive(house, every_step_is_a_look=True, decay_half_life_s=30.0)
    assert max(errors) > 1.0 or concentration[-1] < 0.5


def test_a_found_target_stays_found_in_one_time_search(house: OccupancyMap) -> None:
    """After the find, a look at the target that saw nothing moves nothing in one-time search;
    in continuous search it is evidence that the target has moved."""
    walls = house.occupied_mask
    _, target = _corridor(house)
    xy = np.array([target[0], target[1] - 0.6])
    moved = {}
    for half_life in (None, 30.0):
        session = SearchSession(house.frame, [SPEC], make_planner("hierarchical"),
                                np.random.default_rng(0), motion=StaticMotion(0.0),
                                config=SessionConfig(decay_half_life_s=half_life),
                                known_map=house)
        for _ in range(3):
            fused = session.integrate([_view(session, walls, xy, target)], 0.5)
            if fused.found_now:
                session.mark_found(1.0)
        assert session.found_s is not None
        before = session.estimate()
        session.integrate([_view(session, walls, xy)], 0.5)
        after = session.estimate()
        moved[half_life] = math.dist(before.mean_xy, after.mean_xy)
        assert after.found
    assert moved[None] == pytest.approx(0.0, abs=1e-9)
    assert moved[30.0] > 1.0


@settings(max_examples=60, deadline=None)
@given(rate=st.one_of(st.none(), st.floats(0.5, 50.0)),
       events=st.lists(st.tuples(st.floats(0.0, 0.5), st.booleans(), st.booleans()),
                       max_size=60))
def test_inferred_looks_fall_only_in_silences(rate: float | None,
                                              events: list[tuple[float, bool, bool]]) -> None:
    """Under any schedule of messages and sensing steps: every reported look comes out once,
    in order; a look is inferred only with a rate, after every message received before it,
    at least ``grace_periods / rate`` before the step that infers it, one period apart."""
    ledger = DetectorLooks({"r": rate})
    ledger.start("r", 0.0)
    t = 0.0
    sent: list[float] = []
    got: list[float] = []
    inferred: list[float] = []
    last_rx = 0.0
    for gap, message, sense in events:
        t += gap
        if message:
            ledger.explicit("r", t, (), received_s=t)
            sent.append(t)
            last_rx = t
        if sense:
            for look in ledger.take("r", t):
                if look.inferred:
                    assert rate is not None
                    assert look.t_s > last_rx - 1e-9
                    assert look.t_s <= t - ledger.grace_periods / rate + 1e-6
                    inferred.append(look.t_s)
                else:
                    got.append(look.t_s)
    got += [look.t_s for look in ledger.take("r", t) if not look.inferred]
    assert got == sent
    if rate is None:
        assert not inferred
    else:
        assert np.all(np.diff(inferred) >= 1.0 / rate - 1e-6)
        assert len(inferred) <= t * rate + 1e-6
