"""What every teamsearch ROS node shares: QoS profiles, node creation, clock, spinning.

Written against the plain rclpy API available since Humble (``Node``, ``QoSProfile``,
``create_timer``, ``SingleThreadedExecutor``, ``parameter_overrides``), so the nodes run on a
system ROS 2 (Humble, Jazzy, Kilted) and on the PyPI wheels alike.

Before its DDS participant exists, every node points Fast DDS at the participant profile shipped
with the package (:func:`apply_dds_profile`): it announces the participant every second instead
of every 3 s, so a late joiner is discovered within about a second (BENCHMARKS.md, "ROS 2
discovery").
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable, Mapping, MutableMapping
from pathlib import Path
from types import FrameType

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from teamsearch.ros.messages import stamp_to_s

DDS_PROFILE_PATH = Path(__file__).resolve().parent.parent / "data" / "ros" / "fastdds_discovery.xml"
"""The shipped Fast DDS XML profile: one default participant profile, no topic QoS."""

DDS_PROFILE_OPT_OUT_ENV = "TEAMSEARCH_DDS_PROFILE"
"""Set to ``0`` (or ``off``, ``false``, ``no``) to leave Fast DDS on its own defaults."""

PROFILE_FILE_ENVS = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")
"""Where Fast DDS 3.x (Kilted, the PyPI wheels) and Fast DDS 2.x (Humble, Jazzy) look for an
XML profiles file; a user's value of either wins."""

CWD_PROFILE_FILES = ("DEFAULT_FASTDDS_PROFILES.xml", "DEFAULT_FASTRTPS_PROFILES.xml")
"""Files Fast DDS loads from the working directory of its own accord."""

_FAST_DDS_RMWS = ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")
_FAST_DDS_2_DISTROS = ("humble", "iron", "jazzy")


def dds_profile_env(environ: Mapping[str, str], *, cwd: Path) -> dict[str, str]:
    """The variables that make Fast DDS load :data:`DDS_PROFILE_PATH`; ``{}`` to add none.

    None when the user has configured Fast DDS already — either profiles variable set (even
    empty), a default profiles file in ``cwd`` — when another RMW is selected, or when
    :data:`DDS_PROFILE_OPT_OUT_ENV` says no. Otherwise ``FASTDDS_DEFAULT_PROFILES_FILE``, and
    on a Fast DDS 2.x distro (``ROS_DISTRO`` humble, iron, jazzy) the older
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` too (Kilted's rmw warns that the old name is deprecated).

    >>> dds_profile_env({"FASTDDS_DEFAULT_PROFILES_FILE": "/my/dds.xml"}, cwd=Path("/"))
    {}
    >>> list(dds_profile_env({}, cwd=Path("/")))
    ['FASTDDS_DEFAULT_PROFILES_FILE']
    """
    if environ.get(DDS_PROFILE_OPT_OUT_ENV, "").strip().lower() in ("0", "off", "false", "no"):
        return {}
    if environ.get("RMW_IMPLEMENTATION", "") not in _FAST_DDS_RMWS:
        return {}
    if any(name in environ for name in PROFILE_FILE_ENVS):
        return {}
    if any((cwd / name).exists() for name in CWD_PROFILE_FILES):
        return {}
    names = PROFILE_FILE_ENVS if environ.get("ROS_DISTRO", "") in _FAST_DDS_2_DISTROS else (
        PROFILE_FILE_ENVS[0],
    )
    return {name: str(DDS_PROFILE_PATH) for name in names}


def apply_dds_profile(environ: MutableMapping[str, str] | None = None) -> dict[str, str]:
    """Add :func:`dds_profile_env` to ``environ`` (default ``os.environ``); returns what it added.

    Fast DDS reads the variable when the process creates its first participant, so this must
    run before ``rclpy.init``; child processes inherit it.
    """
    target = os.environ if environ is None else environ
    added = dds_profile_env(target, cwd=Path.cwd())
    target.update(added)
    return added


def latched_qos(depth: int = 1) -> QoSProfile:
    """Reliable + transient-local: a late subscriber gets the last ``depth`` messages.

    Used for the map (as map_server / slam_toolbox publish it), plans, goals and the RViz grids.
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def stream_qos(depth: int = 10, *, reliable: bool = True) -> QoSProfile:
    """Volatile stream; best-effort subscriptions match reliable and best-effort publishers."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def make_node(name: str, *, use_sim_time: bool, context: Context | None = None) -> Node:
    """A node called ``name``; with ``use_sim_time`` its clock follows ``/clock``."""
    return Node(
        name,
        context=context,
        parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, use_sim_time)],
        automatically_declare_parameters_from_overrides=False,
    )


class ClockWatch:
    """Whether the node's ROS time can be trusted yet.

    Under ``use_sim_time`` the node's clock reads 0 until the first ``/clock`` message; the
    simulator may also hold ``/clock`` at 0 while it waits for the first plans, so "time is 0"
    does not mean "no clock". This subscribes ``/clock`` and records that one has arrived.
    """

    def __init__(self, node: Node, *, use_sim_time: bool) -> None:
        self.ready = not use_sim_time
        if use_sim_time:
            from rosgraph_msgs.msg import Clock as ClockMsg

            node.create_subscription(
                ClockMsg, "/clock", self._on_clock, stream_qos(1, reliable=False)
            )

    def _on_clock(self, msg: object) -> None:
        self.ready = True


def wall_timer(node: Node, period_s: float, callback: Callable[[], None]) -> object:
    """A timer on the steady (wall) clock, so it fires even while simulated time is held.

    The callbacks read the node's ROS time (:func:`now_s`) for their logic.
    """
    from rclpy.clock import Clock

    try:
        from rclpy.clock_type import ClockType
    except ImportError:  # pragma: no cover - Humble keeps it in rclpy.clock
        from rclpy.clock import ClockType  # type: ignore[attr-defined,no-redef,unused-ignore]

    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def now_s(node: Node) -> float:
    """The node's clock (ROS time: ``/clock`` under ``use_sim_time``) in seconds."""
    return stamp_to_s(node.get_clock().now().to_msg())


def spin(
    nodes: list[Node],
    *,
    context: Context | None = None,
    should_stop: Callable[[], bool] = lambda: False,
    poll_s: float = 0.05,
) -> None:
    """Spin ``nodes`` until ``should_stop()`` is true, SIGINT/SIGTERM, or the context ends."""
    stop = threading.Event()

    def _on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    executor = SingleThreadedExecutor(context=context)
    for n in nodes:
        executor.add_node(n)
    try:
        while not stop.is_set() and not should_stop() and rclpy.ok(context=context):
            executor.spin_once(timeout_sec=poll_s)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for n in nodes:
            executor.remove_node(n)
        executor.shutdown(timeout_sec=0.5)
        for s, handler in previous.items():
            signal.signal(s, handler)


def run_nodes(
    build: Callable[[Context], list[Node]],
    *,
    should_stop: Callable[[], bool] = lambda: False,
) -> None:
    """Init a private rclpy context, build the nodes, spin them, clean up on exit.

    The context is initialised without rclpy's own signal handlers (``spin`` installs its own
    for a clean exit on SIGINT/SIGTERM); SIGKILL of course needs nothing. Before it, the
    shipped Fast DDS profile is put in the environment (:func:`apply_dds_profile`).
    """
    apply_dds_profile()
    context = Context()
    try:
        rclpy.init(context=context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    except TypeError:  # pragma: no cover - older rclpy without signal_handler_options
        rclpy.init(context=context)
    nodes: list[Node] = []
    try:
        nodes = build(context)
        spin(nodes, context=context, should_stop=should_stop)
    finally:
        for n in nodes:
            n.destroy_node()
        if context.ok():
            context.try_shutdown()
