"""``teamsearch run --live``: a plain ``websockets`` client speaking the Foxglove WebSocket
protocol (subprotocol ``foxglove.sdk.v1``, the one foxglove-sdk 0.30 accepts) on loopback gets
the channels advertised and the messages it subscribes to."""

from __future__ import annotations

import json
import os
import re
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("foxglove", reason="needs the record extra")
from rosbags.typesys import Stores, get_typestore
from websockets.sync.client import connect

REPO = Path(__file__).resolve().parents[2]


def _live_port(proc: subprocess.Popen[str]) -> int:
    assert proc.stderr is not None
    deadline = time.monotonic() + 120
    buf = ""
    while time.monotonic() < deadline:
        chunk = proc.stderr.readline()
        if not chunk:
            assert proc.poll() is None, buf
            continue
        buf += chunk
        m = re.search(r"live on ws://127\.0\.0\.1:(\d+)", chunk)
        if m:
            return int(m.group(1))
    raise AssertionError(f"no live line in {buf!r}")


def test_live_server_answers_a_foxglove_websocket_client(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "teamsearch", "run", "paper-13m-3r-v1", "--max-time", "60",
         "--mode", "continuous", "--no-animation", "--live", "--live-port", "0",
         "--live-speed", "1", "--out", str(tmp_path / "run")],
        cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        port = _live_port(proc)
        t_live = time.monotonic()  # the run starts its clock after it said so
        with connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"],
                     open_timeout=30) as ws:
            assert ws.subprotocol == "foxglove.sdk.v1"
            channels: dict[str, dict[str, Any]] = {}
            deadline = time.monotonic() + 30
            while "/robot3/fov" not in channels and time.monotonic() < deadline:
                msg = json.loads(ws.recv(timeout=30))
                if msg["op"] == "serverInfo":
                    assert msg["name"] == "teamsearch"
                elif msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            for topic, schema in (("/map", "nav_msgs/msg/OccupancyGrid"),
                                  ("/robot1/pose", "geometry_msgs/msg/PoseStamped"),
                                  ("/candidates", "visualization_msgs/msg/MarkerArray"),
                                  ("/clock", "rosgraph_msgs/msg/Clock")):
                assert channels[topic]["schemaName"] == schema
                assert channels[topic]["encoding"] == "cdr"
                assert channels[topic]["schemaEncoding"] == "ros2msg"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 1, "channelId": channels["/clock"]["id"]},
                {"id": 2, "channelId": channels["/robot1/pose"]["id"]}]}))
            store = get_typestore(Stores.ROS2_JAZZY)
            clock: list[int] = []
            wall: list[float] = []
            poses = 0
            while len(clock) < 20 or poses < 20:
                data = ws.recv(timeout=120)  # the run warms its kernels up first
                if isinstance(data, str):
                    continue  # status or advertise updates
                assert data[0] == 0x01  # message data
                sub, log_ns = struct.unpack_from("<IQ", data, 1)
                payload = data[13:]
                if sub == 1:
                    c = store.deserialize_cdr(payload, "rosgraph_msgs/msg/Clock").clock
                    assert c.sec * 10**9 + c.nanosec == log_ns
                    clock.append(log_ns)
                    wall.append(time.monotonic())
                else:
                    p = store.deserialize_cdr(payload, "geometry_msgs/msg/PoseStamped")
                    assert p.header.frame_id == "map"
                    assert 0 <= p.pose.position.x <= 13 and 0 <= p.pose.position.y <= 13
                    poses += 1
            assert clock == sorted(clock) and clock[-1] > clock[0]
            # --live-speed 1: a message cannot arrive before its simulated time has passed
            # (unpaced, this search runs several times faster than real time)
            assert wall[-1] - t_live >= 0.95 * clock[-1] * 1e-9 >= 3.5
    finally:
        proc.terminate()
        proc.wait(timeout=60)
