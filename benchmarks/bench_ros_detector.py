"""A detector at its own rate on a held-out house (issue 16, item 0): the 10-run figure.

Runs the scenario of tests/ros/test_ros_detector.py ``--runs`` times (real processes in a
private network namespace: map_server's map of HouseExpo 5c4be780, two robots following the
server's plans, alpha's camera detector reporting the target at 10 Hz on ``/alpha/detection``
while it is in alpha's square view, two listening agents) and prints per run the detections
sent, how long the target was out of alpha's view afterwards, and the worst distance of each
estimate (server, agents) from the reported position once the detection was folded in; then
how many runs kept every estimate within 1 m.

``--server-only`` leaves the agents out: with ``PYTHONPATH`` pointing at an older checkout's
``src`` (whose agents know no ``agent_estimate``) it measures the code before the change.

Usage: ``python benchmarks/bench_ros_detector.py [--runs N] [--server-only]`` (root, `unshare`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

from _cases import load_ros_case
from _machine import machine_lines

REPO = Path(__file__).resolve().parents[1]


def _test_module():
    return load_ros_case("test_ros_detector.py", "detector_case")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--server-only", action="store_true")
    args = parser.parse_args(argv)
    case = _test_module()
    agents = () if args.server_only else ("alpha", "beta")
    print("\n".join(machine_lines()))
    sources = ", ".join(("server", *agents))
    print(f"| run | detections | s out of view after | worst error (m): {sources} "
          "| found (server, agents) |")
    print("|---|---|---|---|---|")
    kept = 0
    for run in range(1, args.runs + 1):
        with tempfile.TemporaryDirectory() as tmp:
            res, report, target = case._run(Path(tmp), agents=agents)
        dets = report["detections"]
        first = dets[0][0] if dets else math.inf
        out = sum(1 for t, seen in report["in_view"] if t > first and not seen) / 10.0
        worst = []
        for source in ("server", *agents):
            late = [(x, y) for t, x, y in report["estimates"][source] if t >= first + case.SETTLE_S]
            worst.append(max((math.dist(p, target) for p in late), default=math.inf))
        found = []
        for proc in ("serve", *agents):
            events = [json.loads(x) for x in res["procs"][proc]["stdout"] if x.startswith("{")]
            found.append(any(e.get("event") == "found" for e in events))
        ok = bool(dets) and all(w <= case.TOLERANCE_M for w in worst)
        kept += ok
        print(f"| {run} | {len(dets)} | {out:.1f} | {', '.join(f'{w:.2f}' for w in worst)} "
              f"| {', '.join('yes' if f else 'no' for f in found)} |", flush=True)
    print(f"\nevery estimate within {case.TOLERANCE_M:g} m of the reported position: "
          f"{kept}/{args.runs} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
