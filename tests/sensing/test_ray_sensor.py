"""RaySensor detection model, SensorSpec validation and Observation invariants."""

from __future__ import annotations

import numpy as np
import pytest

from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.sensing import Observation, RaySensor, Sensor, SensorSpec

FRAME = Frame(0.0, 0.0, 1.0, 6, 6)
WALL = np.zeros((6, 6), dtype=bool)
WALL[:, 3] = True  # a full wall at column 3 (x in [3, 4))


def test_perfect_detector_sees_target_in_view_not_behind_wall() -> None:
    sensor = RaySensor(SensorSpec(5.0, 10.0))
    rng = np.random.default_rng(1)
    obs = sensor.sense(WALL, FRAME, 1.5, 2.5, [[2.2, 4.9]], rng, agent="a")
    assert obs.detected and obs.detection_xy == (2.2, 4.9) and not obs.false_alarm
    assert obs.agent == "a" and (obs.x_m, obs.y_m) == (1.5, 2.5)
    hidden = sensor.sense(WALL, FRAME, 1.5, 2.5, [[4.5, 2.5]], rng)
    assert not hidden.detected and hidden.detection_xy is None
    no_targets = sensor.sense(WALL, FRAME, 1.5, 2.5, np.zeros((0, 2)), rng)
    assert not no_targets.detected


def test_false_alarm_lands_on_an_observed_free_cell() -> None:
    spec = SensorSpec(5.0, 10.0, detection_probability=0.0, false_alarm_probability=1.0)
    for seed in range(20):
        rng = np.random.default_rng(seed)
        obs = RaySensor(spec).sense(WALL, FRAME, 1.5, 2.5, [[2.5, 2.5]], rng)
        assert obs.detected and obs.false_alarm
        cell = FRAME.world_to_cell([obs.detection_xy])[0]
        assert any((cell == c).all() for c in obs.cells)
        assert cell[1] < 3  # a free observed cell: neither the wall nor behind it


def test_detection_rate_matches_pd() -> None:
    spec = SensorSpec(2.0, 3.0, detection_probability=0.7, false_alarm_probability=0.0)
    sensor = RaySensor(spec)
    rng = np.random.default_rng(12345)
    hits = sum(sensor.sense(WALL, FRAME, 1.5, 2.5, [[1.5, 3.5]], rng).detected for _ in range(2000))
    assert abs(hits / 2000 - 0.7) < 0.05  # 5 standard deviations


def test_rng_use_does_not_depend_on_outcome() -> None:
    sensor = RaySensor(SensorSpec(1.0, 2.0, 0.5, 0.5))
    g1, g2 = np.random.default_rng(7), np.random.default_rng(7)
    sensor.sense(WALL, FRAME, 1.5, 2.5, [[1.5, 2.5], [5.5, 5.5]], g1)
    sensor.sense(WALL, FRAME, 0.5, 0.5, [[5.5, 0.5], [5.5, 5.5]], g2)
    assert g1.random() == g2.random()


def test_occupancy_map_input_treats_unknown_as_wall() -> None:
    occ = np.zeros((6, 6), dtype=np.int8)
    occ[:, 3] = -1
    true_map = OccupancyMap(FRAME, occ)
    obs = RaySensor(SensorSpec(5.0, 10.0)).sense(
        true_map, FRAME, 1.5, 2.5, [[5.5, 2.5]], np.random.default_rng(0)
    )
    assert not obs.detected
    assert obs.cells[:, 1].max() == 3 and obs.occupied[obs.cells[:, 1] == 3].all()


def test_observation_is_frozen_and_validated() -> None:
    sensor = RaySensor(SensorSpec(1.0, 2.0))
    assert isinstance(sensor, Sensor)
    obs = sensor.sense(WALL, FRAME, 1.5, 2.5, [], np.random.default_rng(0))
    with pytest.raises(ValueError):
        obs.cells[0, 0] = 5
    with pytest.raises(AttributeError):
        obs.detected = True  # type: ignore[misc]
    with pytest.raises(ValueError):
        Observation("a", 0.0, 0.0, sensor.spec, [[0, 0]], [True, False], detected=False)
    with pytest.raises(ValueError):
        Observation("a", 0.0, 0.0, sensor.spec, [[0, 0]], [True], detected=True)


@pytest.mark.parametrize(
    "args",
    [(-0.1, 1.0), (float("nan"), 1.0), (1.0, 0.0), (1.0, 1.0, 1.5), (1.0, 1.0, 1.0, -0.1)],
)
def test_sensor_spec_validation(args: tuple[float, ...]) -> None:
    with pytest.raises(ValueError):
        SensorSpec(*args)
