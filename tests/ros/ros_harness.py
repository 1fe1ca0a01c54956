"""Runs a set of processes inside the private network namespace the ROS tests create.

Usage (from a test): ``unshare -n -- python tests/ros/ros_harness.py SPEC.json``. The harness
brings the loopback interface up, pins ROS discovery to localhost and a given domain id, starts
each process of the spec, applies the spec's kills, waits for the processes marked ``wait`` to
exit (or the timeout), stops the rest (SIGINT, then SIGKILL) and prints ONE JSON document on
stdout::

    {"ok": true, "wall_s": 31.2, "procs": {"sim": {"rc": 0, "stdout": [...],
     "stdout_wall_s": [...], "stderr": "...", "killed_at_wall_s": null}, ...}}

(``stdout_wall_s``: when each stdout line was read, wall seconds since the start.)

Spec: ``{"domain_id": 17, "timeout_s": 90, "procs": [{"name": "sim", "argv": [...],
"wait": true, "kill": {"signal": 9, "when": {"proc": "sim", "regex": "..."}}}]}``; a kill
fires once, when a stdout line of ``when.proc`` matches ``when.regex`` (a ``when`` with
``after_s`` fires that many wall seconds after start). ``kill`` may also be a list (say SIGSTOP
then SIGCONT): its signals fire in order, each once. A process with ``"start": {"when":
...}`` is started only when that condition holds.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

LOCALHOST_ENV = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


@dataclass
class _Proc:
    name: str
    argv: list[str]
    env: dict[str, str]
    wait: bool
    kills: list[dict[str, Any]]
    start_when: dict[str, Any] | None
    popen: subprocess.Popen[str] | None = None
    started_at_wall_s: float | None = None
    stdout: list[str] = field(default_factory=list)
    stdout_wall_s: list[float] = field(default_factory=list)
    stderr: list[str] = field(default_factory=list)
    killed_at_wall_s: float | None = None
    signals: list[tuple[int, float]] = field(default_factory=list)

    def start(self, now: float, t0: float) -> None:
        self.popen = subprocess.Popen(
            self.argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env=self.env, start_new_session=True,
        )
        self.started_at_wall_s = now
        for stream, sink, times in ((self.popen.stdout, self.stdout, self.stdout_wall_s),
                                    (self.popen.stderr, self.stderr, None)):
            threading.Thread(target=_pump, args=(stream, sink, times, t0), daemon=True).start()

    def running(self) -> bool:
        return self.popen is not None and self.popen.poll() is None


def _pump(stream: Any, sink: list[str], times: list[float] | None, t0: float) -> None:
    for line in iter(stream.readline, ""):
        if times is not None:
            times.append(time.monotonic() - t0)  # before the line: a reader sees both
        sink.append(line.rstrip("\n"))
    stream.close()


def ros_env(domain_id: int, base: dict[str, str] | None = None) -> dict[str, str]:
    """The environment for a ROS process confined to localhost on ``domain_id``."""
    env = dict(os.environ if base is None else base)
    env.update(LOCALHOST_ENV)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    if env.get("ROS_DISTRO", "") == "humble":  # Humble predates ROS_AUTOMATIC_DISCOVERY_RANGE
        env["ROS_LOCALHOST_ONLY"] = "1"
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env


def _loopback_up() -> None:
    subprocess.run(["ip", "link", "set", "lo", "up"], check=True)


def _fired(when: dict[str, Any], now: float, by_name: dict[str, _Proc]) -> bool:
    if "after_s" in when:
        return now >= float(when["after_s"])
    lines = by_name[when["proc"]].stdout
    return any(re.search(when["regex"], line) for line in list(lines))


def run(spec: dict[str, Any]) -> dict[str, Any]:
    """Run the spec (see the module docstring) and return the result document."""
    _loopback_up()
    env = ros_env(int(spec["domain_id"]))
    t0 = time.monotonic()
    procs: list[_Proc] = []
    for p in spec["procs"]:
        kills = p.get("kill", [])
        procs.append(_Proc(
            p["name"], list(p["argv"]), {**env, **p.get("env", {})}, bool(p.get("wait", False)),
            [kills] if isinstance(kills, dict) else list(kills), p.get("start"),
        ))
    by_name = {p.name: p for p in procs}
    for p in procs:
        if p.start_when is None:
            p.start(0.0, t0)
    timeout_s = float(spec.get("timeout_s", 120.0))
    timed_out = False
    while True:
        now = time.monotonic() - t0
        for p in procs:
            start = p.start_when
            if p.popen is None and start is not None and _fired(start["when"], now, by_name):
                p.start(now, t0)
            if not p.kills or not p.running() or not _fired(p.kills[0]["when"], now, by_name):
                continue
            assert p.popen is not None
            sig = int(p.kills.pop(0).get("signal", signal.SIGKILL))  # in order, each once
            p.popen.send_signal(sig)
            p.signals.append((sig, now))
            if sig == signal.SIGKILL:
                p.killed_at_wall_s = now
        if all(p.popen is not None and p.popen.poll() is not None for p in procs if p.wait):
            break
        if now > timeout_s:
            timed_out = True
            break
        time.sleep(0.05)
    for p in procs:
        if p.running():
            assert p.popen is not None
            p.popen.send_signal(signal.SIGCONT)  # a stopped process must be able to exit
            p.popen.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 5.0
    for p in procs:
        if p.popen is None:
            continue
        try:
            p.popen.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.popen.kill()
            p.popen.wait()
    time.sleep(0.1)  # let the pump threads drain
    return {
        "ok": not timed_out,
        "wall_s": time.monotonic() - t0,
        "procs": {
            p.name: {
                "rc": None if p.popen is None else p.popen.returncode,
                "stdout": p.stdout,
                "stdout_wall_s": p.stdout_wall_s,
                "stderr": "\n".join(p.stderr[-400:]),
                "started_at_wall_s": p.started_at_wall_s,
                "killed_at_wall_s": p.killed_at_wall_s,
                "signals": p.signals,
            }
            for p in procs
        },
    }


def main(argv: list[str]) -> int:
    """Entry point: ``ros_harness.py SPEC.json``; prints the result JSON."""
    with open(argv[1], encoding="utf-8") as fh:
        spec = json.load(fh)
    print(json.dumps(run(spec)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
