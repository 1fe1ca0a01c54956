"""Late-joiner discovery time against discovery traffic, for a few Fast DDS profiles.

Run: ``.venv/bin/python benchmarks/bench_discovery.py [--trials N]`` (root: it re-runs itself
inside a private network namespace, ``unshare -n``, loopback only, with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``). Writes ``benchmarks/results/ros-discovery.md``.

Every process here starts its node through :func:`teamsearch.ros.runtime.run_nodes`, the path
of ``teamsearch ros serve|agent|sim``, so the "shipped profile" setting is the package's own
(nothing set: ``run_nodes`` points Fast DDS at it); the other settings set
``FASTDDS_DEFAULT_PROFILES_FILE`` to a profile of their own (the user's own wins) or
``TEAMSEARCH_DDS_PROFILE=0`` (Fast DDS's defaults).

1. Late join: an *established* process (a node up for several seconds, like a running
   server) publishes on one topic and subscribes to another; a *joiner* process (a robot
   joining the team) does the reverse. Two times per trial, both from the moment the joiner
   starts creating its participant (just before ``rclpy.init``; the interpreter and imports
   are not counted): until the established node receives the joiner's first message
   ("server sees the new robot"), and until the joiner receives the established node's first
   message ("new robot hears the team"). Both publish every 20 ms, reliable, volatile.
2. Traffic: three idle participants (one publisher and one subscription each, nothing
   published), 8 s after the last one is up; bytes and packets sent on loopback over a fixed
   window (``/proc/net/dev`` in the namespace, ``lo`` transmit counters: every packet once).
   That is the periodic discovery traffic: participant announcements (with
   ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` each goes as one datagram to each of 32 local
   participant ports, and the kernel answers those nobody listens on with an ICMP
   port-unreachable, also counted) and the builtin endpoints' heartbeats.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "ros-discovery.md"
NETNS_FLAG = "TEAMSEARCH_BENCH_NETNS"
TARGET_S = 2.0
OLD_TOPIC = "/bench/discovery_established"
NEW_TOPIC = "/bench/discovery_joiner"
PUBLISH_PERIOD_S = 0.02
TRIAL_TIMEOUT_S = 15.0
ESTABLISHED_WARMUP_S = 4.0  # past the established participant's initial announcements
TRAFFIC_PARTICIPANTS = 3
TRAFFIC_SETTLE_S = 8.0  # after the last idle participant is up: discovery has settled
TRAFFIC_WINDOW_S = 12.0


@dataclass(frozen=True)
class Setting:
    """One discovery configuration: a label and the profile values (None: not written)."""

    label: str
    announce_s: float | None  # leaseAnnouncement
    initial_count: int | None = None
    initial_period_s: float | None = None
    lease_s: float | None = None
    shipped: bool = False  # the package's own profile, applied by run_nodes
    defaults: bool = False  # no profile at all: Fast DDS's defaults


SETTINGS = [
    Setting("Fast DDS defaults (no profile): announce 3 s, initial 5 x 0.1 s", None,
            defaults=True),
    Setting("announce 3 s, initial 20 x 0.1 s", 3.0, 20, 0.1, 20.0),
    Setting("announce 2 s", 2.0, 5, 0.1, 10.0),
    Setting("shipped profile: announce 1 s, initial 5 x 0.1 s, lease 10 s", None, shipped=True),
    Setting("announce 0.5 s", 0.5, 5, 0.1, 10.0),
]


def _duration_xml(tag: str, seconds: float) -> str:
    sec = int(seconds)
    nanosec = round((seconds - sec) * 1e9)
    return f"<{tag}><sec>{sec}</sec><nanosec>{nanosec}</nanosec></{tag}>"


def profile_xml(s: Setting) -> str:
    """A Fast DDS XML file with one default participant profile holding ``s``'s values."""
    parts = []
    if s.announce_s is not None:
        parts.append(_duration_xml("leaseAnnouncement", s.announce_s))
    if s.lease_s is not None:
        parts.append(_duration_xml("leaseDuration", s.lease_s))
    if s.initial_count is not None and s.initial_period_s is not None:
        parts.append(f"<initialAnnouncements><count>{s.initial_count}</count>"
                     f"{_duration_xml('period', s.initial_period_s)}</initialAnnouncements>")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<dds xmlns="http://www.eprosima.com">'
            '<profiles><participant profile_name="bench" is_default_profile="true"><rtps>'
            f"<builtin><discovery_config>{''.join(parts)}</discovery_config></builtin>"
            "</rtps></participant></profiles></dds>\n")


def setting_env(s: Setting, tmp: Path, index: int) -> dict[str, str]:
    """The environment of every process of one setting."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE",
                        "TEAMSEARCH_DDS_PROFILE")}
    env["PYTHONUNBUFFERED"] = "1"
    if s.defaults:
        env["TEAMSEARCH_DDS_PROFILE"] = "0"
    elif not s.shipped:
        path = tmp / f"profile-{index}.xml"
        path.write_text(profile_xml(s), encoding="utf-8")
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(path)
    return env


# --- the processes ------------------------------------------------------------------------


def role_established(duration_s: float) -> int:
    """Publish ``OLD_TOPIC`` (with the joiners heard so far); print when a joiner is heard."""
    from std_msgs.msg import Header

    from teamsearch.ros.runtime import make_node, run_nodes, stream_qos, wall_timer

    heard: dict[str, float] = {}
    end = time.monotonic() + duration_s

    def build(context: Any) -> list[Any]:
        node = make_node("bench_established", use_sim_time=False, context=context)
        pub = node.create_publisher(Header, OLD_TOPIC, stream_qos(10))

        def on_joiner(msg: Header) -> None:
            joiner, t0 = msg.frame_id.split()
            if joiner not in heard:
                heard[joiner] = time.monotonic() - float(t0)
                print(json.dumps({"heard": joiner, "s": heard[joiner]}), flush=True)

        node.create_subscription(Header, NEW_TOPIC, on_joiner, stream_qos(10))
        wall_timer(node, PUBLISH_PERIOD_S,
                   lambda: pub.publish(Header(frame_id=" ".join(["ok", *heard]))))
        return [node]

    run_nodes(build, should_stop=lambda: time.monotonic() > end)
    return 0


def role_joiner(name: str) -> int:
    """Join; print how long until each side heard the other."""
    from std_msgs.msg import Header

    from teamsearch.ros.runtime import make_node, run_nodes, stream_qos, wall_timer

    state: dict[str, float] = {}
    t0 = time.monotonic()

    def build(context: Any) -> list[Any]:
        node = make_node(f"bench_{name}", use_sim_time=False, context=context)
        pub = node.create_publisher(Header, NEW_TOPIC, stream_qos(10))

        def on_established(msg: Header) -> None:
            state.setdefault("heard_s", time.monotonic() - t0)
            if name in msg.frame_id.split():
                state["acked"] = 1.0

        node.create_subscription(Header, OLD_TOPIC, on_established, stream_qos(10))
        wall_timer(node, PUBLISH_PERIOD_S, lambda: pub.publish(Header(frame_id=f"{name} {t0}")))
        state["init_s"] = time.monotonic() - t0
        return [node]

    run_nodes(build, should_stop=lambda: "acked" in state
              or time.monotonic() - t0 > TRIAL_TIMEOUT_S)
    print(json.dumps({"joiner": name, **state}), flush=True)
    return 0


def role_idle(duration_s: float, index: int) -> int:
    """A participant with one publisher and one subscription that sends nothing."""
    from std_msgs.msg import Header

    from teamsearch.ros.runtime import make_node, run_nodes, stream_qos

    end = time.monotonic() + duration_s

    def build(context: Any) -> list[Any]:
        node = make_node(f"bench_idle_{index}", use_sim_time=False, context=context)
        node.create_publisher(Header, OLD_TOPIC, stream_qos(10))
        node.create_subscription(Header, NEW_TOPIC, lambda msg: None, stream_qos(10))
        print("ready", flush=True)
        return [node]

    run_nodes(build, should_stop=lambda: time.monotonic() > end)
    return 0


# --- the measurements ---------------------------------------------------------------------


def _me(*args: str) -> list[str]:
    return [sys.executable, str(Path(__file__).resolve()), "--role", *args]


def late_join(env: dict[str, str], trials: int) -> dict[str, list[float]]:
    """``trials`` joiners, one after the other, against one established process."""
    duration = ESTABLISHED_WARMUP_S + trials * (TRIAL_TIMEOUT_S + 5.0)
    est = subprocess.Popen(_me("established", str(duration)), env=env, text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    time.sleep(ESTABLISHED_WARMUP_S)
    joined: list[dict[str, Any]] = []
    for i in range(trials):
        out = subprocess.run(_me("joiner", f"joiner{i}"), env=env, text=True,
                             capture_output=True, timeout=TRIAL_TIMEOUT_S + 30, check=False)
        docs = [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]
        joined.append(docs[-1] if docs else {"joiner": f"joiner{i}"})
        time.sleep(0.5)
    est.terminate()
    text, _ = est.communicate(timeout=20)
    heard = {}
    for line in text.splitlines():
        if line.startswith("{"):
            doc = json.loads(line)
            heard[doc["heard"]] = float(doc["s"])
    return {
        "server_sees_joiner_s": [heard.get(j["joiner"], float("nan")) for j in joined],
        "joiner_hears_server_s": [float(j.get("heard_s", float("nan"))) for j in joined],
        "init_s": [float(j.get("init_s", float("nan"))) for j in joined],
    }


def _lo_tx() -> tuple[int, int]:
    """(bytes, packets) transmitted on ``lo`` so far, from /proc/net/dev."""
    for line in Path("/proc/net/dev").read_text().splitlines():
        name, _, rest = line.partition(":")
        if name.strip() == "lo":
            fields = rest.split()
            return int(fields[8]), int(fields[9])
    raise RuntimeError("no lo in /proc/net/dev")


def traffic(env: dict[str, str]) -> dict[str, float]:
    """Loopback bytes and packets per second of idle participants once discovery settled."""
    duration = 60.0 + TRAFFIC_SETTLE_S + TRAFFIC_WINDOW_S
    procs = [subprocess.Popen(_me("idle", str(duration), str(i)), env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
             for i in range(TRAFFIC_PARTICIPANTS)]
    for p in procs:  # wait until every participant exists (imports take seconds under load)
        assert p.stdout is not None
        p.stdout.readline()
    time.sleep(TRAFFIC_SETTLE_S)
    b0, p0 = _lo_tx()
    t0 = time.monotonic()
    time.sleep(TRAFFIC_WINDOW_S)
    b1, p1 = _lo_tx()
    dt = time.monotonic() - t0
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
    return {"bytes_per_s": (b1 - b0) / dt, "packets_per_s": (p1 - p0) / dt}


def _stats(values: list[float]) -> tuple[float, float, int]:
    """Median, max and how many trials saw nothing (NaN) within the timeout."""
    a = np.asarray(values, dtype=float)
    ok = a[np.isfinite(a)]
    if ok.size == 0:
        return float("nan"), float("nan"), int(a.size)
    return float(np.median(ok)), float(np.max(ok)), int(a.size - ok.size)


READING = (
    "Reading. Captured on the loopback, a joiner's first announcement is answered by the "
    "established participant at once, but the joiner does not act on that answer; it learns "
    "about the established participant from that one's next periodic announcement "
    "(`leaseAnnouncement`), so a late joiner waits up to one announcement period plus its own "
    "start. More initial announcements do not help (the established participant answers only "
    "the first); a shorter period does, for proportionally more periodic traffic. The shipped "
    "profile (`src/teamsearch/data/ros/fastdds_discovery.xml`) announces every 1 s: the "
    "largest period whose worst case stays well under 2 s on this loaded machine (2 s met "
    "the target here with little margin; 0.5 s was no faster, the start of the joiner and the "
    "load dominate). The traffic is loopback with `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`: "
    "every announcement is one 614-byte datagram to each of 32 local participant ports, and "
    "the kernel answers the unused ports with ICMP port-unreachable packets, about half of the "
    "packets counted. What counts is the period of the participant already running: by the "
    "same mechanism (not measured separately) a joiner meets a plain rclpy node on Fast DDS's "
    "defaults up to 3 s late."
)


def report(trials: int) -> str:
    """Run every setting and format the section."""
    from bench_ros import machine_lines

    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-discovery-") as tmp:
        for i, s in enumerate(SETTINGS):
            env = setting_env(s, Path(tmp), i)
            print(f"== {s.label}", file=sys.stderr, flush=True)
            joins = late_join(env, trials)
            rows.append((s, joins, traffic(env)))
    base = next(t for s, _, t in rows if s.defaults)
    lines = [
        "## ROS 2 discovery: late joiners vs discovery traffic", "",
        f"`.venv/bin/python benchmarks/bench_discovery.py --trials {trials}` "
        f"({time.strftime('%Y-%m-%d')}; inside `unshare -n`, loopback only, "
        "`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`; the 2 cores were shared with other "
        "engineers' jobs).", "", *machine_lines(), "",
        f"Late join: {trials} joiner processes one after the other against a node up for "
        f"{ESTABLISHED_WARMUP_S:.0f} s or more; times from the joiner starting its "
        "participant (`rclpy.init`, imports not counted) to the first message each way. "
        f"Traffic: {TRAFFIC_PARTICIPANTS} idle participants after discovery settled, loopback "
        f"bytes and packets sent per second over {TRAFFIC_WINDOW_S:.0f} s.", "",
        "| setting | server sees joiner median / max s | joiner hears server median / max s "
        "| of which participant start median s | missed | discovery traffic kB/s | packets/s "
        "| traffic vs defaults | max < 2 s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s, joins, t in rows:
        smed, smax, smiss = _stats(joins["server_sees_joiner_s"])
        jmed, jmax, jmiss = _stats(joins["joiner_hears_server_s"])
        imed, _, _ = _stats(joins["init_s"])
        worst = max(smax, jmax)
        met = "yes" if worst < TARGET_S and smiss + jmiss == 0 else "no"
        lines.append(
            f"| {s.label} | {smed:.2f} / {smax:.2f} | {jmed:.2f} / {jmax:.2f} | {imed:.2f} | "
            f"{smiss + jmiss} | {t['bytes_per_s'] / 1e3:.1f} | {t['packets_per_s']:.0f} | "
            f"{t['bytes_per_s'] / base['bytes_per_s']:.2f}x | {met} |")
    lines += ["", "Raw per-trial seconds (server sees joiner; joiner hears server):", ""]
    for s, joins, _ in rows:
        sv = ", ".join(f"{v:.2f}" for v in joins["server_sees_joiner_s"])
        jv = ", ".join(f"{v:.2f}" for v in joins["joiner_hears_server_s"])
        lines.append(f"- {s.label}: [{sv}]; [{jv}]")
    lines += ["", READING]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print the figures and write benchmarks/results/ros-discovery.md."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--role", nargs="+", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.role is not None:
        role, *rest = args.role
        if role == "established":
            return role_established(float(rest[0]))
        if role == "joiner":
            return role_joiner(rest[0])
        return role_idle(float(rest[0]), int(rest[1]))
    from bench_ros import write_report

    if os.environ.get(NETNS_FLAG) != "1" and (not hasattr(os, "geteuid") or os.geteuid() != 0):
        print("bench_discovery needs root for `unshare -n` (a private loopback-only network: "
              "the traffic figures count every packet on it)", file=sys.stderr)
        return 2
    return write_report(RESULTS, lambda: report(args.trials))


if __name__ == "__main__":
    sys.exit(main())
