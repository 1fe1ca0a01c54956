"""Planning value types: validation, immutability, building a view from the world model."""

from __future__ import annotations

import numpy as np
import pytest

from teamsearch.belief import TargetBelief
from teamsearch.geometry import Frame
from teamsearch.maps.logodds import OccupancyGridMap
from teamsearch.planning import (
    Candidate,
    Planner,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotSpec,
    RobotState,
    TeamPlan,
    make_planner,
)

FRAME = Frame(-1.0, 2.0, 0.5, 6, 8)


def test_view_from_world_model_maps() -> None:
    grid = OccupancyGridMap(FRAME)
    grid.update([[0, 0], [0, 1], [2, 3]], [True, False, False])
    belief = TargetBelief.uniform(FRAME)
    view = PlanningView.from_maps(grid, belief)
    assert view.frame == FRAME
    assert view.known.occupancy[0, 0] == 100 and view.known.occupancy[0, 1] == 0
    assert view.known.occupancy[5, 7] == -1
    np.testing.assert_allclose(view.entropy_bits, grid.entropy_bits())
    assert view.target_probability is not None
    assert view.target_probability.sum() == pytest.approx(1.0)
    ternary = PlanningView.from_maps(grid, known_as_zero=True)
    assert ternary.entropy_bits[0, 1] == 0.0 and ternary.entropy_bits[5, 7] == 1.0
    assert ternary.target_probability is None
    # without a belief, the target objective uses the paper's prior: uniform over the cells
    # still to search
    prior = ternary.value_grid("target")
    todo = ternary.unsearched_mask
    assert prior.sum() == pytest.approx(1.0) and np.all(prior[~todo] == 0.0)
    assert np.allclose(prior[todo], 1.0 / todo.sum())
    with pytest.raises(ValueError):
        view.entropy_bits[0, 0] = 2.0


def test_view_rejects_bad_arrays() -> None:
    occ = np.zeros(FRAME.shape, np.int8)
    with pytest.raises(ValueError, match="entropy_bits shape"):
        PlanningView.from_arrays(FRAME, occ, entropy_bits=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="≥ 0"):
        PlanningView.from_arrays(FRAME, occ, entropy_bits=-np.ones(FRAME.shape))
    with pytest.raises(ValueError, match="target_probability"):
        PlanningView.from_arrays(FRAME, occ, target_probability=np.full(FRAME.shape, np.nan))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"objective": "entropy"}, "objective"),
        ({"horizon_s": -1.0}, "horizon_s"),
        ({"sample_dt_s": float("inf")}, "sample_dt_s"),
        ({"travel_cost_weight": -0.1}, "travel_cost_weight"),
        ({"frontier_adjacency": 6}, "frontier_adjacency"),
        ({"unknown_cost": 0.5}, "unknown_cost"),
        ({"inflation_radius_m": -0.2}, "inflation_radius_m"),
        ({"max_local_candidates": 0}, "max_local_candidates"),
        ({"search_downsample": 0}, "search_downsample"),
        ({"frontier_tile_m": 0.0}, "frontier_tile_m"),
        ({"search_radius_factor": 0.0}, "search_radius_factor"),
    ],
)
def test_config_validation_names_the_field(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        PlannerConfig(**kwargs)  # type: ignore[arg-type]


def test_config_downsample_and_robot_validation() -> None:
    cfg = PlannerConfig()
    assert cfg.downsample_for((200, 200)) == 1
    assert cfg.downsample_for((1000, 1000)) == 4
    assert PlannerConfig(search_downsample=3).downsample_for((10, 10)) == 3
    assert PlannerConfig(unknown_cost=float("inf")).unknown_cost == float("inf")
    with pytest.raises(ValueError, match="max_speed_mps"):
        RobotSpec("a", 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="rank"):
        RobotSpec("a", 1.0, 1.0, 1.0, rank=0)
    with pytest.raises(ValueError, match="detection_probability"):
        RobotSpec("a", 1.0, 1.0, 1.0, detection_probability=1.5)
    with pytest.raises(ValueError, match="finite"):
        RobotState(RobotSpec("a", 1.0, 1.0, 1.0), float("nan"), 0.0)


def test_plans_are_frozen_and_addressable() -> None:
    plan = TeamPlan("x", (RobotPlan("a", "no-plan", "blocked"),))
    assert plan.for_robot("a").reason == "blocked" and not plan.for_robot("a").ok
    with pytest.raises(KeyError, match="robots: \\['a'\\]"):
        plan.for_robot("b")
    with pytest.raises(ValueError, match="status"):
        RobotPlan("a", "maybe")  # type: ignore[arg-type]
    assert isinstance(make_planner("hierarchical"), Planner)
    assert not isinstance(object(), Planner)


def test_trusted_many_builds_the_same_candidates_as_the_constructor() -> None:
    def ro(a: np.ndarray) -> np.ndarray:
        a.setflags(write=False)
        return a

    cols = (["global", "local"], [(1, 2), (3, 4)],
            [ro(np.array([[0, 0], [1, 2]])), ro(np.array([[0, 0], [3, 4]]))],
            [ro(np.array([[0.5, 0.5], [2.5, 1.5]])), ro(np.array([[0.5, 0.5], [4.5, 3.5]]))],
            [ro(np.array([[1.0, 1.0]])), ro(np.zeros((0, 2)))], [3.0, 0.0], [1.0, 2.0],
            [2.0, -2.0], [2.2, 5.0], [ro(np.array([[1, 1]])), ro(np.zeros((0, 2), np.int64))],
            [2.4, 5.1])
    many = Candidate.trusted_many(*cols)
    assert len(many) == 2
    for i, c in enumerate(many):
        ref = Candidate(*(col[i] for col in cols))
        for name in ref.__dataclass_fields__:
            a, b = getattr(c, name), getattr(ref, name)
            if isinstance(b, np.ndarray):
                np.testing.assert_array_equal(a, b)
            else:
                assert a == b
        with pytest.raises(AttributeError):
            c.utility = 0.0  # type: ignore[misc]
