"""Scored detections: every person a robot's detector reports, with an identity score
(issue 16, item 1).

The message is a standard ``sensor_msgs/PointCloud2`` on ``/<robot>/scored_detections`` (no
vision_msgs wheel exists here), one cloud per frame the detector processed:

- ``header.stamp``: the frame's time; ``header.frame_id``: the global frame or the robot's base
  frame (as for ``/<robot>/detections``, :func:`teamsearch.ros.messages.detection_from_point`);
- one point per person reported, with FLOAT32 or FLOAT64 fields ``x`` and ``y`` (metres) and,
  optionally, ``score``: how much the person looks like the one sought, in [0, 1]. A cloud
  without a ``score`` field, or a NaN score, is a report with no identity evidence
  (uninformative: likelihood ratio 1);
- an EMPTY cloud (``width * height == 0``) is a look that saw nobody: negative information
  for the target belief.

A score outside [0, 1] drops the whole message (one warning line naming the topic).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField

from teamsearch.errors import InputError
from teamsearch.ros.messages import Pose2D, _placed, make_header, stamp_to_s

__all__ = ["ScoredLook", "scored_cloud_msg", "scored_look_from_cloud"]

_DTYPES = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}


@dataclass(frozen=True)
class ScoredLook:
    """One look of a robot's person detector, in the global frame.

    Attributes:
        robot: whose detector looked.
        reports: ``(x, y, score or None)`` per person reported; empty: it saw nobody.
        stamp_s: header stamp, seconds.
    """

    robot: str
    reports: tuple[tuple[float, float, float | None], ...]
    stamp_s: float


def scored_look_from_cloud(
    msg: PointCloud2,
    *,
    topic: str,
    global_frame: str,
    robot: str,
    robot_of_frame: dict[str, str],
    robot_poses: dict[str, Pose2D],
) -> ScoredLook:
    """A :class:`ScoredLook` from a ``sensor_msgs/PointCloud2`` (module docstring).

    Raises:
        InputError: no x/y field, a field that is not FLOAT32/FLOAT64, data shorter than the
            points, a non-finite position, a score outside [0, 1], a bad frame.

    >>> m = scored_cloud_msg([(1.0, 2.0)], [0.75], frame_id="map", t_s=3.0)
    >>> scored_look_from_cloud(m, topic="/r1/scored_detections", global_frame="map",
    ...                        robot="r1", robot_of_frame={}, robot_poses={})
    ScoredLook(robot='r1', reports=((1.0, 2.0, 0.75),), stamp_s=3.0)
    """
    n = int(msg.width) * int(msg.height)
    fields = {f.name: f for f in msg.fields}
    for name in ("x", "y"):
        if name not in fields:
            raise InputError(topic, f"no field {name!r} (fields x, y and optionally score)",
                             key="fields")
    cols: dict[str, np.ndarray] = {}
    data = bytes(msg.data)
    step = int(msg.point_step)
    if n and len(data) < n * step:
        raise InputError(topic, f"data holds {len(data)} bytes, {n} points need {n * step}",
                         key="data")
    endian = ">" if msg.is_bigendian else "<"
    for name in ("x", "y", "score"):
        f = fields.get(name)
        if f is None:
            continue
        if f.datatype not in _DTYPES:
            raise InputError(topic, "must be FLOAT32 or FLOAT64", key=f"fields.{name}")
        dtype = np.dtype({"names": [name], "formats": [endian + _DTYPES[f.datatype]],
                          "offsets": [int(f.offset)], "itemsize": step})
        cols[name] = np.frombuffer(data, dtype=dtype, count=n)[name].astype(np.float64)
    xs, ys = cols["x"], cols["y"]
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys))):
        raise InputError(topic, "a position is not finite", key="data")
    scores: list[float | None] = [None] * n
    if "score" in cols:
        s = cols["score"]
        bad = np.isfinite(s) & ((s < 0.0) | (s > 1.0)) | np.isinf(s)
        if bad.any():
            raise InputError(topic, f"score {float(s[bad][0])} is outside [0, 1]",
                             key="score")
        scores = [None if math.isnan(v) else float(v) for v in s]
    owner, placed = _placed(topic, msg.header.frame_id, list(zip(xs.tolist(), ys.tolist())),
                            global_frame=global_frame, robot=robot,
                            robot_of_frame=robot_of_frame, robot_poses=robot_poses)
    return ScoredLook(owner, tuple((x, y, sc) for (x, y), sc in zip(placed, scores)),
                      stamp_to_s(msg.header.stamp))


def scored_cloud_msg(points_xy: Sequence[tuple[float, float]], scores: Sequence[float] | None,
                     *, frame_id: str, t_s: float) -> PointCloud2:
    """A ``sensor_msgs/PointCloud2`` of scored reports (FLOAT32 x, y, score; without
    ``scores``: x, y only); no points: a look that saw nobody."""
    names = ["x", "y"] if scores is None else ["x", "y", "score"]
    msg = PointCloud2()
    msg.header = make_header(frame_id, t_s)
    msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, n in enumerate(names)]
    msg.height, msg.width = 1, len(points_xy)
    msg.is_bigendian, msg.is_dense = False, True
    msg.point_step = 4 * len(names)
    msg.row_step = msg.point_step * len(points_xy)
    rows = [[*p, *([] if scores is None else [scores[i]])] for i, p in enumerate(points_xy)]
    msg.data = np.asarray(rows, dtype="<f4").reshape(-1).tobytes() if rows else b""
    return msg
