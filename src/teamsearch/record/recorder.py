"""Write a simulated run as a rosbag2 folder (MCAP storage, CDR messages) with ``rosbags``.

Two halves:

* :class:`SimObserver` is called with the :class:`~teamsearch.sim.simulator.Simulator` after
  ``reset`` and after every ``step``. It reads only what the simulator exposes (robot states,
  the last observations, the session's maps, belief and plans, the true target), applies the
  rate caps (:data:`GRID_PERIOD_S`, :data:`STATE_PERIOD_S`; grids only when they changed) and
  hands plain numbers and arrays to a sink;
* :class:`BagSink` turns them into ROS 2 messages and writes them
  (:class:`~teamsearch.record.bagfile.BagWriter`). :class:`ProcessSink` runs a sink in a
  child process, fed through a pipe: building and serialising messages (pure Python) then
  costs the simulation almost nothing on a machine with a second core, and when the run is
  killed the child still closes the bag complete (if it is killed too, the bag is readable up
  to its last flush, at most a wall second old).

Topics, types and rates: :mod:`teamsearch.record.messages`.
"""

from __future__ import annotations

import contextlib
import json
import math
import multiprocessing as mp
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from teamsearch.geometry.frame import Frame
from teamsearch.record import messages as rm
from teamsearch.record.bagfile import FLUSH_PERIOD_S, BagWriter, check_new_bag

if TYPE_CHECKING:
    from teamsearch.sim.config import ScenarioSpec
    from teamsearch.sim.simulator import Simulator

__all__ = ["GRID_PERIOD_S", "STATE_PERIOD_S", "BagSink", "Outputs", "ProcessSink",
           "SimObserver", "bag_params", "open_recorder"]

GRID_PERIOD_S = 1.0
"""The big grids (``/map``, ``/searched``, ``/entropy_map``, ``/target_belief``) are written
when they changed, at most once per this many simulated seconds (and once at the end)."""
STATE_PERIOD_S = 0.5
"""``/<r>/fov``, ``/target_estimate`` and ``/truth/target_pose`` at most this often."""

LATCHED = ("/map", "/searched", "/entropy_map", "/target_belief", "/target_estimate",
           "/truth/map", "/teamsearch/params", "/teamsearch/run")

Candidate = tuple[str, float, float, float, bool]
"""``(robot, x_m, y_m, utility, chosen)`` of one candidate goal."""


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


# ====================================================================== the writing half
@dataclass(frozen=True)
class Outputs:
    """Where a run's messages go: a bag folder to create, a live Foxglove server, or both.

    Attributes:
        bag_dir: the rosbag2 folder (it must not exist), or None.
        live_port: serve the topics over the Foxglove WebSocket protocol on this port (0:
            any free port), or None.
        live_host: the address the live server binds (loopback by default).
        flush_period_s: wall seconds between the bag's chunk flushes.
    """

    bag_dir: Path | None = None
    live_port: int | None = None
    live_host: str = "127.0.0.1"
    flush_period_s: float = FLUSH_PERIOD_S


class BagSink:
    """Builds the messages of one simulated run, serialises each once and hands it to the
    outputs (a :class:`~teamsearch.record.bagfile.BagWriter`, a
    :class:`~teamsearch.record.live.LiveServer`).

    Args:
        outputs: where the messages go.
        robots: ``(name, fov_half_width_m)`` in rank order.

    Raises:
        InputError: the bag folder exists or cannot be created.
    """

    def __init__(self, outputs: Outputs, robots: list[tuple[str, float]]) -> None:
        self._names = [name for name, _ in robots]
        self._fov = [w for _, w in robots]
        self._colours = rm.robot_rgb(self._names)
        topics = dict(rm.TYPES)
        for name in self._names:
            topics.update(rm.robot_topics(name))
        self._types = topics
        self._serialize = rm.typestore().serialize_cdr
        self._bag = (None if outputs.bag_dir is None else
                     BagWriter(Path(outputs.bag_dir), topics, latched=LATCHED,
                               flush_period_s=outputs.flush_period_s))
        self._outs: list[Any] = [] if self._bag is None else [self._bag]
        self.live_port: int | None = None
        if outputs.live_port is not None:
            from teamsearch.record.live import LiveServer

            live = LiveServer(topics, host=outputs.live_host, port=outputs.live_port)
            self.live_port = live.port
            self._outs.append(live)
        self.messages = 0
        self._last_goal: dict[str, tuple[float, float]] = {}
        self._templates: tuple[Any, list[Any], Any] | None = None

    def _write(self, topic: str, msg: Any, t_s: float) -> None:
        data = self._serialize(msg, self._types[topic])
        for out in self._outs:
            out.write_cdr(topic, data, t_s)
        self.messages += 1

    def start(self, params_text: str, run: dict[str, Any], truth: NDArray[np.int8],
              frame: Frame) -> None:
        """The run's parameters, its record and the true map, at t = 0."""
        self._write("/teamsearch/params", rm.make(rm.STRING, data=params_text), 0.0)
        self._write("/teamsearch/run", rm.make(rm.STRING, data=json.dumps(run)), 0.0)
        self._write("/truth/map", rm.grid_msg(frame, truth, 0.0), 0.0)

    def _step_templates(self) -> tuple[Any, list[Any], Any]:
        """The per-step messages, built once and updated in place (each is serialised at
        once, so reusing them is safe; it halves the cost of a step)."""
        types = rm.typestore().types
        clock = types["rosgraph_msgs/msg/Clock"](clock=rm.stamp(0.0))
        poses = [rm.pose_stamped(0.0, 0.0, 0.0, 0.0) for _ in self._names]
        transforms = [types["geometry_msgs/msg/TransformStamped"](
            header=ps.header, child_frame_id=f"{name}/base_link",
            transform=types["geometry_msgs/msg/Transform"](
                translation=rm.make("geometry_msgs/msg/Vector3"),
                rotation=ps.pose.orientation))
            for name, ps in zip(self._names, poses)]
        return clock, poses, types["tf2_msgs/msg/TFMessage"](transforms=transforms)

    def step(self, t: float, poses: NDArray[np.float64],
             detections: list[tuple[int, float, float]]) -> None:
        """``/clock``, every robot's pose, ``/tf`` and the detections (``(robot index, x,
        y)`` in the robot's body frame)."""
        if self._templates is None:
            self._templates = self._step_templates()
        clock, pose_msgs, tf = self._templates
        stamp = rm.stamp(t)
        clock.clock = stamp
        self._write("/clock", clock, t)
        for name, ps, tr, (x, y, yaw) in zip(self._names, pose_msgs, tf.transforms,
                                              poses.tolist()):
            ps.header.stamp = stamp
            p, q = ps.pose.position, ps.pose.orientation
            p.x, p.y = x, y
            q.z, q.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
            self._write(f"/{name}/pose", ps, t)
            v = tr.transform.translation
            v.x, v.y = x, y  # the header and the rotation are the pose's own objects
        self._write("/tf", tf, t)
        for k, bx, by in detections:
            self._write("/detections", rm.make(
                "geometry_msgs/msg/PointStamped",
                header=rm.header(f"{self._names[k]}/base_link", t),
                point=rm.make("geometry_msgs/msg/Point", x=bx, y=by)), t)

    def state(self, t: float, poses: NDArray[np.float64], mean_xy: tuple[float, float],
              covariance: NDArray[np.float64], target_xy: tuple[float, float] | None) -> None:
        """The fields of view, the target estimate and (when it moved) the true target."""
        for name, w, (x, y, _) in zip(self._names, self._fov, poses.tolist()):
            self._write(f"/{name}/fov", rm.square_polygon(x, y, w, t), t)
        cov = np.zeros(36)
        cov[[0, 1, 6, 7]] = np.asarray(covariance).ravel()
        types = rm.typestore().types
        self._write("/target_estimate", types["geometry_msgs/msg/PoseWithCovarianceStamped"](
            header=rm.header(rm.GLOBAL_FRAME, t),
            pose=types["geometry_msgs/msg/PoseWithCovariance"](
                pose=rm.pose(mean_xy[0], mean_xy[1], 0.0), covariance=cov)), t)
        if target_xy is not None:
            self._write("/truth/target_pose",
                        rm.pose_stamped(target_xy[0], target_xy[1], 0.0, t), t)

    def grids(self, t: float, frame: Frame, grids: dict[str, NDArray[np.int8]]) -> None:
        """The grids that changed, ``{topic: int8 cells}``."""
        for topic, occ in grids.items():
            self._write(topic, rm.grid_msg(frame, occ, t), t)

    def plan(self, t: float, paths: dict[str, NDArray[np.float64]],
             candidates: list[Candidate], event: dict[str, Any]) -> None:
        """A team plan: each robot's new path (and goal, when it moved), the candidates and
        the ``plan`` event."""
        for name, wp in paths.items():
            self._write(f"/{name}/plan", rm.path_msg(wp, t), t)
            goal = (float(wp[-1, 0]), float(wp[-1, 1]))
            if self._last_goal.get(name) != goal:
                self._last_goal[name] = goal
                d = wp[-1] - wp[-2] if len(wp) > 1 else np.zeros(2)
                yaw = math.atan2(d[1], d[0]) if np.any(d) else 0.0
                self._write(f"/{name}/goal_pose", rm.pose_stamped(goal[0], goal[1], yaw, t), t)
        self._write("/candidates", rm.candidate_markers(candidates, self._colours, t), t)
        self.event(t, "plan", **event)

    def event(self, t_s: float, kind: str, **data: Any) -> None:
        """One ``/events`` message: a JSON object ``{"t_s", "event", ...}``."""
        self._write("/events", rm.make(rm.STRING, data=json.dumps(
            {"t_s": round(t_s, 9), "event": kind, **data}, allow_nan=False)), t_s)

    def close(self) -> None:
        """Close the outputs: the bag's index, footer and final ``metadata.yaml`` (once)."""
        for out in self._outs:
            out.close()
        self._outs = []


def _sink_main(conn: Connection, outputs: Outputs, robots: list[tuple[str, float]]) -> None:
    """The child of :class:`ProcessSink`: run the calls it receives until ``close`` or the
    parent's end (the pipe closes), then close the bag."""
    try:
        sink = BagSink(outputs, robots)
    except Exception as exc:  # reported to the parent, which raises it
        conn.send(("error", exc))
        return
    conn.send(("ready", sink.live_port))
    try:
        while True:
            try:
                name, args, kwargs = conn.recv()
            except (EOFError, OSError):
                break
            if name == "close":
                break
            getattr(sink, name)(*args, **kwargs)
    finally:
        sink.close()
        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(("closed", sink.messages))


class ProcessSink:
    """A :class:`BagSink` in a child process: the same calls, sent through a pipe.

    Raises:
        InputError: what the child's :class:`BagSink` raised (the folder exists ...).
    """

    def __init__(self, outputs: Outputs, robots: list[tuple[str, float]]) -> None:
        if outputs.bag_dir is not None:
            check_new_bag(Path(outputs.bag_dir))
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_sink_main, args=(child, outputs, robots),
                                 name="teamsearch-bag-writer", daemon=True)
        self._proc.start()
        child.close()
        kind, payload = self._conn.recv()
        if kind == "error":
            self._proc.join()
            raise payload
        self.live_port: int | None = payload
        self.messages = 0
        self._closed = False

    def __getattr__(self, name: str) -> Callable[..., None]:
        def call(*args: Any, **kwargs: Any) -> None:
            self._conn.send((name, args, kwargs))
        return call

    def close(self) -> None:
        """Let the child write the rest, close the bag and exit (once)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._conn.send(("close", (), {}))
            kind, payload = self._conn.recv()
            if kind == "closed":
                self.messages = int(payload)
        except (EOFError, BrokenPipeError, OSError):
            pass
        self._proc.join(timeout=60)
        self._conn.close()


# ====================================================================== the observing half
class SimObserver:
    """Reads a simulator after reset and after every step, and feeds ``sink`` (a
    :class:`BagSink` or :class:`ProcessSink`).

    Args:
        sink: where the data goes.
        spec, planner, seed: the run (for ``/teamsearch/params`` and ``/teamsearch/run``).
        grid_period_s / state_period_s: rate caps, simulated seconds.
        live_speed: simulated seconds per wall second to hold the run to, or None.
    """

    def __init__(self, sink: BagSink | ProcessSink, spec: ScenarioSpec, *, planner: str,
                 seed: int, grid_period_s: float = GRID_PERIOD_S,
                 state_period_s: float = STATE_PERIOD_S,
                 live_speed: float | None = None) -> None:
        self._speed = live_speed
        self._wall0 = time.monotonic()
        self.sink = sink
        self._spec = spec
        self._planner = planner
        self._seed = seed
        self._grid_period = grid_period_s
        self._state_period = state_period_s
        self._last_grid: dict[str, NDArray[np.int8]] = {}
        self._last_grid_s = -math.inf
        self._last_state_s = -math.inf
        self._last_target: tuple[float, float] | None = None
        self._plans_seen = 0
        self._found = False

    def observe(self, sim: Simulator) -> None:
        """Record the simulator's state now."""
        t = sim.time_s
        if sim.steps == 0:
            self._wall0 = time.monotonic()
            params_text, run = bag_params(self._spec, self._planner, self._seed)
            true_map = self._spec.true_map
            self.sink.start(params_text, run, np.asarray(true_map.occupancy), true_map.frame)
        poses = np.array([(r.state.x_m, r.state.y_m, r.state.theta_rad) for r in sim.robots])
        detections = []
        for k, obs in enumerate(sim.last_observations):
            if obs.detection_xy is not None:
                x, y, yaw = poses[k]
                dx, dy = obs.detection_xy[0] - x, obs.detection_xy[1] - y
                c, s = math.cos(yaw), math.sin(yaw)
                detections.append((k, c * dx + s * dy, -s * dx + c * dy))
        self.sink.step(t, poses, detections)
        done = sim.done
        if done or t - self._last_state_s >= self._state_period - 1e-9:
            self._last_state_s = t
            est = sim.session.estimate()
            target = sim.target_xy
            moved = target != self._last_target
            self._last_target = target
            self.sink.state(t, poses, est.mean_xy, np.asarray(est.covariance),
                            target if moved else None)
        if done or t - self._last_grid_s >= self._grid_period - 1e-9:
            self._last_grid_s = t
            self._grids(sim, t)
        if len(sim.session.plan_ms) > self._plans_seen:
            self._plans_seen = len(sim.session.plan_ms)
            self._plan(sim, t)
        if sim.found and not self._found:
            self._found = True
            self.sink.event(t, "found", target_xy=list(sim.target_xy))
        if self._speed is not None:  # watching live: no faster than live_speed
            ahead = t / self._speed - (time.monotonic() - self._wall0)
            if ahead > 0:
                time.sleep(ahead)

    def _grids(self, sim: Simulator, t: float) -> None:
        grid = sim.grid_map
        layers: dict[str, Callable[[], NDArray[Any]]] = {
            "/map": lambda: grid.to_occupancy_map().occupancy,
            "/searched": lambda: rm.percent_grid(sim.session.searched.probability, 1.0),
            "/entropy_map": lambda: rm.percent_grid(grid.entropy_bits(), 1.0),
            "/target_belief": lambda: rm.percent_grid(sim.belief.probabilities),
        }
        changed: dict[str, NDArray[np.int8]] = {}
        for topic, values in layers.items():
            occ = np.asarray(values(), dtype=np.int8)
            last = self._last_grid.get(topic)
            if last is None or not np.array_equal(last, occ):
                self._last_grid[topic] = changed[topic] = occ
        if changed:
            self.sink.grids(t, grid.frame, changed)

    def _plan(self, sim: Simulator, t: float) -> None:
        plan = sim.last_plan
        if plan is None:
            return
        history = sim.history
        reasons = list(history.plans[-1].reasons) if history and history.plans else []
        paths: dict[str, NDArray[np.float64]] = {}
        cands: list[Candidate] = []
        robots: dict[str, Any] = {}
        for rp in plan.plans:
            wp = np.asarray(rp.waypoints_xy, dtype=np.float64).reshape(-1, 2)
            if rp.ok and len(wp):
                paths[rp.robot] = wp
            robots[rp.robot] = {"status": rp.status, "goal_xy": None if rp.goal_xy is None
                                else [float(rp.goal_xy[0]), float(rp.goal_xy[1])],
                                "utility": float(rp.utility), "reason": rp.reason}
            for k, c in enumerate(rp.candidates):
                if len(c.waypoints_xy):
                    x, y = c.waypoints_xy[-1]
                    cands.append((rp.robot, float(x), float(y), float(c.utility),
                                  k == rp.chosen))
        event = {"reasons": reasons, "plan_ms": round(float(sim.session.plan_ms[-1]), 3),
                 "robots": robots}
        self.sink.plan(t, paths, cands, event)

    def close(self, end_reason: str | None = None, t_s: float = 0.0) -> None:
        """The ``end`` event (when given), then the bag's index and metadata."""
        if end_reason is not None:
            self.sink.event(t_s, "end", reason=end_reason)
        self.sink.close()

    @property
    def messages(self) -> int:
        """Messages written (a :class:`ProcessSink` knows once closed)."""
        return self.sink.messages


def open_recorder(outputs: Outputs, spec: ScenarioSpec, *, planner: str, seed: int,
                  in_process: bool = False, live_speed: float | None = None) -> SimObserver:
    """A :class:`SimObserver` feeding ``outputs``: through a child process (default), or
    in this process.

    Args:
        live_speed: hold the simulation to this many simulated seconds per wall second (for
            watching it live), or None (as fast as it runs).

    Raises:
        InputError: the bag folder exists or cannot be created; the live port is taken.
    """
    robots = [(a.name, a.fov_half_width_m) for a in spec.agents]
    sink: BagSink | ProcessSink = (BagSink(outputs, robots) if in_process
                                   else ProcessSink(outputs, robots))
    return SimObserver(sink, spec, planner=planner, seed=seed, live_speed=live_speed)
