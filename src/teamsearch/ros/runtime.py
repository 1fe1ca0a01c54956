"""What every teamsearch ROS node shares: QoS profiles, node creation, clock, spinning.

Written against the plain rclpy API available since Humble (``Node``, ``QoSProfile``,
``create_timer``, ``SingleThreadedExecutor``, ``parameter_overrides``), so the nodes run on a
system ROS 2 (Humble, Jazzy, Kilted) and on the PyPI wheels alike.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from teamsearch.ros.messages import stamp_to_s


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
    for a clean exit on SIGINT/SIGTERM); SIGKILL of course needs nothing.
    """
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
