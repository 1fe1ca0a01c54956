"""Record, watch and evaluate searches as ROS 2 bags (rosbag2 folders, MCAP storage).

* :class:`~teamsearch.record.recorder.BagRecorder` writes a simulated run
  (``teamsearch run --record``) with the live nodes' topics and types, plus ``/truth/…``;
* :func:`~teamsearch.record.evaluate.evaluate_bag` computes the simulator's metrics from any
  bag with a map and poses (``teamsearch evaluate BAG``).

An adapter: it imports the simulator and the parameters of :mod:`teamsearch.ros` (which need
no rclpy); messages are built and encoded with ``rosbags``, so no ROS installation is needed.
Install with ``pip install 'teamsearch[record]'``.
"""

from __future__ import annotations

__all__ = ["require_record_extra"]


def require_record_extra(flag: str) -> None:
    """Raise :class:`~teamsearch.errors.InputError` (source ``flag``) when the ``record``
    extra (``rosbags``, ``mcap``) is not installed."""
    from teamsearch.errors import InputError

    try:
        import mcap  # noqa: F401
        import rosbags  # noqa: F401
    except ImportError as exc:
        raise InputError(flag, f"needs the record extra: pip install 'teamsearch[record]' "
                         f"({exc})") from None
