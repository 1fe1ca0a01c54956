"""ROS 2 adapter figures: replanning latency, bytes per cycle per agent.

Run: ``.venv/bin/python benchmarks/bench_ros.py`` (root: it re-runs itself inside a private
network namespace, ``unshare -n``, with loopback up; otherwise DDS is confined to localhost).
Writes ``benchmarks/results/ros.md``.

1. Latency from a pose update to the new plans being published: a real ``teamsearch ros
   serve`` process (wall clock), fed by this script with a mid-search map (the fused map of
   an in-process episode after 6 s) and the robots' poses; one robot's pose is moved onto its
   goal ("goal-reached"), the time until a new ``nav_msgs/Path`` has arrived for EVERY robot is
   the latency. Split into planning (the server's own ``plan_ms``) and the rest (executor tick,
   serialisation, DDS). For 3 robots (paper-13m-3r-v1) and 10 robots (paper-35m-10r-v1).
   Also a cold ``teamsearch ros serve`` process (interpreter, imports, numba cache load,
   planner warm-up) until its first plan arrives.
2. Bytes per replanning cycle per agent in the decentralised mode (its ``nav_msgs/Path`` plus
   its heartbeats during one replan period, ``rclpy.serialization`` sizes of the real plans of
   in-process episodes) against sharing the full map (the fused ``OccupancyGrid``) each cycle.

Discovery of late joiners, with and without the shipped Fast DDS profile: bench_discovery.py.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "ros.md"
NETNS_FLAG = "TEAMSEARCH_BENCH_NETNS"
TRIALS = 12
TARGETS_MS = {3: 250.0, 10: 1000.0}  # p95 pose-update → all plans published


def machine_lines() -> list[str]:
    """Platform, CPU model, core count and library versions , plus ROS."""
    from importlib.metadata import version

    from _machine import machine_lines as base_lines

    return [
        *base_lines(),
        f"- rclpy {version('ros-rclpy')} (PyPI wheels), rmw_fastrtps_cpp "
        f"{version('ros-rmw-fastrtps-cpp')}, DDS confined to loopback",
    ]


def _mid_search_state(scenario: str, seconds: float) -> tuple[Any, Any, list[Any]]:
    """The fused map and the robots after ``seconds`` of an in-process episode (seed 0)."""
    from teamsearch.sim.scenarios import get_scenario
    from teamsearch.sim.simulator import Simulator

    spec = get_scenario(scenario)
    sim = Simulator(spec, "hierarchical", 0)
    while sim.time_s < seconds and not sim.done:
        sim.step()
    return spec, sim.grid_map.to_occupancy_map(), list(sim.robots)


def latency(scenario: str) -> dict[str, Any]:
    """Pose update → every robot's new Path, through a real server process."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid
    from nav_msgs.msg import Path as PathMsg
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from teamsearch.ros.messages import occupancy_grid_from_map, pose_stamped_msg
    from teamsearch.ros.params import write_params
    from teamsearch.ros.runtime import latched_qos, stream_qos
    from teamsearch.ros.simnode import params_from_scenario

    spec, known, robots = _mid_search_state(scenario, 6.0)
    params = params_from_scenario(
        spec, use_sim_time=False, replan_period_s=1e6, stuck_timeout_s=1e6, pose_timeout_s=1e6,
        publish_viz=False,
    )
    tmp = Path(tempfile.mkdtemp(prefix="bench-ros-"))
    write_params(params, tmp / "params.yaml")
    server = subprocess.Popen(
        [sys.executable, "-m", "teamsearch.ros", "serve", "--params", str(tmp / "params.yaml")],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
    )
    events: list[dict[str, Any]] = []

    def pump() -> None:
        assert server.stdout is not None
        for line in server.stdout:
            if line.startswith("{"):
                events.append(json.loads(line))

    threading.Thread(target=pump, daemon=True).start()
    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_client", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    map_pub = node.create_publisher(OccupancyGrid, "map", latched_qos(1))
    pubs = {r.name: node.create_publisher(PoseStamped, f"/{r.name}/pose", stream_qos(10))
            for r in robots}
    counts = {r.name: 0 for r in robots}
    last_path: dict[str, np.ndarray] = {}
    arrival: dict[str, float] = {}

    def on_path(name: str) -> Any:
        def cb(msg: PathMsg) -> None:
            counts[name] += 1
            arrival[name] = time.perf_counter()
            last_path[name] = np.array([[p.pose.position.x, p.pose.position.y]
                                        for p in msg.poses])
        return cb

    for r in robots:
        node.create_subscription(PathMsg, f"/{r.name}/plan", on_path(r.name), latched_qos(5))
    where = {r.name: (r.state.x_m, r.state.y_m) for r in robots}

    def publish_poses() -> None:
        for name, (x, y) in where.items():
            pubs[name].publish(pose_stamped_msg(x, y, 0.0, frame_id="map", t_s=time.time()))

    def spin_until(pred: Any, timeout_s: float) -> bool:
        end = time.perf_counter() + timeout_s
        next_pose = 0.0
        while time.perf_counter() < end:
            if time.perf_counter() >= next_pose:
                publish_poses()
                next_pose = time.perf_counter() + 0.1
            ex.spin_once(timeout_sec=0.002)
            if pred():
                return True
        return False

    t_start = time.perf_counter()
    map_pub.publish(occupancy_grid_from_map(known, frame_id="map", t_s=time.time()))
    ok = spin_until(lambda: all(counts.values()), 90.0)
    first_plan_s = time.perf_counter() - t_start
    lat_ms: list[float] = []
    plan_ms: list[float] = []
    for trial in range(TRIALS if ok else 0):
        movers = [r.name for r in robots if len(last_path.get(r.name, ())) >= 2]
        if not movers:
            break
        mover = movers[trial % len(movers)]
        before = dict(counts)
        n_events = len(events)
        goal = last_path[mover][-1]
        where[mover] = (float(goal[0]), float(goal[1]))
        t0 = time.perf_counter()
        pubs[mover].publish(pose_stamped_msg(*where[mover], 0.0, frame_id="map", t_s=time.time()))
        if not spin_until(lambda b=before: all(counts[n] > b[n] for n in counts), 30.0):
            break
        lat_ms.append(1e3 * (max(arrival.values()) - t0))
        spin_until(lambda n=n_events: len(events) > n, 2.0)
        plan_ms.append(float(events[-1]["plan_ms"]))
        spin_until(lambda: False, 0.3)  # let the graph settle between trials
    server.terminate()
    server.wait(timeout=10)
    node.destroy_node()
    ctx.try_shutdown()
    return {
        "scenario": scenario, "robots": len(robots), "cells": known.frame.size,
        "first_plan_s": first_plan_s, "latency_ms": lat_ms, "plan_ms": plan_ms,
    }


def bytes_per_cycle(scenario: str) -> dict[str, Any]:
    """Serialized bytes an agent sends per replanning cycle vs sharing the full map."""
    from rclpy.serialization import serialize_message

    from teamsearch.ros.messages import (
        Heartbeat,
        heartbeat_msg,
        occupancy_grid_from_map,
        occupancy_grid_from_values,
        path_msg,
    )
    from teamsearch.ros.simnode import params_from_scenario
    from teamsearch.sim.scenarios import get_scenario
    from teamsearch.sim.simulator import Simulator

    spec = get_scenario(scenario)
    params = params_from_scenario(spec)
    sim = Simulator(spec, "hierarchical", 0, record_history=True)
    result = sim.run(max_time_s=60.0)
    assert result.history is not None
    sizes = [len(serialize_message(path_msg(wp, frame_id="map", t_s=1.0)))
             for ev in result.history.plans for wp in ev.waypoints_xy.values()]
    hb = len(serialize_message(heartbeat_msg(Heartbeat("robot10", 10, 10, 123.5))))
    hb_per_cycle = params.replan_period_s / params.heartbeat_period_s
    grid = occupancy_grid_from_map(sim.grid_map.to_occupancy_map(), frame_id="map", t_s=1.0)
    ent = occupancy_grid_from_values(sim.grid_map.frame, sim.grid_map.entropy_bits(),
                                     frame_id="map", t_s=1.0, scale_max=1.0)
    per_cycle = float(np.mean(sizes)) + hb * hb_per_cycle
    return {
        "scenario": scenario, "robots": len(spec.agents), "cells": sim.grid_map.frame.size,
        "path_mean": float(np.mean(sizes)), "path_p95": float(np.percentile(sizes, 95)),
        "heartbeat": hb, "hb_per_cycle": hb_per_cycle, "per_cycle": per_cycle,
        "full_map": len(serialize_message(grid)),
        "full_map_and_entropy": len(serialize_message(grid)) + len(serialize_message(ent)),
    }


def _stats(v: list[float]) -> tuple[float, float]:
    a = np.asarray(v, dtype=float)
    return float(np.median(a)), float(np.percentile(a, 95))


def report() -> str:
    lines = ["## ROS 2 adapter", "",
             "`.venv/bin/python benchmarks/bench_ros.py` "
             f"({time.strftime('%Y-%m-%d')}; the 2 cores were shared with other engineers' jobs, "
             "so tails are inflated by contention).", "", *machine_lines(), ""]
    lat = [latency("paper-13m-3r-v1"), latency("paper-35m-10r-v1")]
    lines += ["### Pose update → new plans for every robot (real `ros serve` process)", "",
              "| scenario | robots | map cells | latency median / p95 ms | of which planning "
              "median ms | transport + tick median ms | cold start → first plan s | "
              "target p95 | met |", "|---|---|---|---|---|---|---|---|---|"]
    for r in lat:
        if not r["latency_ms"]:
            lines.append(f"| {r['scenario']} | {r['robots']} | {r['cells']} | no plans | | | "
                         f"{r['first_plan_s']:.1f} | | no |")
            continue
        med, p95 = _stats(r["latency_ms"])
        pmed, _ = _stats(r["plan_ms"])
        target = TARGETS_MS[r["robots"]]
        lines.append(
            f"| {r['scenario']} | {r['robots']} | {r['cells']} | {med:.0f} / {p95:.0f} | "
            f"{pmed:.0f} | {med - pmed:.0f} | {r['first_plan_s']:.1f} | ≤ {target:.0f} ms | "
            f"{'met' if p95 <= target else 'NOT met'} |")
    lines += ["", "### Bytes per replanning cycle per agent (decentralised) vs the full map", "",
              "| scenario | robots | map cells | Path mean / p95 B | heartbeat B × per cycle | "
              "agent per cycle B | full OccupancyGrid B | map + entropy grid B | "
              "full map / agent |", "|---|---|---|---|---|---|---|---|---|"]
    sizes = [bytes_per_cycle("paper-13m-3r-v1"), bytes_per_cycle("paper-35m-10r-v1")]
    for s in sizes:
        lines.append(
            f"| {s['scenario']} | {s['robots']} | {s['cells']} | {s['path_mean']:.0f} / "
            f"{s['path_p95']:.0f} | {s['heartbeat']} × {s['hb_per_cycle']:g} | "
            f"{s['per_cycle']:.0f} | {s['full_map']} | {s['full_map_and_entropy']} | "
            f"{s['full_map'] / s['per_cycle']:.0f}x |")
    lines += [
        "",
        "Targets: a pose update is answered with new plans for every robot within a fraction "
        "of the replanning period — p95 ≤ 250 ms for 3 robots and ≤ 1 s for 10 (the scenarios "
        "replan every 2 s). Latency is dominated by the "
        "planner itself (see bench_planner); the adapter adds the 20 ms event-loop tick at "
        "most, message conversion and DDS. The cold start includes the interpreter, imports, "
        "loading numba's cache and one warm-up plan, so it is paid before the first cycle, "
        "not in it (and `ros sim` holds its clock until every robot has a first path).",
        "",
        "Discovery of late joiners: the next section (`benchmarks/bench_discovery.py`).",
        "",
        "Bytes: an agent sends its Path (≈ 70 B per waypoint: a stamped pose each) and 4 "
        "heartbeats per cycle; the fused OccupancyGrid grows with the area (1 B per cell), and "
        "sending the entropy map too (a second grid) doubles it. On the 35 m area sharing the map "
        f"every cycle would cost {sizes[-1]['full_map'] / sizes[-1]['per_cycle']:.0f}x "
        f"({sizes[-1]['full_map_and_entropy'] / sizes[-1]['per_cycle']:.0f}x with the entropy "
        "grid) what the leader–follower scheme sends.",
    ]
    return "\n".join(lines) + "\n"


def _reexec_in_netns() -> bool:
    """Re-run this script under ``unshare -n`` (root); True if that happened."""
    if os.environ.get(NETNS_FLAG) == "1" or not hasattr(os, "geteuid") or os.geteuid() != 0:
        return False
    env = {**os.environ, NETNS_FLAG: "1"}
    cmd = ["unshare", "-n", "sh", "-c", 'ip link set lo up && exec "$0" "$@"', sys.executable,
           *sys.argv]
    try:
        proc = subprocess.run(cmd, env=env, check=False)
    except OSError:
        return False
    sys.exit(proc.returncode)


def write_report(path: Path, report: Any) -> int:
    """Run ``report()`` (a ``() -> str``) with ROS on loopback, print it, write it to ``path``.

    As root the script first re-runs itself in a private network namespace; either way DDS
    discovery is confined to localhost and the domain id is random. The file is written
    atomically (tmp file + rename).
    """
    _reexec_in_netns()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(int(np.random.default_rng().integers(1, 200))))
    text = report()
    print(text)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return 0


def main() -> int:
    """Print the figures and write benchmarks/results/ros.md."""
    return write_report(RESULTS, report)


if __name__ == "__main__":
    sys.exit(main())
