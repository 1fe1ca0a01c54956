"""The ROS-style parameters file of the teamsearch nodes, validated once at the edge.

The file has the layout ``ros2 run ... --ros-args --params-file`` expects::

    /**:                       # shared by every teamsearch node
      ros__parameters:
        global_frame: map
        robots:
          robot1: {rank: 1, max_speed_mps: 1.0, fov_half_width_m: 1.0, range_m: 1.5}
    teamsearch_server:         # only for the node of that name (overrides /**)
      ros__parameters:
        replan_period_s: 4.0

Robots are a mapping keyed by name (ROS parameters cannot hold lists of mappings), so the file
also loads as plain ROS parameters (``robots.robot1.rank``). Every key is checked
(``extra="forbid"``); a bad file raises :class:`~teamsearch.errors.InputError` naming the file
and the key path, and the CLI prints that one line and exits 2.

This module does not import rclpy.

>>> p = RosParams.model_validate({"robots": {"r1": {"rank": 1, "max_speed_mps": 0.5,
...     "fov_half_width_m": 1.0}}})
>>> r = p.robot("r1")
>>> r.resolved_pose_topic, r.resolved_plan_topic, r.resolved_base_frame
('/r1/pose', '/r1/plan', 'r1/base_link')
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from teamsearch.errors import InputError
from teamsearch.fileio import atomic_write_text, parse_yaml, read_text
from teamsearch.validation import input_error_from_validation

if TYPE_CHECKING:
    from teamsearch.sim.config import ScenarioSpec

SERVER_NODE = "teamsearch_server"
"""Default node name of the search server (its section in the parameters file)."""
AGENT_NODE = "teamsearch_agent"
"""Section name shared by every decentralised agent (``teamsearch_agent_<robot>`` also works)."""
SIM_NODE = "teamsearch_sim"
"""Node name of the simulated-robots node."""
WILDCARD = "/**"
"""The ROS wildcard section, shared by every node."""

_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _check_ros_name(name: str, what: str) -> str:
    # ROS 2 names: alphanumerics and underscores, not starting with a digit.
    if not name or name[0].isdigit() or not set(name) <= _NAME_CHARS:
        raise ValueError(
            f"{what} {name!r} is not a valid ROS name (letters, digits, '_'; not starting with "
            "a digit)"
        )
    return name


class RobotParams(_Strict):
    """One robot of the team, as the ROS nodes see it.

    Attributes:
        name: the robot's ROS namespace (topics ``/<name>/pose``, ``/<name>/plan`` ...).
        rank: position in the leader–follower hierarchy, 1 = leader; unique in the team.
        max_speed_mps: top speed used to reparameterise its paths (m/s).
        fov_half_width_m: half the side of its square field of view (m).
        range_m: sensing range (m); ``None`` = the FOV half-diagonal (no extra limit).
        radius_m: footprint radius, for obstacle inflation (m).
        detection_probability: P(detect | target in view).
        false_alarm_probability: P(detect | target not in view).
        detection_sigma_m: standard deviation of the position its detector reports (m): a
            detection is weighed with a Gaussian of this width around the reported point.
        pose_type: ``PoseStamped`` (on ``/<name>/pose``), ``Odometry`` (on ``/<name>/odom``) or
            ``PoseWithCovarianceStamped`` (on ``/<name>/amcl_pose``, what Nav2's AMCL publishes).
        pose_topic: override of the pose topic.
        plan_topic: override of the plan topic (default ``/<name>/plan``).
        base_frame: the robot's body frame; detections may be given in it.
        detector_rate_hz: for a detector that sends positives only (``/<name>/detection``):
            the rate it looks at, Hz. A look with no message within two periods counts as
            "looked, saw nothing" (negative information). None (default): silence is no
            evidence, only detections and explicit looks (``/<name>/detections``, an empty
            PoseArray = looked, saw nothing) change the target belief.
    """

    name: str = ""
    rank: int = Field(ge=1)
    max_speed_mps: float = Field(gt=0, allow_inf_nan=False)
    fov_half_width_m: float = Field(gt=0, allow_inf_nan=False)
    range_m: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    radius_m: float = Field(default=0.2, ge=0, allow_inf_nan=False)
    detection_probability: float = Field(default=1.0, gt=0, le=1)
    false_alarm_probability: float = Field(default=0.0, ge=0, lt=1)
    detection_sigma_m: float = Field(default=0.5, gt=0, allow_inf_nan=False)
    pose_type: Literal["PoseStamped", "Odometry", "PoseWithCovarianceStamped"] = "PoseStamped"
    pose_topic: str | None = None
    plan_topic: str | None = None
    base_frame: str | None = None
    detector_rate_hz: float | None = Field(default=None, gt=0, allow_inf_nan=False)

    @property
    def effective_range_m(self) -> float:
        """Range limit in metres: ``range_m`` or the FOV half-diagonal ``√2·half_width``."""
        return self.range_m if self.range_m is not None else math.sqrt(2) * self.fov_half_width_m

    def _topic(self, leaf: str) -> str:
        return f"/{self.name}/{leaf}"

    @property
    def resolved_pose_topic(self) -> str:
        """``pose_topic`` or the default for ``pose_type``."""
        if self.pose_topic:
            return self.pose_topic
        leaf = {"PoseStamped": "pose", "Odometry": "odom", "PoseWithCovarianceStamped": "amcl_pose"}
        return self._topic(leaf[self.pose_type])

    @property
    def resolved_plan_topic(self) -> str:
        """``plan_topic`` or ``/<name>/plan`` (nav_msgs/Path)."""
        return self.plan_topic or self._topic("plan")

    @property
    def goal_topic(self) -> str:
        """``/<name>/goal_pose`` (geometry_msgs/PoseStamped, what Nav2's bt_navigator takes)."""
        return self._topic("goal_pose")

    @property
    def detection_topic(self) -> str:
        """``/<name>/detection`` (geometry_msgs/PointStamped): positives only."""
        return self._topic("detection")

    @property
    def looks_topic(self) -> str:
        """``/<name>/detections`` (geometry_msgs/PoseArray): every look of the detector, an
        empty array = looked, saw nothing."""
        return self._topic("detections")

    @property
    def scored_looks_topic(self) -> str:
        """``/<name>/scored_detections`` (sensor_msgs/PointCloud2: x, y, score per person
        reported; :mod:`teamsearch.ros.scored`), read when ``identity`` is set."""
        return self._topic("scored_detections")

    @property
    def resolved_base_frame(self) -> str:
        """``base_frame`` or ``<name>/base_link``."""
        return self.base_frame or f"{self.name}/base_link"


class PlannerParams(_Strict):
    """Which planner to run and its :class:`~teamsearch.planning.types.PlannerConfig` fields.

    ``config`` is validated by ``PlannerConfig`` when the node builds its planner.
    """

    name: str = "hierarchical"
    config: dict[str, Any] = Field(default_factory=dict)


class BeliefParams(_Strict):
    """Target motion model assumed by the belief filter (paper Eq. 1).

    ``static``: ``p(x_k|x_{k-1}) = N(x_{k-1}; x_k, σ²)`` with ``sigma_m``;
    ``constant-velocity`` adds ``V·Δt`` with ``vx_mps, vy_mps``; ``random-walk`` spreads with
    ``speed_sigma_mps·√Δt``.
    """

    motion: Literal["static", "constant-velocity", "random-walk"] = "static"
    sigma_m: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    vx_mps: float = Field(default=0.0, allow_inf_nan=False)
    vy_mps: float = Field(default=0.0, allow_inf_nan=False)
    speed_sigma_mps: float = Field(default=0.1, ge=0, allow_inf_nan=False)
    decay_half_life_s: float | None = Field(default=None, gt=0)


class ScoreParams(_Strict):
    """Identity scores of one kind of person: a Gaussian truncated to [0, 1]."""

    mean: float = Field(ge=0, le=1)
    sigma: float = Field(gt=0, le=1)


class IdentityParams(_Strict):
    """A specific person among look-alikes (issue 16): the detector reports every person in
    view with a score on ``/<robot>/scored_detections``; the server keeps tracks of them and
    ``found`` is the track confirmed at ``confirm_probability``
    (:mod:`teamsearch.session.tracking`); ``people``: how many there are, the one sought
    included (None: unknown, a new track's prior is 0.5)."""

    target: ScoreParams = Field(default_factory=lambda: ScoreParams(mean=0.8, sigma=0.15))
    look_alike: ScoreParams = Field(default_factory=lambda: ScoreParams(mean=0.5, sigma=0.15))
    people: int | None = Field(default=None, ge=1)
    confirm_probability: float = Field(default=0.998, gt=0.5, le=1)


class QosParams(_Strict):
    """Queue depths of the topics and the reliability of poses and detections.

    The map, plans and goals are always reliable + transient-local (latched): a subscriber that
    joins late gets the latest one. ``sensor_reliability`` applies to the pose and detection
    subscriptions; ``best_effort`` (default) matches both reliable and best-effort publishers.
    """

    map_depth: int = Field(default=1, ge=1)
    pose_depth: int = Field(default=10, ge=1)
    plan_depth: int = Field(default=5, ge=1)
    detection_depth: int = Field(default=10, ge=1)
    sensor_reliability: Literal["reliable", "best_effort"] = "best_effort"


class RosParams(_Strict):
    """Everything the teamsearch ROS nodes read from the parameters file.

    Attributes:
        robots: the team, keyed by robot name (the name key fills ``RobotParams.name``).
        global_frame: frame of the map, poses, plans and goals (``map``).
        use_sim_time: follow ``/clock`` (the ``ros sim`` node publishes it).
        map_topic: the occupancy grid in (nav_msgs/OccupancyGrid, transient-local).
        detections_topic: shared detection topic; ``header.frame_id`` names the frame, so a
            detection in ``<robot>/base_link`` is attributed to that robot.
        replan_period_s: replan at least this often (s).
        min_replan_interval_s: replan at most this often (s), whatever the events (they wait).
        found_radius_m / found_probability: the ``found`` event fires once the belief holds
            ``found_probability`` within ``found_radius_m`` (m) of its mean.
        searched_topic: the searched layer out (nav_msgs/OccupancyGrid, 0–100 = the
            probability a target there would have been seen, in percent).
        estimate_topic: the target estimate out (geometry_msgs/PoseWithCovarianceStamped:
            the belief's mean and covariance).
        progress_period_s: a ``progress`` event (replan rate, found probability) this often (s).
        sense_period_s: fold the robots' fields of view into the maps this often (s).
        goal_tolerance_m: a robot within this distance of its goal has reached it (m).
        replan_ahead_s: the team is replanned (``<robot>:approaching``, once per goal) when a
            robot's path has this long left at its top speed, so that its next plan arrives
            while it still drives (s; 0 = only on arrival). As ``control.replan_ahead_s`` in
            the simulator.
        pose_timeout_s: a robot with no pose for this long is lost (s).
        stuck_timeout_s / stuck_distance_m: a robot with a goal that moved less than
            ``stuck_distance_m`` (m) in ``stuck_timeout_s`` (s) is stuck: replan.
        heartbeat_period_s: agents' heartbeat period (s).
        heartbeat_timeout_s: an agent silent for this long is treated as gone (s).
        plan_stale_s: a higher rank's plan older than this is ignored (s).
        plan_wait_timeout_s: an agent waits at most this long for higher ranks' plans (s).
        max_map_cells: reject maps larger than this (cells).
        max_map_resolution_m / min_map_resolution_m: accepted map resolutions (m/cell).
        unknown_is_seen: if true, FOV cells the received map does not know become seen free in
            the sensed ``entropy_map`` layer (a map built by another sensor); if false they
            only count as searched. Either way every looked-at cell is searched.
        planner, belief, qos, identity: see :class:`PlannerParams`, :class:`BeliefParams`,
            :class:`QosParams`, :class:`IdentityParams` (None: a detection is the target).
        seed: seed of the planner's random generator.
        publish_viz: publish ``entropy_map``, ``target_belief`` and ``candidates`` for RViz.
        agent_goal_pose: decentralised agents also publish ``/<name>/goal_pose`` (for an
            on-board Nav2); its bytes count in what the agent sends.
        agent_estimate: decentralised agents also publish their own target estimate on
            ``/<name>/<estimate_topic>`` every sensing cycle (as the server does on
            ``estimate_topic``); its bytes count in what the agent sends.
        warn_period_s: the same drop reason on the same topic is logged at most this often.
    """

    robots: dict[str, RobotParams]
    global_frame: str = "map"
    use_sim_time: bool = False
    map_topic: str = "map"
    detections_topic: str = "detections"
    heartbeat_topic: str = "/teamsearch/heartbeat"
    entropy_topic: str = "entropy_map"
    belief_topic: str = "target_belief"
    candidates_topic: str = "candidates"
    replan_period_s: float = Field(default=5.0, gt=0, allow_inf_nan=False)
    min_replan_interval_s: float = Field(default=0.5, ge=0, allow_inf_nan=False)
    found_radius_m: float = Field(default=1.0, gt=0, allow_inf_nan=False)
    found_probability: float = Field(default=0.9, gt=0, le=1)
    searched_topic: str = "searched"
    estimate_topic: str = "target_estimate"
    progress_period_s: float = Field(default=10.0, gt=0, allow_inf_nan=False)
    sense_period_s: float = Field(default=0.5, gt=0, allow_inf_nan=False)
    goal_tolerance_m: float = Field(default=0.5, gt=0, allow_inf_nan=False)
    replan_ahead_s: float = Field(default=1.0, ge=0, le=60, allow_inf_nan=False)
    pose_timeout_s: float = Field(default=3.0, gt=0, allow_inf_nan=False)
    stuck_timeout_s: float = Field(default=3.0, gt=0, allow_inf_nan=False)
    stuck_distance_m: float = Field(default=0.1, gt=0, allow_inf_nan=False)
    heartbeat_period_s: float = Field(default=0.5, gt=0, allow_inf_nan=False)
    heartbeat_timeout_s: float = Field(default=2.0, gt=0, allow_inf_nan=False)
    plan_stale_s: float = Field(default=10.0, gt=0, allow_inf_nan=False)
    plan_wait_timeout_s: float = Field(default=1.0, ge=0, allow_inf_nan=False)
    max_map_cells: int = Field(default=4_000_000, ge=1)
    min_map_resolution_m: float = Field(default=0.005, gt=0)
    max_map_resolution_m: float = Field(default=5.0, gt=0)
    unknown_is_seen: bool = False
    planner: PlannerParams = Field(default_factory=PlannerParams)
    belief: BeliefParams = Field(default_factory=BeliefParams)
    qos: QosParams = Field(default_factory=QosParams)
    identity: IdentityParams | None = None
    seed: int = Field(default=0, ge=0)
    publish_viz: bool = True
    agent_goal_pose: bool = False
    agent_estimate: bool = False
    warn_period_s: float = Field(default=5.0, ge=0, allow_inf_nan=False)

    @field_validator("robots", mode="before")
    @classmethod
    def _fill_names(cls, value: Any) -> Any:
        if not isinstance(value, Mapping):
            raise ValueError("must be a mapping robot name -> {rank, max_speed_mps, ...}")
        out: dict[str, Any] = {}
        for name, robot in value.items():
            _check_ros_name(str(name), "robot name")
            if isinstance(robot, Mapping):
                if "name" in robot and robot["name"] != name:
                    raise ValueError(f"robot {name!r} has name {robot['name']!r}")
                robot = {**robot, "name": str(name)}
            out[str(name)] = robot
        return out

    @model_validator(mode="after")
    def _check_team(self) -> RosParams:
        if not self.robots:
            raise ValueError("robots: at least one robot is needed")
        ranks = [r.rank for r in self.robots.values()]
        if len(set(ranks)) != len(ranks):
            raise ValueError(f"robots: ranks must be unique, got {sorted(ranks)}")
        if self.min_map_resolution_m > self.max_map_resolution_m:
            raise ValueError("min_map_resolution_m must be <= max_map_resolution_m")
        return self

    def robot(self, name: str) -> RobotParams:
        """The robot called ``name``; raises ``KeyError`` if it is not in the team."""
        return self.robots[name]

    def ranked(self) -> tuple[RobotParams, ...]:
        """The robots by rank, leader first."""
        return tuple(sorted(self.robots.values(), key=lambda r: r.rank))

    def robot_of_frame(self, frame_id: str) -> RobotParams | None:
        """The robot whose ``base_frame`` is ``frame_id`` (leading ``/`` ignored), if any."""
        fid = frame_id.lstrip("/")
        for robot in self.robots.values():
            if robot.resolved_base_frame.lstrip("/") == fid:
                return robot
        return None


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Recursive dict merge; ``over`` wins, nested mappings merge."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def params_from_document(
    document: Any, *, node_names: tuple[str, ...], source: str = "<params>"
) -> RosParams:
    """Validate a loaded parameters document for the node sections in ``node_names``.

    The ``/**`` section comes first, then each name in ``node_names`` that is present, later
    ones overriding earlier ones. Raises :class:`InputError` naming ``source`` and the key.
    """
    if not isinstance(document, Mapping):
        raise InputError(source, "expected a mapping of node names to {ros__parameters: ...}")
    merged: dict[str, Any] = {}
    found = False
    for section in (WILDCARD, *node_names):
        node_doc = document.get(section)
        if node_doc is None:
            continue
        if not isinstance(node_doc, Mapping) or set(node_doc) != {"ros__parameters"}:
            raise InputError(source, "expected exactly one key 'ros__parameters'", key=section)
        params = node_doc["ros__parameters"]
        if not isinstance(params, Mapping):
            raise InputError(source, "must be a mapping", key=f"{section}.ros__parameters")
        merged = _merge(merged, params)
        found = True
    if not found:
        wanted = ", ".join(repr(s) for s in (WILDCARD, *node_names))
        raise InputError(source, f"no section for this node; expected one of {wanted}")
    try:
        return RosParams.model_validate(merged)
    except ValidationError as err:
        raise input_error_from_validation(source, err) from None


def load_params(path: str | os.PathLike[str], *, node_names: tuple[str, ...]) -> RosParams:
    """Read and validate a parameters YAML file for the given node sections.

    Args:
        path: the file.
        node_names: the node sections to read after ``/**`` (e.g. ``("teamsearch_server",)``).

    Raises:
        InputError: unreadable file, bad YAML, unknown key, wrong type or value.
    """
    p = Path(path)
    document = parse_yaml(read_text(p), str(p))
    return params_from_document(document, node_names=node_names, source=str(p))


def dump_params(params: RosParams, *, node_name: str = WILDCARD) -> str:
    """The parameters as a ROS parameters YAML text (one section ``node_name``)."""
    data = params.model_dump(mode="json", exclude_none=True)
    for robot in data["robots"].values():
        robot.pop("name", None)
    return yaml.safe_dump({node_name: {"ros__parameters": data}}, sort_keys=False)


def write_params(
    params: RosParams, path: str | os.PathLike[str], *, node_name: str = WILDCARD
) -> None:
    """Write :func:`dump_params` to ``path`` atomically (temp file in the folder + rename)."""
    atomic_write_text(path, dump_params(params, node_name=node_name))


def example_params_path(name: str = "paper-13m-3r-v1") -> Path:
    """Path of an example parameters file shipped in ``teamsearch/data/ros/``."""
    return Path(__file__).resolve().parent.parent / "data" / "ros" / f"{name}.yaml"


def params_from_scenario(spec: ScenarioSpec, **overrides: Any) -> RosParams:
    """Parameters for the ROS nodes matching a scenario's team and timing.

    Robots get the scenario agents' names, ranks, speeds, FOVs, ranges, radii and detector
    probabilities; the planner config and replan period are the scenario's; ``use_sim_time``
    is on (``ros sim`` publishes ``/clock``). ``overrides`` replace top-level fields.
    """
    robots = {
        a.name: RobotParams(
            name=a.name,
            rank=a.rank,
            max_speed_mps=a.max_speed_mps,
            fov_half_width_m=a.fov_half_width_m,
            range_m=a.range_m,
            radius_m=a.radius_m,
            detection_probability=max(a.detection_probability, 1e-6),
            false_alarm_probability=min(a.false_alarm_probability, 1 - 1e-6),
        )
        for a in spec.agents
    }
    cfg = {k: v for k, v in vars(spec.planner).items() if not k.startswith("_")}
    m = spec.belief_motion
    data: dict[str, Any] = {
        "robots": robots,
        "use_sim_time": True,
        "replan_period_s": spec.replan_period_s,
        "replan_ahead_s": spec.control.replan_ahead_s,
        "sense_period_s": max(spec.dt_s, 0.2),
        "planner": {"name": "hierarchical", "config": cfg},
        "belief": {
            "motion": m.model,
            "sigma_m": m.sigma_m,
            "vx_mps": m.vx_mps,
            "vy_mps": m.vy_mps,
            "speed_sigma_mps": m.speed_sigma_mps,
            "decay_half_life_s": spec.decay_half_life_s if spec.mode == "continuous" else None,
        },
    }
    data.update(overrides)
    return RosParams.model_validate(data)
