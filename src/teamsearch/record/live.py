"""``teamsearch run --live``: the bag's topics served over the Foxglove WebSocket protocol.

:class:`LiveServer` starts the ``foxglove-sdk`` WebSocket server (bound to 127.0.0.1 by
default) and advertises one channel per topic, CDR-encoded with the ``ros2msg`` schema of its
ROS 2 type, so Foxglove decodes them as it decodes a ROS 2 bag or a ROS 2 bridge: open
Foxglove, *Open connection* → *Foxglove WebSocket* → ``ws://127.0.0.1:8765``, and import the
layout ``teamsearch/data/foxglove/teamsearch-layout.json``. Log times are simulated time.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from teamsearch.record import messages as rm

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "LiveServer"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765


class LiveServer:
    """A Foxglove WebSocket server with a channel per topic of ``topics`` (``{topic: ROS 2
    type}``); :meth:`write_cdr` logs a CDR message on its channel (sent to every client
    subscribed to it)."""

    def __init__(self, topics: Mapping[str, str], *, host: str = DEFAULT_HOST,
                 port: int = DEFAULT_PORT) -> None:
        import foxglove

        self._context = foxglove.Context()
        store = rm.typestore()
        self._channels: dict[str, Any] = {}
        for topic, msgtype in topics.items():
            text, _ = store.generate_msgdef(msgtype, ros_version=2)
            schema = foxglove.Schema(name=msgtype, encoding="ros2msg", data=text.encode())
            self._channels[topic] = foxglove.Channel(topic, schema=schema,
                                                     message_encoding="cdr",
                                                     context=self._context)
        self._server = foxglove.start_server(name="teamsearch", host=host, port=port,
                                             context=self._context)
        self.port = int(self._server.port)

    def write_cdr(self, topic: str, data: bytes | memoryview, t_s: float) -> None:
        """Send one message to the subscribed clients."""
        channel = self._channels[topic]
        if channel.has_sinks():
            channel.log(bytes(data), log_time=round(t_s * 1e9))

    def flush(self, force: bool = False) -> None:
        """Nothing to flush (kept for the output interface)."""

    def close(self) -> None:
        """Stop the server."""
        self._server.stop()
