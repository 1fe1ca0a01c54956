"""The ROS-free search core: decentralised claims = in-process hierarchy, sensing, events."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning.hierarchical import HierarchicalPlanner
from teamsearch.planning.registry import make_planner
from teamsearch.planning.types import PlannerConfig, PlanningView, RobotState
from teamsearch.ros.core import (
    AGENT_REPLAN_AT_ONCE,
    ClaimedPath,
    SearchCore,
    own_reasons,
    plan_with_claims,
    robot_spec,
)
from teamsearch.ros.messages import Detection, DetectorLook, Pose2D
from teamsearch.ros.params import RosParams
from teamsearch.ros.ratelimit import RateLimitedLogger
from teamsearch.sim.scenarios import get_scenario


def _params(robot_extra: dict[str, float] | None = None, **kw: object) -> RosParams:
    robots = {
        f"robot{i}": {"rank": i, "max_speed_mps": 1.0, "fov_half_width_m": 1.0, "range_m": 2.0,
                      "radius_m": 0.2, **(robot_extra or {})}
        for i in (1, 2, 3)
    }
    return RosParams.model_validate({"robots": robots, **kw})


def _paper_view() -> tuple[PlanningView, OccupancyMap]:
    true_map = get_scenario("paper-13m-3r-v1").true_map
    occ = np.array(true_map.occupancy)
    known = np.full(occ.shape, -1, np.int8)
    known[:40, :60] = occ[:40, :60]  # the lower-left part is known
    return PlanningView.from_arrays(true_map.frame, known), true_map


@settings(max_examples=8)
@given(starts=st.lists(st.tuples(st.integers(0, 9), st.integers(0, 9)), min_size=3, max_size=3,
                       unique=True))
def test_decentralised_step_equals_in_process_hierarchy(starts: list[tuple[int, int]]) -> None:
    """Robot n planned from the leaders' PATHS gives exactly the in-process plan of robot n."""
    view, _ = _paper_view()
    params = _params()
    free = np.argwhere(view.known.free_mask[:40, :60])
    states = []
    for robot, (i, j) in zip(params.ranked(), starts):
        r, c = free[(i * 97 + j * 31) % len(free)]
        x, y = view.frame.cell_to_world([[r, c]])[0]
        states.append(RobotState(robot_spec(robot), float(x), float(y)))
    planner = HierarchicalPlanner(PlannerConfig.paper())  # plan_with_claims: Algorithm 1
    rng = np.random.default_rng(0)
    team = planner.plan(view, states, rng)
    claimed: list[ClaimedPath] = []
    for robot, state in zip(params.ranked(), states):
        alone = plan_with_claims(planner, view, state, claimed, rng)
        expected = team.for_robot(robot.name)
        assert alone.status == expected.status
        np.testing.assert_array_equal(alone.waypoints_xy, expected.waypoints_xy)
        assert alone.utility == expected.utility
        claimed.append(ClaimedPath(robot, np.asarray(expected.waypoints_xy)))


def test_claims_change_the_followers_choice() -> None:
    """Without claims the follower would take the leader's area (the test is not vacuous)."""
    view, _ = _paper_view()
    params = _params()
    leader, follower = params.ranked()[:2]
    a = RobotState(robot_spec(leader), 3.0, 2.0)
    b = RobotState(robot_spec(follower), 3.2, 2.0)
    planner = HierarchicalPlanner(PlannerConfig())
    rng = np.random.default_rng(0)
    lead = plan_with_claims(planner, view, a, [], rng)
    free_choice = plan_with_claims(planner, view, b, [], rng)
    claimed_choice = plan_with_claims(planner, view, b, [ClaimedPath(leader, lead.waypoints_xy)],
                                      rng)
    assert claimed_choice.utility < free_choice.utility  # claimed cells are worth nothing
    assert claimed_choice.goal_xy != lead.goal_xy


def test_other_planners_plan_alone() -> None:
    view, _ = _paper_view()
    params = _params()
    state = RobotState(robot_spec(params.ranked()[0]), 3.0, 2.0)
    plan = plan_with_claims(make_planner("nearest-frontier"), view, state, [],
                            np.random.default_rng(0))
    assert plan.robot == "robot1" and plan.status == "ok"


def _core(robot_extra: dict[str, float] | None = None, **kw: object) -> SearchCore:
    return SearchCore(_params(robot_extra, **kw), make_planner("hierarchical"),
                      np.random.default_rng(0))


def test_sense_marks_only_what_the_received_map_knows() -> None:
    frame = Frame(0.0, 0.0, 0.5, 10, 10)
    occ = np.zeros(frame.shape, np.int8)
    occ[:, 6:] = -1       # the right part is unknown to the received map
    occ[4, 2] = 100
    core = _core()
    assert core.on_map(OccupancyMap(frame, occ))
    core.on_pose("robot1", Pose2D(1.25, 1.25, 0.0, 0.0), now_s=0.0)
    assert core.sense(0.0) == 1
    seen = core.grid_map.seen_mask()  # type: ignore[union-attr]
    assert seen.any()
    assert not seen[:, 6:].any()
    assert core.grid_map.occupied_mask()[4, 2]  # type: ignore[union-attr]
    # with unknown_is_seen the FOV covers unknown cells too (robot at the edge of the known part)
    core2 = _core(unknown_is_seen=True)
    core2.on_map(OccupancyMap(frame, occ))
    core2.on_pose("robot1", Pose2D(2.75, 1.25, 0.0, 0.0), now_s=0.0)
    core2.sense(0.0)
    assert core2.grid_map.seen_mask()[:, 6:].any()  # type: ignore[union-attr]


def _open_field(robot_extra: dict[str, float], stamp_s: float = 0.0) -> SearchCore:
    """A core on a free 5 m × 5 m field (0.5 m cells), robot1 at (1.25, 1.25) at time 0."""
    frame = Frame(0.0, 0.0, 0.5, 10, 10)
    core = _core(robot_extra)
    core.on_map(OccupancyMap(frame, np.zeros(frame.shape, np.int8)))
    core.on_pose("robot1", Pose2D(1.25, 1.25, 0.0, stamp_s), now_s=0.0)
    return core


def test_detection_and_negative_information_move_the_belief() -> None:
    """Only the detector's looks correct the belief: a sensing cycle without a message is no
    evidence, an explicit empty look is, and a detection raises the belief where it was seen."""
    core = _open_field({"detection_probability": 0.9, "false_alarm_probability": 0.01})
    core.sense(0.0)
    p = core.belief.probabilities  # type: ignore[union-attr]
    assert p[2, 2] == pytest.approx(p[9, 9])  # no look reported: the view keeps its mass
    assert core.searched()[2, 2] > 0  # type: ignore[index]  # but it counts as searched
    core.on_look(DetectorLook("robot1", (), 0.0), 0.1)
    core.sense(0.25)
    p = core.belief.probabilities  # type: ignore[union-attr]
    assert p[2, 2] / p[9, 9] == pytest.approx(0.1 / 0.99)  # (1 − Pd) / (1 − Pfa), eq. 2
    core.on_detection(Detection("robot1", 1.25, 1.25, 0.5), 0.5)
    core.sense(0.5)
    p = core.belief.probabilities  # type: ignore[union-attr]
    assert p[2, 2] > p[9, 9]
    assert p.sum() == pytest.approx(1.0)


def test_a_look_is_placed_at_the_pose_of_its_stamp() -> None:
    """A detector's frame processed late is weighed at the pose the robot had when it was taken."""
    core = _open_field({"detection_probability": 0.9, "fov_half_width_m": 0.5, "range_m": 0.8},
                       stamp_s=10.0)
    core.on_pose("robot1", Pose2D(3.75, 3.75, 0.0, 10.5), now_s=0.5)
    core.on_look(DetectorLook("robot1", (), 10.0), 0.6)
    core.sense(0.6)
    p = core.belief.probabilities  # type: ignore[union-attr]
    assert p[2, 2] < p[9, 9]  # where the frame was taken
    assert p[7, 7] == pytest.approx(p[9, 9])  # not where the robot is now


def test_a_positives_only_detector_with_a_rate_rules_out_its_silent_looks() -> None:
    """``detector_rate_hz``: each look silent for two periods is a look that saw nothing."""
    core = _open_field({"detection_probability": 0.9, "detector_rate_hz": 10.0})
    core.sense(0.15)
    p = core.belief.probabilities  # type: ignore[union-attr]
    assert p[2, 2] == pytest.approx(p[9, 9])  # the look at 0.1 s may still be in flight
    core.sense(0.45)  # looks at 0.1 and 0.2 s are overdue by two periods
    p = core.belief.probabilities  # type: ignore[union-attr]
    assert p[2, 2] / p[9, 9] == pytest.approx(0.1 ** 2)
    core.on_detection(Detection("robot1", 1.25, 1.25, 0.5), 0.5)
    core.sense(0.55)  # the message accounts for the looks before it arrived
    core.sense(0.65)
    q = core.belief.probabilities  # type: ignore[union-attr]
    assert q[2, 2] > q[9, 9]


def test_events_liveness_and_replan_reasons() -> None:
    frame = Frame(0.0, 0.0, 0.5, 26, 26)
    occ = np.zeros(frame.shape, np.int8)
    occ[:, 14:] = -1
    core = _core(pose_timeout_s=1.0, replan_period_s=5.0)
    assert core.replan_reasons(0.0) == ()  # nothing to plan for yet
    core.on_map(OccupancyMap(frame, occ))
    assert core.on_pose("robot1", Pose2D(1.0, 1.0, 0.0, 0.0), now_s=0.0)
    assert core.on_pose("robot2", Pose2D(2.0, 1.0, 0.0, 0.0), now_s=0.0)
    core.sense(0.0)
    assert core.replan_reasons(0.0) == ("start",)
    team = core.plan_team(0.0)
    assert [p.robot for p in team.plans] == ["robot1", "robot2"]
    assert core.replan_reasons(0.1) == ()
    assert "period" in core.replan_reasons(5.0)
    goal = core.status("robot1").goal_xy
    assert goal is not None
    core.on_pose("robot1", Pose2D(goal[0], goal[1], 0.0, 0.0), now_s=0.5)
    core.on_pose("robot2", Pose2D(2.0, 1.0, 0.0, 0.0), now_s=0.5)
    assert "robot1:arrived" in core.replan_reasons(0.5)
    _, lost = core.update_liveness(1.2)
    assert lost == []
    core.on_pose("robot1", Pose2D(1.0, 1.0, 0.0, 0.0), now_s=1.2)
    _, lost = core.update_liveness(1.8)
    assert lost == ["robot2"]
    assert "team-changed" in core.replan_reasons(1.8)
    assert [p.robot for p in core.plan_team(1.8).plans] == ["robot1"]  # its share goes to robot1
    assert core.on_pose("robot2", Pose2D(2.0, 1.0, 0.0, 0.0), now_s=2.0)  # rejoins
    assert [r.name for r in core.live_robots()] == ["robot1", "robot2"]


def test_path_blocked_event() -> None:
    frame = Frame(0.0, 0.0, 1.0, 1, 6)
    core = _core()
    core.on_map(OccupancyMap(frame, np.zeros(frame.shape, np.int8)))
    core.on_pose("robot1", Pose2D(0.5, 0.5, 0.0, 0.0), now_s=0.0)
    core.sense(0.0)
    core.mark_planned(0.0)
    core.set_goal("robot1", np.array([[0.5, 0.5], [2.5, 0.5], [5.5, 0.5]]))
    assert core.replan_reasons(0.1) == ()
    blocked = np.zeros(frame.shape, np.int8)
    blocked[0, 5] = 100
    core.on_map(OccupancyMap(frame, blocked))
    assert core.replan_reasons(0.6) == ("robot1:blocked",)


def test_an_agent_acts_on_its_own_events_and_the_team_wide_ones_only() -> None:
    """Decentralised: each agent's core records its own path (``set_goal``) and spends its
    cycles with ``mark_planned``; it replans on its own robot's events, not on its peers'."""
    frame = Frame(0.0, 0.0, 1.0, 1, 6)
    core = _core()
    core.on_map(OccupancyMap(frame, np.zeros(frame.shape, np.int8)))
    core.on_pose("robot1", Pose2D(0.5, 0.5, 0.0, 0.0), now_s=0.0)
    core.on_pose("robot2", Pose2D(1.5, 0.5, 0.0, 0.0), now_s=0.0)
    core.sense(0.0)
    core.mark_planned(0.0)
    core.set_goal("robot1", np.array([[0.5, 0.5], [5.5, 0.5]]))
    core.set_goal("robot2", np.array([[1.5, 0.5], [3.5, 0.5]]))
    core.on_pose("robot1", Pose2D(5.5, 0.5, 0.0, 0.0), now_s=0.6)
    reasons = core.replan_reasons(0.6)
    assert reasons == ("robot1:arrived",)  # no team plan applied: nobody counts as "joined"
    assert own_reasons(reasons, "robot1") == ["robot1:arrived"]
    assert own_reasons(reasons, "robot2") == []
    assert own_reasons(("period", "robot2:stuck", "team-changed"), "robot2") == [
        "period", "robot2:stuck", "team-changed"]


def test_an_agents_position_change_passes_the_shared_rate_limit_at_once() -> None:
    """The agent's core takes the agent's reasons served at once: a ``position-changed``
    reported before the first map waits for it, and inside ``min_replan_interval_s`` it is
    served at once where the server's core (the session's default set) makes it wait."""
    frame = Frame(0.0, 0.0, 1.0, 1, 6)
    for at_once, served in ((None, False), (AGENT_REPLAN_AT_ONCE, True)):
        core = (_core() if at_once is None
                else SearchCore(_params(), make_planner("hierarchical"),
                                np.random.default_rng(0), replan_at_once=at_once))
        core.request_replan("position-changed")  # before the map: kept for the session
        assert not core.admits(0.0, ["position-changed"]) and core.last_plan_s is None
        core.on_map(OccupancyMap(frame, np.zeros(frame.shape, np.int8)))
        core.on_pose("robot1", Pose2D(0.5, 0.5, 0.0, 0.0), now_s=0.0)
        core.sense(0.0)
        assert core.replan_reasons(0.0) == ("start", "position-changed")
        core.mark_planned(0.0)
        assert core.last_plan_s == 0.0
        core.request_replan("position-changed")
        assert core.admits(0.2, ["position-changed"]) == served
        assert core.replan_reasons(0.2) == (("position-changed",) if served else ())
        assert not core.admits(0.2, ["higher-plan:robot0"])
        assert core.admits(0.5, ["higher-plan:robot0"])


def test_growing_map_keeps_what_was_seen() -> None:
    small = Frame(0.0, 0.0, 0.5, 8, 8)
    core = _core()
    core.on_map(OccupancyMap(small, np.zeros(small.shape, np.int8)))
    core.on_pose("robot1", Pose2D(1.0, 1.0, 0.0, 0.0), now_s=0.0)
    core.sense(0.0)
    core.mark_planned(0.0)
    seen_before = core.grid_map.seen_mask()  # type: ignore[union-attr]
    big = Frame(-1.0, -1.0, 0.5, 12, 12)  # grew by 2 cells on the low sides
    assert core.on_map(OccupancyMap(big, np.zeros(big.shape, np.int8)))
    seen_after = core.grid_map.seen_mask()  # type: ignore[union-attr]
    np.testing.assert_array_equal(seen_after[2:10, 2:10], seen_before)
    assert seen_after.sum() == seen_before.sum()
    assert core.belief.probabilities.sum() == pytest.approx(1.0)  # type: ignore[union-attr]
    assert "map-reframed" in core.replan_reasons(0.5)


class _Sink:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, message: str) -> None:
        self.lines.append(message)


def test_rate_limited_logger_one_line_per_pair_per_period() -> None:
    now = [0.0]
    sink = _Sink()
    log = RateLimitedLogger(sink, period_s=2.0, clock=lambda: now[0])
    for _ in range(100):
        log.drop("/r1/pose", "NaN")
    log.drop("/r2/pose", "NaN")
    log.drop("/r1/pose", "frame")
    assert len(sink.lines) == 3
    now[0] = 2.5
    log.drop("/r1/pose", "NaN")
    assert sink.lines[-1] == "dropped message on /r1/pose: NaN (100 dropped since last warning)"
    assert log.total_dropped == 103
    assert {(r.topic, r.reason, r.count, r.logged) for r in log.records()} == {
        ("/r1/pose", "NaN", 101, 2), ("/r2/pose", "NaN", 1, 1), ("/r1/pose", "frame", 1, 1)}
    with pytest.raises(ValueError):
        RateLimitedLogger(sink, period_s=-1.0)


def test_a_robot_near_the_end_of_its_path_gets_its_next_plan_before_it_arrives() -> None:
    """``replan_ahead_s``: with 1 s of driving left (top speed 1 m/s, so 1 m of path) the team
    is replanned, once per goal, while the robot is still short of its goal; with 0, only on
    arrival."""
    frame = Frame(0.0, 0.0, 1.0, 1, 8)
    for ahead_s, expected in ((1.0, ("robot1:approaching",)), (0.0, ())):
        core = _core(replan_ahead_s=ahead_s, min_replan_interval_s=0.0)
        core.on_map(OccupancyMap(frame, np.zeros(frame.shape, np.int8)))
        core.on_pose("robot1", Pose2D(0.5, 0.5, 0.0, 0.0), now_s=0.0)
        core.sense(0.0)
        core.mark_planned(0.0)
        core.set_goal("robot1", np.array([[0.5, 0.5], [3.5, 0.5], [6.5, 0.5]]))
        core.on_pose("robot1", Pose2D(4.0, 0.5, 0.0, 0.0), now_s=0.2)
        assert core.replan_reasons(0.2) == ()  # 2.5 m left
        core.on_pose("robot1", Pose2D(5.7, 0.5, 0.0, 0.0), now_s=0.4)
        assert core.replan_reasons(0.4) == expected  # 0.8 m left, beyond goal_tolerance_m
        core.mark_planned(0.4)
        core.on_pose("robot1", Pose2D(5.8, 0.5, 0.0, 0.0), now_s=0.6)
        assert core.replan_reasons(0.6) == ()  # once per goal
