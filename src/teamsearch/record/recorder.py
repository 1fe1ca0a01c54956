"""Write a simulated run as a rosbag2 folder (MCAP storage, CDR messages) with ``rosbags``.

:class:`BagRecorder` watches a :class:`~teamsearch.sim.simulator.Simulator` from outside: it
is called after ``reset`` and after every ``step`` and reads only what the simulator exposes
(robot states, the last observations, the session's maps, belief and plans, the true target).
Topics, types and rates are listed in :mod:`teamsearch.record.messages`.

A bag survives its writer being killed: the MCAP chunks (zstd) are closed and flushed at
least every ``flush_period_s`` wall seconds, and a provisional ``metadata.yaml`` is written
when the bag opens (``rosbags`` rewrites it complete at the end), so ``teamsearch evaluate``
reads a bag cut off mid-write up to its last flushed chunk.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from numpy.typing import NDArray

from teamsearch.errors import InputError
from teamsearch.fileio import atomic_write_text
from teamsearch.record import messages as rm

if TYPE_CHECKING:
    from teamsearch.sim.config import ScenarioSpec
    from teamsearch.sim.simulator import Simulator

__all__ = ["GRID_PERIOD_S", "STATE_PERIOD_S", "BagRecorder", "bag_params"]

GRID_PERIOD_S = 1.0
"""The big grids (``/map``, ``/searched``, ``/entropy_map``, ``/target_belief``) are written
when they changed, at most once per this many simulated seconds (and once at the end)."""
STATE_PERIOD_S = 0.5
"""``/<r>/fov``, ``/target_estimate`` and ``/truth/target_pose`` at most this often."""
FLUSH_PERIOD_S = 1.0
"""Wall seconds between chunk flushes: what a killed recorder loses at most."""

_LATCHED = ("/map", "/searched", "/entropy_map", "/target_belief", "/target_estimate",
            "/truth/map", "/teamsearch/params", "/teamsearch/run")


def bag_params(spec: ScenarioSpec, planner: str, seed: int) -> tuple[str, dict[str, Any]]:
    """What a bag carries about its run: the team's ROS parameters file (YAML text, the
    format ``teamsearch ros serve --params`` reads) and the run record (scenario, planner,
    seed, mode, step, how the coverage denominator is drawn)."""
    from teamsearch.ros.params import dump_params, params_from_scenario

    params = params_from_scenario(spec, seed=seed)
    hint = spec.agents_start_cell_hint()
    run = {
        "scenario": spec.id,
        "planner": planner,
        "seed": int(seed),
        "mode": spec.mode,
        "dt_s": spec.dt_s,
        "max_time_s": spec.max_time_s,
        "found_radius_m": spec.search.found_radius_m,
        "region": {
            "safety_margin_m": spec.control.safety_margin_m,
            "inflation_radius_m": spec.planner.inflation_radius_m,
            "frame_is_wall": spec.planner.frame_is_wall,
            "seed_cell": None if hint is None else [int(hint[0]), int(hint[1])],
        },
        "rates": {"grid_period_s": GRID_PERIOD_S, "state_period_s": STATE_PERIOD_S},
    }
    return dump_params(params), run


def _qos(latched: bool) -> list[Any]:
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    never = QosTime(0x7FFFFFFF, 0xFFFFFFFF)
    return [Qos(QosHistory.KEEP_LAST, 1 if latched else 10, QosReliability.RELIABLE,
                QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
                never, never, QosLiveliness.AUTOMATIC, never, False)]


class BagRecorder:
    """Records one simulated episode into ``bag_dir`` (created; it must not exist).

    Args:
        bag_dir: the rosbag2 folder to create (``metadata.yaml`` + ``<name>.mcap``).
        spec: the scenario being run.
        planner: the planner name (for the run record).
        seed: the episode seed.
        grid_period_s / state_period_s: rate caps, simulated seconds.
        flush_period_s: wall seconds between chunk flushes.

    Raises:
        InputError: the folder exists or cannot be created (source: the folder).
    """

    def __init__(self, bag_dir: Path, spec: ScenarioSpec, *, planner: str, seed: int,
                 grid_period_s: float = GRID_PERIOD_S, state_period_s: float = STATE_PERIOD_S,
                 flush_period_s: float = FLUSH_PERIOD_S) -> None:
        from rosbags.rosbag2 import Writer
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin

        self.path = Path(bag_dir)
        if self.path.exists():
            raise InputError(str(self.path), "the bag folder exists already; remove it or "
                             "choose another --out")
        self._spec = spec
        self._names = [a.name for a in spec.agents]
        self._grid_period = grid_period_s
        self._state_period = state_period_s
        self._flush_period = flush_period_s
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self._writer.open()
        except OSError as exc:
            raise InputError(str(self.path), f"cannot create the bag ({exc.strerror})") from None
        store = rm.typestore()
        self._serialize = store.serialize_cdr
        topics = dict(rm.TYPES)
        for name in self._names:
            topics.update(rm.robot_topics(name))
        self._conn = {
            topic: self._writer.add_connection(topic, msgtype, typestore=store,
                                               offered_qos_profiles=_qos(topic in _LATCHED))
            for topic, msgtype in topics.items()
        }
        self._types = topics
        self._write_provisional_metadata(topics)
        self._last_grid: dict[str, NDArray[np.int8]] = {}
        self._last_grid_s = -math.inf
        self._last_state_s = -math.inf
        self._last_target: tuple[float, float] | None = None
        self._last_goal: dict[str, tuple[float, float] | None] = {}
        self._plans_seen = 0
        self._found = False
        self._last_flush = time.monotonic()
        self.messages = 0
        self._params_text, self._run = bag_params(spec, planner, seed)
        self._closed = False

    # ------------------------------------------------------------------ writing
    def _write(self, topic: str, msg: Any, t_s: float) -> None:
        data = self._serialize(msg, self._types[topic])
        self._writer.write(self._conn[topic], round(t_s * 1e9), data)
        self.messages += 1

    def _write_provisional_metadata(self, topics: dict[str, str]) -> None:
        """A ``metadata.yaml`` naming the storage file and the topics, with no counts (the
        bag is being written); ``rosbags`` replaces it when the bag is closed."""
        assert self._writer.storage is not None
        info = {
            "version": 9,
            "storage_identifier": "mcap",
            "relative_file_paths": [self._writer.storage.path.name],
            "duration": {"nanoseconds": 0},
            "starting_time": {"nanoseconds_since_epoch": 0},
            "message_count": 0,
            "topics_with_message_count": [
                {"topic_metadata": {"name": t, "type": ty, "serialization_format": "cdr",
                                    "offered_qos_profiles": [], "type_description_hash": ""},
                 "message_count": 0} for t, ty in topics.items()],
            "compression_format": "",
            "compression_mode": "",
            "files": [],
            "custom_data": {"teamsearch.state": "recording"},
            "ros_distro": "rosbags",
        }
        atomic_write_text(self.path / "metadata.yaml",
                          yaml.safe_dump({"rosbag2_bagfile_information": info}))

    def _flush(self, force: bool = False) -> None:
        from rosbags.rosbag2.storage_mcap import McapWriter

        now = time.monotonic()
        if not force and now - self._last_flush < self._flush_period:
            return
        self._last_flush = now
        storage = self._writer.storage
        if isinstance(storage, McapWriter):
            if storage.chunk.bio.tell():
                storage.close_chunk()
            storage.bio.flush()

    def event(self, t_s: float, kind: str, **data: Any) -> None:
        """One ``/events`` message: a JSON object ``{"t_s", "event", ...}``."""
        self._write("/events", rm.make(rm.STRING, data=json.dumps(
            {"t_s": round(t_s, 9), "event": kind, **data}, allow_nan=False)), t_s)

    # ------------------------------------------------------------------ observing
    def observe(self, sim: Simulator) -> None:
        """Record the simulator's state now (call after ``reset`` and after every step)."""
        t = sim.time_s
        if sim.steps == 0:
            self._start(sim)
        types = rm.typestore().types
        self._write("/clock", types["rosgraph_msgs/msg/Clock"](clock=rm.stamp(t)), t)
        transforms = []
        tf_type = types["geometry_msgs/msg/TransformStamped"]
        tr_type, v3, q = (types["geometry_msgs/msg/Transform"],
                          types["geometry_msgs/msg/Vector3"],
                          types["geometry_msgs/msg/Quaternion"])
        for robot in sim.robots:
            s = robot.state
            ps = rm.pose_stamped(s.x_m, s.y_m, s.theta_rad, t)
            self._write(f"/{robot.name}/pose", ps, t)
            o = ps.pose.orientation
            transforms.append(tf_type(
                header=ps.header, child_frame_id=f"{robot.name}/base_link",
                transform=tr_type(translation=v3(x=s.x_m, y=s.y_m, z=0.0),
                                  rotation=q(x=o.x, y=o.y, z=o.z, w=o.w))))
        self._write("/tf", types["tf2_msgs/msg/TFMessage"](transforms=transforms), t)
        self._detections(sim, t)
        done = sim.done
        if done or t - self._last_state_s >= self._state_period - 1e-9:
            self._last_state_s = t
            self._state(sim, t)
        if done or t - self._last_grid_s >= self._grid_period - 1e-9:
            self._last_grid_s = t
            self._grids(sim, t)
        if len(sim.session.plan_ms) > self._plans_seen:
            self._plans_seen = len(sim.session.plan_ms)
            self._plan(sim, t)
        if sim.found and not self._found:
            self._found = True
            self.event(t, "found", target_xy=list(sim.target_xy))
        self._flush()

    def _start(self, sim: Simulator) -> None:
        s = rm.STRING
        self._write("/teamsearch/params", rm.make(s, data=self._params_text), 0.0)
        self._write("/teamsearch/run", rm.make(s, data=json.dumps(self._run)), 0.0)
        true_map = self._spec.true_map
        self._write("/truth/map", rm.grid_msg(true_map.frame, true_map.occupancy, 0.0), 0.0)

    def _detections(self, sim: Simulator, t: float) -> None:
        for robot, obs in zip(sim.robots, sim.last_observations):
            if obs.detection_xy is None:
                continue
            s = robot.state
            dx, dy = obs.detection_xy[0] - s.x_m, obs.detection_xy[1] - s.y_m
            c, si = math.cos(s.theta_rad), math.sin(s.theta_rad)
            point = rm.make("geometry_msgs/msg/Point", x=c * dx + si * dy, y=-si * dx + c * dy)
            self._write("/detections", rm.make(
                "geometry_msgs/msg/PointStamped",
                header=rm.header(f"{robot.name}/base_link", t), point=point), t)

    def _state(self, sim: Simulator, t: float) -> None:
        for robot in sim.robots:
            self._write(f"/{robot.name}/fov", rm.square_polygon(
                robot.state.x_m, robot.state.y_m, robot.spec.fov_half_width_m, t), t)
        est = sim.session.estimate()
        cov = np.zeros(36)
        cov[[0, 1, 6, 7]] = np.asarray(est.covariance).ravel()
        types = rm.typestore().types
        self._write("/target_estimate", types["geometry_msgs/msg/PoseWithCovarianceStamped"](
            header=rm.header(rm.GLOBAL_FRAME, t),
            pose=types["geometry_msgs/msg/PoseWithCovariance"](
                pose=rm.pose(est.mean_xy[0], est.mean_xy[1], 0.0), covariance=cov)), t)
        target = sim.target_xy
        if target != self._last_target:
            self._last_target = target
            self._write("/truth/target_pose", rm.pose_stamped(target[0], target[1], 0.0, t), t)

    def _grids(self, sim: Simulator, t: float) -> None:
        grid = sim.grid_map
        layers: dict[str, Callable[[], NDArray[Any]]] = {
            "/map": lambda: grid.to_occupancy_map().occupancy,
            "/searched": lambda: rm.percent_grid(sim.session.searched.probability, 1.0),
            "/entropy_map": lambda: rm.percent_grid(grid.entropy_bits(), 1.0),
            "/target_belief": lambda: rm.percent_grid(sim.belief.probabilities),
        }
        for topic, values in layers.items():
            occ = np.asarray(values(), dtype=np.int8)
            last = self._last_grid.get(topic)
            if last is not None and np.array_equal(last, occ):
                continue
            self._last_grid[topic] = occ
            self._write(topic, rm.grid_msg(grid.frame, occ, t), t)

    def _plan(self, sim: Simulator, t: float) -> None:
        plan = sim.last_plan
        if plan is None:
            return
        history = sim.history
        reasons = list(history.plans[-1].reasons) if history and history.plans else []
        cands: list[tuple[str, float, float, float, bool]] = []
        robots: dict[str, Any] = {}
        for rp in plan.plans:
            wp = np.asarray(rp.waypoints_xy, dtype=np.float64).reshape(-1, 2)
            if rp.ok and len(wp):
                self._write(f"/{rp.robot}/plan", rm.path_msg(wp, t), t)
                goal = (float(wp[-1, 0]), float(wp[-1, 1]))
                if self._last_goal.get(rp.robot) != goal:
                    self._last_goal[rp.robot] = goal
                    d = wp[-1] - wp[-2] if len(wp) > 1 else np.zeros(2)
                    yaw = math.atan2(d[1], d[0]) if np.any(d) else 0.0
                    self._write(f"/{rp.robot}/goal_pose",
                                rm.pose_stamped(goal[0], goal[1], yaw, t), t)
            robots[rp.robot] = {"status": rp.status, "goal_xy": None if rp.goal_xy is None
                                else [float(rp.goal_xy[0]), float(rp.goal_xy[1])],
                                "utility": float(rp.utility), "reason": rp.reason}
            for k, c in enumerate(rp.candidates):
                if len(c.waypoints_xy):
                    x, y = c.waypoints_xy[-1]
                    cands.append((rp.robot, float(x), float(y), float(c.utility),
                                  k == rp.chosen))
        self._write("/candidates", rm.candidate_markers(cands, self._names, t), t)
        ms = sim.session.plan_ms[-1]
        self.event(t, "plan", reasons=reasons, plan_ms=round(float(ms), 3), robots=robots)

    # ------------------------------------------------------------------ closing
    def close(self, end_reason: str | None = None, t_s: float = 0.0) -> None:
        """Write the ``end`` event, the index and the final ``metadata.yaml``."""
        if self._closed:
            return
        self._closed = True
        if end_reason is not None:
            self.event(t_s, "end", reason=end_reason)
        self._writer.close()

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
