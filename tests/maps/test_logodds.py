"""Log-odds occupancy grid: update algebra, masks, decay, ROS round trip."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.errors import OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.logodds import InverseSensorModel, OccupancyGridMap, binary_entropy_bits
from teamsearch.sensing import RaySensor, SensorSpec

FRAME = Frame(0.0, 0.0, 0.5, 4, 5)
REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"

cells_st = st.lists(
    st.tuples(st.integers(0, 3), st.integers(0, 4), st.booleans()), min_size=0, max_size=12
)


def _split(obs: list[tuple[int, int, bool]]) -> tuple[np.ndarray, np.ndarray]:
    cells = np.array([[r, c] for r, c, _ in obs], dtype=np.int64).reshape(-1, 2)
    occupied = np.array([o for _, _, o in obs], dtype=bool)
    return cells, occupied


@settings(max_examples=60, deadline=None)
@given(cells_st, cells_st)
def test_two_updates_commute_without_clamping(a: list, b: list) -> None:
    # Wide clamps: at most 24 increments of ±2.2 never reach ±100.
    model = InverseSensorModel(l_min=-100.0, l_max=100.0)
    g1, g2, g3 = (OccupancyGridMap(FRAME, model) for _ in range(3))
    ca, oa = _split(a)
    cb, ob = _split(b)
    g1.update(ca, oa)
    g1.update(cb, ob)
    g2.update(cb, ob)
    g2.update(ca, oa)
    g3.update(np.concatenate([ca, cb]), np.concatenate([oa, ob]))
    np.testing.assert_allclose(g1.log_odds, g2.log_odds, atol=1e-12)
    np.testing.assert_allclose(g1.log_odds, g3.log_odds, atol=1e-12)
    np.testing.assert_array_equal(g1.seen_mask(), g2.seen_mask())


@settings(max_examples=40, deadline=None)
@given(cells_st)
def test_log_odds_stay_clamped_and_entropy_in_bounds(a: list) -> None:
    model = InverseSensorModel(l_min=-3.0, l_max=3.0)
    g = OccupancyGridMap(FRAME, model)
    for _ in range(3):
        g.update(*_split(a))
    assert g.log_odds.min() >= -3.0 and g.log_odds.max() <= 3.0
    h = g.entropy_bits()
    assert np.all(h >= 0.0) and np.all(h <= 1.0)
    assert g.total_entropy_bits() <= FRAME.size + 1e-9
    # The three masks partition the grid.
    parts = g.free_mask().astype(int) + g.occupied_mask() + g.unknown_mask()
    assert np.all(parts == 1)


@settings(max_examples=40, deadline=None)
@given(cells_st, st.lists(st.booleans(), min_size=FRAME.size, max_size=FRAME.size))
def test_entropy_of_some_cells_is_the_entropy_of_their_probability(a: list, pick: list) -> None:
    """Against the formula on the probabilities: the whole grid, and a mask of it (the cells
    outside the mask are 0 bits)."""
    g = OccupancyGridMap(FRAME)
    g.update(*_split(a))
    oracle = binary_entropy_bits(1.0 / (1.0 + np.exp(-g.log_odds)))
    np.testing.assert_allclose(g.entropy_bits(), oracle, rtol=0, atol=1e-15)
    where = np.array(pick, dtype=bool).reshape(FRAME.shape)
    np.testing.assert_allclose(g.entropy_bits(where=where), np.where(where, oracle, 0.0),
                               rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="shape"):
        g.entropy_bits(where=where[:, :-1])


def test_repeated_cell_counts_each_time_then_clamps_once() -> None:
    model = InverseSensorModel()
    g = OccupancyGridMap(FRAME, model)
    g.update([[1, 1], [1, 1]], [True, True])
    assert g.log_odds[1, 1] == pytest.approx(min(2 * math.log(9.0), model.l_max))
    g.update([[2, 2], [2, 2]], [True, False])  # a hit and a miss cancel exactly
    assert g.log_odds[2, 2] == pytest.approx(0.0)
    assert g.seen_mask()[2, 2] and g.unknown_mask()[2, 2]


def test_one_observation_makes_a_cell_known() -> None:
    g = OccupancyGridMap(FRAME)
    g.update([[0, 0], [0, 1]], [True, False])
    assert g.occupied_mask()[0, 0] and g.known_mask()[0, 0]
    assert g.free_mask()[0, 1] and g.known_mask()[0, 1]
    assert g.probability()[0, 0] == pytest.approx(0.9)
    assert g.probability()[0, 1] == pytest.approx(0.1)
    assert int(g.unknown_mask().sum()) == FRAME.size - 2
    assert g.entropy_bits()[0, 0] == pytest.approx(-(0.9 * math.log2(0.9) + 0.1 * math.log2(0.1)))
    assert g.entropy_bits(known_as_zero=True)[0, 0] == 0.0
    assert g.entropy_bits()[3, 3] == 1.0


def test_decay_halves_log_odds_after_one_half_life() -> None:
    g = OccupancyGridMap(FRAME)
    g.update([[0, 0], [3, 4]], [True, False])
    before = g.log_odds.copy()
    g.decay(dt_s=2.0, half_life_s=2.0)
    np.testing.assert_allclose(g.log_odds, before / 2.0)
    # Half certainty: log-odds ln 9 -> ln 3, p = 0.75; the cell is no longer known.
    assert g.probability()[0, 0] == pytest.approx(0.75)
    assert g.unknown_mask()[0, 0] and g.seen_mask()[0, 0]
    g.decay(dt_s=1.0, half_life_s=math.inf)
    np.testing.assert_allclose(g.log_odds, before / 2.0)
    with pytest.raises(ValueError):
        g.decay(dt_s=-1.0, half_life_s=1.0)


def test_ros_round_trip_and_seeding() -> None:
    occ = np.array(
        [[-1, 0, 100, 50, 0], [0, 0, 0, 0, 0], [-1, -1, -1, -1, -1], [100, 100, 0, 3, 97]],
        dtype=np.int8,
    )
    g = OccupancyGridMap.from_occupancy_map(OccupancyMap(FRAME, occ))
    out = g.to_occupancy_map().occupancy
    # 50 is unknown (p = 0.5); 3 and 97 are within the default known threshold 0.8.
    expected = occ.copy()
    expected[0, 3] = -1
    expected[3, 3] = 0
    expected[3, 4] = 100
    np.testing.assert_array_equal(out, expected)
    np.testing.assert_array_equal(g.seen_mask(), occ != -1)
    assert g.log_odds[0, 2] == g.model.l_max and g.log_odds[0, 1] == g.model.l_min


def test_copy_is_independent_and_bad_cells_raise() -> None:
    g = OccupancyGridMap(FRAME)
    h = g.copy()
    h.update([[0, 0]], [True])
    assert g.log_odds[0, 0] == 0.0 and h.log_odds[0, 0] > 0.0
    with pytest.raises(OutOfBoundsError):
        g.update([[4, 0]], [True])
    with pytest.raises(ValueError):
        g.update([[0, 0]], [True, False])
    with pytest.raises(ValueError):
        g.log_odds[0, 0] = 1.0  # read-only view


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"p_hit": 0.5}, "p_hit"),
        ({"p_miss": 0.7}, "p_miss"),
        ({"l_min": 0.0}, "l_min"),
        ({"l_max": math.inf}, "l_max"),
        ({"known_threshold": 1.0}, "known_threshold"),
    ],
)
def test_model_validation(kwargs: dict, fragment: str) -> None:
    with pytest.raises(ValueError, match=fragment):
        InverseSensorModel(**kwargs)


def test_binary_entropy_symmetric() -> None:
    p = np.linspace(0.0, 1.0, 11)
    np.testing.assert_allclose(binary_entropy_bits(p), binary_entropy_bits(1.0 - p), atol=1e-12)
    assert binary_entropy_bits([0.25])[0] == pytest.approx(0.8112781244591328)


def test_seeding_from_a_real_ros_map_round_trips_its_counts() -> None:
    ros = load_map(DATA / "rosmaps" / "turtlebot3_world" / "map.yaml")
    g = OccupancyGridMap.from_occupancy_map(ros)
    # The README's counts for this map: 7939 free, 795 occupied, 138722 unknown.
    assert int(g.free_mask().sum()) == 7939
    assert int(g.occupied_mask().sum()) == 795
    assert int(g.unknown_mask().sum()) == 138722
    np.testing.assert_array_equal(g.to_occupancy_map().occupancy, ros.occupancy)
    # Unknown cells carry 1 bit each; known ones sit at the clamp.
    h_clamp = float(binary_entropy_bits([1.0 / (1.0 + math.exp(4.6))])[0])
    assert g.total_entropy_bits() == pytest.approx(138722 + (7939 + 795) * h_clamp)
    assert g.total_entropy_bits(known_as_zero=True) == pytest.approx(138722.0)


def test_integrate_equals_one_update_of_all_scans() -> None:
    frame = Frame(0.0, 0.0, 0.5, 10, 10)
    occ = np.zeros(frame.shape, dtype=bool)
    occ[5, 2:8] = True
    sensor = RaySensor(SensorSpec(1.5, 2.0))
    rng = np.random.default_rng(0)
    scans = [sensor.sense(occ, frame, x, y, [], rng) for x, y in ((1.2, 1.1), (2.3, 1.6))]
    a, b = OccupancyGridMap(frame), OccupancyGridMap(frame)
    a.integrate(scans)
    b.update(np.concatenate([s.cells for s in scans]), np.concatenate([s.occupied for s in scans]))
    np.testing.assert_array_equal(a.log_odds, b.log_odds)
    assert a.occupied_mask()[5, 2:8].any() and not a.occupied_mask()[:5].any()
    a.integrate([])
    np.testing.assert_array_equal(a.log_odds, b.log_odds)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.one_of(cells_st, st.just("decay"), st.just("query")), max_size=8))
def test_entropy_kept_between_queries_is_the_fresh_formula_exactly(ops: list) -> None:
    """The map keeps H per cell between queries and refreshes only the updated cells: after
    any mix of updates, decays and queries every value (and the total) is bit-identical to
    the formula applied to the whole grid now."""
    g = OccupancyGridMap(FRAME)
    g.total_entropy_bits()  # the kept grid exists from the start
    for op in [*ops, "query"]:
        if op == "decay":
            g.decay(1.0, 2.0)
        elif op != "query":
            g.update(*_split(op))
        oracle = binary_entropy_bits(1.0 / (1.0 + np.exp(-g.log_odds)))
        np.testing.assert_array_equal(g.entropy_bits(), oracle)
        assert g.total_entropy_bits() == float(oracle.sum())
        known = g.known_mask()
        assert g.total_entropy_bits(known_as_zero=True) == float(
            np.where(known, 0.0, oracle).sum())
