"""Read a search out of a rosbag2 folder (MCAP or sqlite3): map, poses, detections, params.

:func:`load_bag` reads an MCAP bag sequentially with the ``mcap`` stream reader, so a file
cut off mid-write (no index, no footer: the recorder was killed) is read up to its last complete
chunk, and a sqlite3 bag with ``rosbags``; :func:`read_bag` decodes the messages (``rosbags``
typestore). Every problem a user can cause is an
:class:`~teamsearch.errors.InputError` naming the bag (or the topic) and the reason.

Robots' poses come from, in this order, the topic named for the robot (``--topics``
``/<r>/pose:=…``), ``/<r>/pose``, ``/<r>/amcl_pose``, ``/<r>/odom`` (PoseStamped,
PoseWithCovarianceStamped or Odometry, whichever type the bag holds), or else ``/tf``
(``global_frame → <r>/base_link``). A pose in another frame is moved into the global frame with
the newest ``/tf`` transform ``global_frame → frame`` at or before its stamp.
"""

from __future__ import annotations

import bisect
import json
import math
import struct
from collections import defaultdict
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from teamsearch.errors import InputError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import OccupancyMap
from teamsearch.record import messages as rm

__all__ = ["BagData", "RawBag", "RobotTrack", "load_bag", "read_bag"]

POSE_TYPES = (
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
    "nav_msgs/msg/Odometry",
)
TF_TYPE = "tf2_msgs/msg/TFMessage"
DETECTION_TYPE = "geometry_msgs/msg/PointStamped"
LOOKS_TYPE = "geometry_msgs/msg/PoseArray"  # /<r>/detections: every look, empty = none


@dataclass(frozen=True)
class RobotTrack:
    """One robot's poses in the global frame: ``times_s`` ``(N,)`` and ``poses`` ``(N, 3)``
    ``[x_m, y_m, theta_rad]``, from ``source`` (a topic, or ``/tf``)."""

    times_s: NDArray[np.float64]
    poses: NDArray[np.float64]
    source: str


@dataclass(frozen=True)
class BagData:
    """What :func:`read_bag` found.

    Attributes:
        path: the bag folder.
        maps: every map message ``(t_s, map)``, in time order.
        truth_map: ``/truth/map`` (a simulated run's true world), if present.
        tracks: per robot in ``robots``, its poses.
        detections: ``(t_s, robot or "")`` of every detection message, in time order.
        entropy: ``(t_s, total bits)`` from ``/entropy_map`` (0..100 = 0..1 bit per cell).
        params_text: the ``/teamsearch/params`` YAML, if the bag carries it.
        run: the ``/teamsearch/run`` record, if present.
        events: the ``/events`` JSON objects.
        end_s: the newest stamp read.
        cut: why reading stopped early (a bag cut off mid-write), else None.
    """

    path: Path
    maps: list[tuple[float, OccupancyMap]]
    truth_map: OccupancyMap | None
    tracks: dict[str, RobotTrack]
    detections: list[tuple[float, str]]
    entropy: list[tuple[float, float]]
    params_text: str | None
    run: dict[str, Any] | None
    events: list[dict[str, Any]] = field(default_factory=list)
    end_s: float = 0.0
    cut: str | None = None


# ------------------------------------------------------------------ raw message streams
@dataclass(frozen=True)
class _Raw:
    topic: str
    msgtype: str
    t_ns: int
    data: bytes | memoryview


def _storage_file(bag: Path) -> tuple[str, list[Path]]:
    import yaml

    meta = bag / "metadata.yaml"
    if not bag.exists():
        raise InputError(str(bag), "does not exist")
    if not bag.is_dir():
        raise InputError(str(bag), "is not a rosbag2 folder (give the folder holding "
                         "metadata.yaml)")
    if not meta.is_file():
        raise InputError(str(bag), "no metadata.yaml: not a rosbag2 folder (a bag recorded by "
                         "ros2 bag that lost it: 'ros2 bag reindex' rebuilds it)")
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        info = yaml.load(meta.read_text("utf-8"), Loader=loader)["rosbag2_bagfile_information"]
        storage = str(info.get("storage_identifier") or "")
        files = [bag / str(f) for f in info.get("relative_file_paths") or []]
    except (yaml.YAMLError, TypeError, KeyError, AttributeError, UnicodeDecodeError) as exc:
        raise InputError(str(meta), f"not rosbag2 metadata ({type(exc).__name__})") from None
    if storage not in ("mcap", "sqlite3"):
        raise InputError(str(meta), f"unknown storage {storage!r} (mcap or sqlite3)")
    if not files:
        raise InputError(str(meta), "names no storage file")
    for f in files:
        if not f.is_file():
            raise InputError(str(meta), f"names {f.name}, which is not in the folder")
    return storage, files


def _sqlite_stream(bag: Path, keep: Callable[[str, str], bool]) -> Iterator[_Raw]:
    from rosbags.rosbag2 import Reader, ReaderError

    try:
        with Reader(bag) as reader:
            conns = [c for c in reader.connections if keep(c.topic, c.msgtype)]
            for conn, t_ns, data in reader.messages(connections=conns):
                yield _Raw(conn.topic, conn.msgtype, int(t_ns), data)
    except ReaderError as exc:
        raise InputError(str(bag), f"cannot read the bag: {exc}") from None


def _mcap_stream(path: Path, keep: Callable[[str, str], bool], cut: list[str]
                 ) -> Iterator[_Raw]:
    """The messages of an MCAP file in file order, read sequentially (so a file cut off
    mid-write, with no index and no footer, is read up to its last complete record)."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Footer, Message, Schema
    from mcap.stream_reader import StreamReader

    with path.open("rb") as f:
        head = f.read(8)
        if head != b"\x89MCAP0\r\n":
            raise InputError(str(path), "not an MCAP file (bad magic)" if len(head) == 8
                             else "truncated MCAP: shorter than its magic")
        f.seek(0)
        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, str]] = {}
        records = StreamReader(f, skip_magic=False, emit_chunks=False).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                cut.append(f"{path.name} ends after a complete record at byte {f.tell()} "
                           "with no footer (cut off mid-write): read up to the cut")
                return
            except (McapError, struct.error, ValueError, EOFError, OSError) as exc:
                cut.append(f"{path.name} is cut off inside a record near byte {f.tell()} "
                           f"({type(exc).__name__}): read up to the cut")
                return
            if isinstance(record, Footer):
                return
            if isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
            elif isinstance(record, Message) and record.channel_id in channels:
                topic, msgtype = channels[record.channel_id]
                if keep(topic, msgtype):
                    yield _Raw(topic, msgtype, int(record.log_time), record.data)


# ------------------------------------------------------------------ decoding
def _stamp_s(msg: Any) -> float:
    return float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _grid(topic: str, msg: Any) -> OccupancyMap:
    info = msg.info
    w, h, res = int(info.width), int(info.height), float(info.resolution)
    data = np.asarray(msg.data, dtype=np.int8)
    if w <= 0 or h <= 0 or not (math.isfinite(res) and res > 0):
        raise InputError(topic, f"map of {w}×{h} cells at {res} m per cell")
    if data.size != w * h:
        raise InputError(topic, f"map data has {data.size} cells, not {w}×{h}")
    if abs(_yaw(info.origin.orientation)) > 1e-6:
        raise InputError(topic, "map origin is rotated (not supported)")
    frame = Frame(float(info.origin.position.x), float(info.origin.position.y), res, h, w)
    return OccupancyMap(frame, data.reshape(h, w).copy(), topic)


def _pose_of(msg: Any, msgtype: str) -> Any:
    if msgtype == "geometry_msgs/msg/PoseStamped":
        return msg.pose
    return msg.pose.pose  # PoseWithCovarianceStamped, Odometry


class _TfBuffer:
    """2-D transforms ``parent → child`` over time (newest at or before a stamp)."""

    def __init__(self) -> None:
        self.edges: dict[tuple[str, str], tuple[list[float], list[tuple[float, float, float]]]] = (
            defaultdict(lambda: ([], [])))

    def add(self, msg: Any) -> None:
        for tf in msg.transforms:
            key = (tf.header.frame_id.lstrip("/"), tf.child_frame_id.lstrip("/"))
            times, values = self.edges[key]
            tr = tf.transform
            times.append(_stamp_s(tf))
            values.append((float(tr.translation.x), float(tr.translation.y), _yaw(tr.rotation)))

    def lookup(self, parent: str, child: str, t_s: float) -> tuple[float, float, float] | None:
        """``parent → child`` at ``t_s`` (directly, or through one intermediate frame)."""
        direct = self._at((parent, child), t_s)
        if direct is not None:
            return direct
        for (p, mid), _ in list(self.edges.items()):
            if p != parent:
                continue
            a = self._at((parent, mid), t_s)
            b = self._at((mid, child), t_s)
            if a is not None and b is not None:
                return _compose(a, b)
        return None

    def _at(self, key: tuple[str, str], t_s: float) -> tuple[float, float, float] | None:
        if key not in self.edges:
            return None
        times, values = self.edges[key]
        k = bisect.bisect_right(times, t_s + 1e-9) - 1
        return values[max(k, 0)] if times else None


def _compose(a: tuple[float, float, float], b: tuple[float, float, float]
             ) -> tuple[float, float, float]:
    """The planar transform ``a ∘ b`` (b expressed in a's child frame)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


@dataclass(frozen=True)
class RawBag:
    """The undecoded messages of a bag worth reading, in time order, and why reading
    stopped early (None: the whole file was read)."""

    path: Path
    messages: list[_Raw]
    cut: str | None

    def own(self) -> tuple[str | None, dict[str, Any] | None]:
        """The bag's ``/teamsearch/params`` YAML text and ``/teamsearch/run`` record."""
        store = rm.typestore()
        found: dict[str, str] = {}
        for raw in self.messages:
            if raw.topic in ("/teamsearch/params", "/teamsearch/run") and raw.msgtype == rm.STRING:
                found[raw.topic] = str(store.deserialize_cdr(raw.data, raw.msgtype).data)
        run = found.get("/teamsearch/run")
        return found.get("/teamsearch/params"), None if run is None else json.loads(run)


_DECODED = frozenset({rm.OCCUPANCY_GRID, rm.STRING, TF_TYPE, DETECTION_TYPE, LOOKS_TYPE,
                      *POSE_TYPES})
_LEAVES = ("pose", "odom", "amcl_pose", "detection", "map", "entropy_map", "detections", "tf")


def load_bag(bag: Path) -> RawBag:
    """Read the messages of ``bag`` that :func:`read_bag` may decode (by type, and every
    message on a topic named like a map, pose or detection topic, whatever its type).

    Raises:
        InputError: not a rosbag2 folder, bad metadata, a truncated MCAP with no complete
            message.
    """
    cut: list[str] = []
    storage, files = _storage_file(bag)
    if storage == "sqlite3":
        out = list(_sqlite_stream(bag, _keep))
    else:
        out = [raw for f in files for raw in _mcap_stream(f, _keep, cut)]
        if not out and cut:
            raise InputError(str(files[0]), f"truncated MCAP: no complete message before the "
                             f"cut ({cut[0]})")
    out.sort(key=lambda raw: raw.t_ns)
    return RawBag(bag, out, cut[0] if cut else None)


def _keep(topic: str, msgtype: str) -> bool:
    return msgtype in _DECODED or topic.rsplit("/", 1)[-1] in _LEAVES


def read_bag(raw_bag: RawBag, robots: Mapping[str, str], *, global_frame: str = "map",
             topics: Mapping[str, str] | None = None) -> BagData:
    """Decode the search in a bag read by :func:`load_bag`.

    Args:
        raw_bag: the bag's messages.
        robots: robot name → its base frame (``<r>/base_link``).
        global_frame: the frame of the map.
        topics: remappings ``{canonical topic: topic in this bag}`` (``/map``, ``/<r>/pose``,
            ``/detections``, ``/<r>/detections`` (a non-empty look), ``/entropy_map``, ``/tf``).

    Raises:
        InputError: no map, a needed topic of an unexpected type, poses in a frame with no
            transform to ``global_frame``, a robot with no pose.
    """
    remap = dict(topics or {})
    bag = raw_bag.path

    def name(canonical: str) -> str:
        return remap.get(canonical, canonical)

    store = rm.typestore()
    map_topic = name("/map")
    pose_candidates = {
        r: [name(f"/{r}/pose")] if f"/{r}/pose" in remap
        else [f"/{r}/pose", f"/{r}/amcl_pose", f"/{r}/odom"] for r in robots}
    det_topics = {name("/detections"): ""} | {name(f"/{r}/detection"): r for r in robots}
    look_topics = {name(f"/{r}/detections"): r for r in robots}
    entropy_topic, tf_topics = name("/entropy_map"), (name("/tf"), "/tf_static")
    expected: dict[str, tuple[str, ...]] = {
        map_topic: (rm.OCCUPANCY_GRID,), "/truth/map": (rm.OCCUPANCY_GRID,),
        entropy_topic: (rm.OCCUPANCY_GRID,),
        **dict.fromkeys(tf_topics, (TF_TYPE,)),
        **dict.fromkeys(det_topics, (DETECTION_TYPE,)),
        **dict.fromkeys(look_topics, (LOOKS_TYPE,)),
        **dict.fromkeys(("/events", "/teamsearch/params", "/teamsearch/run"), (rm.STRING,)),
    }
    for cands in pose_candidates.values():
        expected.update(dict.fromkeys(cands, POSE_TYPES))
    maps: list[tuple[float, OccupancyMap]] = []
    truth: OccupancyMap | None = None
    entropy: list[tuple[float, float]] = []
    detections: list[tuple[float, str]] = []
    events: list[dict[str, Any]] = []
    params_text: str | None = None
    run: dict[str, Any] | None = None
    tf_raw: list[_Raw] = []
    raw_poses: dict[str, list[tuple[float, str, float, float, float]]] = defaultdict(list)
    end_ns = 0
    for raw in raw_bag.messages:
        types = expected.get(raw.topic)
        if types is None:
            continue
        end_ns = max(end_ns, raw.t_ns)
        topic, msgtype = raw.topic, raw.msgtype
        if msgtype not in types:
            raise InputError(topic, f"unknown message type {msgtype!r} here (expected "
                             f"{' or '.join(types)})")
        if topic in tf_topics:
            tf_raw.append(raw)  # decoded only when a pose needs it
            continue
        msg = store.deserialize_cdr(raw.data, msgtype)
        if topic == map_topic:
            maps.append((_stamp_s(msg), _grid(topic, msg)))
        elif topic == "/truth/map":
            truth = _grid(topic, msg)
        elif topic == entropy_topic:
            data = np.asarray(msg.data, dtype=np.float64)
            entropy.append((_stamp_s(msg), float(np.where(data < 0, 100.0, data).sum() / 100)))
        elif topic in det_topics:
            robot = det_topics[topic] or _robot_of_frame(msg.header.frame_id, robots)
            detections.append((_stamp_s(msg), robot))
        elif topic in look_topics:
            if len(msg.poses):  # a look that saw something (an empty array saw nothing)
                detections.append((_stamp_s(msg), look_topics[topic]))
        elif topic == "/events":
            events.append(json.loads(msg.data))
        elif topic == "/teamsearch/params":
            params_text = msg.data
        elif topic == "/teamsearch/run":
            run = json.loads(msg.data)
        else:
            p = _pose_of(msg, msgtype)
            raw_poses[topic].append((_stamp_s(msg), msg.header.frame_id.lstrip("/"),
                                     float(p.position.x), float(p.position.y),
                                     _yaw(p.orientation)))
    if not maps and truth is None:
        raise InputError(str(bag), f"no map: the bag has no message on {map_topic} (remap "
                         "it with --topics /map:=TOPIC)")
    tf = _TfBuffer()
    direct = all(any(raw_poses.get(t) for t in cands) for cands in pose_candidates.values())
    if not direct or any(row[1] != global_frame for rows in raw_poses.values() for row in rows):
        for raw in tf_raw:
            tf.add(store.deserialize_cdr(raw.data, raw.msgtype))
    tracks = {r: _track(r, base, pose_candidates[r], raw_poses, tf, global_frame)
              for r, base in robots.items()}
    detections.sort()
    return BagData(bag, maps, truth, tracks, detections, entropy, params_text, run, events,
                   end_ns * 1e-9, raw_bag.cut)


def _robot_of_frame(frame_id: str, robots: Mapping[str, str]) -> str:
    fid = frame_id.lstrip("/")
    for robot, base in robots.items():
        if base.lstrip("/") == fid:
            return robot
    return ""


def _track(robot: str, base_frame: str, candidates: list[str],
           raw: Mapping[str, list[tuple[float, str, float, float, float]]], tf: _TfBuffer,
           global_frame: str) -> RobotTrack:
    for topic in candidates:
        rows = raw.get(topic)
        if not rows:
            continue
        out = np.empty((len(rows), 4))
        for k, (t, frame, x, y, yaw) in enumerate(rows):
            if frame != global_frame:
                a = tf.lookup(global_frame, frame, t)
                if a is None:
                    raise InputError(topic, f"poses in frame {frame!r}, which has no transform "
                                     f"to {global_frame!r} in /tf")
                x, y, yaw = _compose(a, (x, y, yaw))
            out[k] = (t, x, y, yaw)
        out = out[np.argsort(out[:, 0], kind="stable")]
        return RobotTrack(out[:, 0].copy(), out[:, 1:].copy(), topic)
    base = base_frame.lstrip("/")
    key = (global_frame, base)
    if key in tf.edges or any(child == base for _, child in tf.edges):
        times = sorted({t for (_, child), (ts, _) in tf.edges.items() if child == base
                        for t in ts})
        poses = []
        for t in times:
            a = tf.lookup(global_frame, base, t)
            if a is None:
                raise InputError("/tf", f"{base!r} has no transform to {global_frame!r}")
            poses.append(a)
        return RobotTrack(np.array(times), np.array(poses).reshape(-1, 3), "/tf")
    raise InputError(str(candidates[0]), f"no poses of robot {robot!r} (looked for "
                     f"{', '.join(candidates)} and /tf {global_frame} → {base}; remap with "
                     f"--topics /{robot}/pose:=TOPIC)")
