"""A rosbag2 folder being written, that survives its writer being killed.

:class:`BagWriter` wraps the ``rosbags`` writer (rosbag2 version 9, MCAP storage with zstd
chunks). It writes a provisional ``metadata.yaml`` as soon as the bag opens (the storage file and
the topics, no counts; ``rosbags`` replaces it complete at :meth:`BagWriter.close`) and closes
and flushes the current MCAP chunk at least every ``flush_period_s`` wall seconds, so a bag
whose writer was killed holds every message up to its last flush, and ``teamsearch evaluate``
reads it (sequentially, up to the cut).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from teamsearch.errors import InputError
from teamsearch.fileio import atomic_write_text
from teamsearch.record import messages as rm

__all__ = ["FLUSH_PERIOD_S", "BagWriter", "check_new_bag"]

FLUSH_PERIOD_S = 1.0
"""Wall seconds between chunk flushes: what a killed writer loses at most."""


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


def check_new_bag(path: Path) -> None:
    """Raise :class:`InputError` when ``path`` exists (a bag is never overwritten)."""
    if path.exists():
        raise InputError(str(path), "the bag folder exists already; remove it or choose "
                         "another --out")


class BagWriter:
    """Creates the rosbag2 folder ``path`` (it must not exist) with ``topics``
    (``{topic: ROS 2 type}``); the topics in ``latched`` are offered transient-local (so
    ``ros2 bag play`` republishes them latched, as the live nodes do).

    Raises:
        InputError: the folder exists or cannot be created (source: the folder).
    """

    def __init__(self, path: Path, topics: Mapping[str, str], *, latched: Iterable[str] = (),
                 flush_period_s: float = FLUSH_PERIOD_S) -> None:
        from rosbags.rosbag2 import Writer
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin

        self.path = Path(path)
        check_new_bag(self.path)
        self._flush_period = flush_period_s
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self._writer.open()
        except OSError as exc:
            raise InputError(str(self.path), f"cannot create the bag ({exc.strerror})") from None
        store = rm.typestore()
        held = set(latched)
        self.types = dict(topics)
        self._conn = {
            topic: self._writer.add_connection(topic, msgtype, typestore=store,
                                               offered_qos_profiles=_qos(topic in held))
            for topic, msgtype in self.types.items()
        }
        self._serialize = store.serialize_cdr
        self._write_provisional_metadata()
        self._last_flush = time.monotonic()
        self.messages = 0
        self._closed = False

    def write(self, topic: str, msg: Any, t_s: float) -> None:
        """Serialise ``msg`` (a ``rosbags`` message of the topic's type) at ``t_s``."""
        self.write_cdr(topic, self._serialize(msg, self.types[topic]), t_s)

    def write_cdr(self, topic: str, data: bytes | memoryview, t_s: float) -> None:
        """Write an already CDR-serialised message (e.g. from an rclpy raw subscription)."""
        self._writer.write(self._conn[topic], round(t_s * 1e9), data)
        self.messages += 1
        self.flush()

    def _write_provisional_metadata(self) -> None:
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
                 "message_count": 0} for t, ty in self.types.items()],
            "compression_format": "",
            "compression_mode": "",
            "files": [],
            "custom_data": {"teamsearch.state": "recording"},
            "ros_distro": "rosbags",
        }
        atomic_write_text(self.path / "metadata.yaml",
                          yaml.safe_dump({"rosbag2_bagfile_information": info}))

    def flush(self, force: bool = False) -> None:
        """Close the current chunk and flush the file, if ``flush_period_s`` has passed."""
        from rosbags.rosbag2.storage_mcap import McapWriter

        now = time.monotonic()
        if self._closed or (not force and now - self._last_flush < self._flush_period):
            return
        self._last_flush = now
        storage = self._writer.storage
        if isinstance(storage, McapWriter):
            if storage.chunk.bio.tell():
                storage.close_chunk()
            storage.bio.flush()

    @property
    def closed(self) -> bool:
        """:meth:`close` was called."""
        return self._closed

    def close(self) -> None:
        """Write the index, the footer and the final ``metadata.yaml`` (once)."""
        if not self._closed:
            self._closed = True
            self._writer.close()
