"""Recording benchmark (issue 18): overhead of ``run --record``, bag size, ``evaluate`` time.

Run: ``.venv/bin/python benchmarks/bench_record.py [--quick] [--write]``.

(a) Overhead: the same episode (paper-13m-3r-v1, continuous mode so it runs its whole
    ``--max-time``) with and without the :class:`~teamsearch.record.BagRecorder` observer,
    alternating, wall time of the simulation (``run_recorded``) only. Target ≤ 15 %.
(b) Bag size of a 5-minute (300 s simulated) 3-robot run, on the 13 m area at 0.1 m and on a
    HouseExpo floor plan (houseexpo-1eb932-3r-v1). Target ≤ 50 MB.
(c) ``evaluate`` on a 10-minute (600 s) 3-robot bag: the library call, and the whole command
    in a fresh process (imports and numba cache loads included). Target ≤ 10 s.

``--write`` stores the markdown in ``benchmarks/results/record.md`` (temp file + rename).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _machine import machine_lines
from teamsearch.experiments.episode import resolve_scenario, run_recorded
from teamsearch.fileio import atomic_write_text
from teamsearch.record.evaluate import evaluate_bag
from teamsearch.record.recorder import Outputs, open_recorder

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "record.md"


def _record(scenario: str, max_time_s: float, bag: Path | None, seed: int = 0,
            in_process: bool = False) -> tuple[float, float, int, dict[str, Any]]:
    """Wall and CPU seconds of the simulation (and of closing the bag; CPU of this process
    and of the bag writer's child process), messages written (0 without a bag) and the
    run's summary."""
    spec = resolve_scenario(scenario, None, max_time_s, None, None, "continuous")
    rec = None if bag is None else open_recorder(
        Outputs(bag_dir=bag), spec, planner="hierarchical", seed=seed, in_process=in_process)
    t0, cpu0 = time.perf_counter(), time.process_time() + _children_cpu_s()
    result = run_recorded(spec, "hierarchical", seed,
                          on_step=None if rec is None else rec.observe)
    if rec is not None:
        rec.close(result.end_reason, result.sim_time_s)
    wall = time.perf_counter() - t0
    cpu = time.process_time() + _children_cpu_s() - cpu0
    return wall, cpu, 0 if rec is None else rec.messages, result.to_summary()


def _children_cpu_s() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _size_mb(bag: Path) -> float:
    return sum(f.stat().st_size for f in bag.iterdir()) / 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs, fewer repeats")
    ap.add_argument("--write", action="store_true", help="write benchmarks/results/record.md")
    args = ap.parse_args()
    lines = ["## Recording (issue 18) — `benchmarks/bench_record.py`", "", *machine_lines(), ""]

    def say(text: str = "") -> None:
        print(text, flush=True)
        lines.append(text)

    tmp = Path(tempfile.mkdtemp(prefix="bench-record-"))
    repeats, overhead_s = (2, 30.0) if args.quick else (3, 60.0)
    _record("paper-13m-3r-v1", 5.0, None)  # warm up: kernels, region cache
    plain: list[tuple[float, float]] = []
    recorded: list[tuple[float, float]] = []
    inproc: list[tuple[float, float]] = []
    msgs = 0
    for k in range(repeats):
        plain.append(_record("paper-13m-3r-v1", overhead_s, None)[:2])
        wall, cpu, msgs, _ = _record("paper-13m-3r-v1", overhead_s, tmp / f"over{k}")
        recorded.append((wall, cpu))
        inproc.append(_record("paper-13m-3r-v1", overhead_s, tmp / f"in{k}",
                              in_process=True)[:2])
    say(f"### (a) overhead: paper-13m-3r-v1, {overhead_s:.0f} s simulated, {repeats} triples")
    say("")
    say("| sink | wall (median) | wall overhead (median of pairs with the plain run) | "
        "CPU (median) | CPU overhead (median of pairs) | messages |")
    say("|---|---|---|---|---|---|")
    say(f"| none | {statistics.median(w for w, _ in plain):.2f} s | - | "
        f"{statistics.median(c for _, c in plain):.2f} s | - | 0 |")

    def over(runs: list[tuple[float, float]], i: int) -> str:
        ratios = [r[i] / p[i] for r, p in zip(runs, plain)]
        return (f"{100 * (statistics.median(ratios) - 1):+.1f} % (pairs: "
                f"{', '.join(f'{100 * (r - 1):+.0f} %' for r in ratios)})")

    for label, runs in (("child process (what --record uses)", recorded),
                        ("in-process", inproc)):
        say(f"| {label} | {statistics.median(w for w, _ in runs):.2f} s | {over(runs, 0)} | "
            f"{statistics.median(c for _, c in runs):.2f} s | {over(runs, 1)} | {msgs} |")
    say("(CPU: this process plus the bag writer's child; the wall times on the shared 2-core "
        "machine hold other jobs' slices)")
    say("")
    size_s = 120.0 if args.quick else 300.0
    say(f"### (b) bag size, {size_s:.0f} s simulated, 3 robots")
    say("")
    say("| scenario | map | wall | bag size | messages |")
    say("|---|---|---|---|---|")
    for scenario in ("paper-13m-3r-v1", "houseexpo-1eb932-3r-v1"):
        bag = tmp / f"size-{scenario}"
        wall, _, n, _ = _record(scenario, size_s, bag)
        spec = resolve_scenario(scenario, None, None, None, None, None)
        f = spec.true_map.frame
        say(f"| {scenario} | {f.cols}×{f.rows} at {f.resolution_m} m | {wall:.1f} s | "
            f"{_size_mb(bag):.2f} MB | {n} |")
    say("")
    eval_s = 240.0 if args.quick else 600.0
    bag = tmp / "eval"
    run = _record("paper-13m-3r-v1", eval_s, bag)[3]
    t0, cpu0 = time.perf_counter(), time.process_time()
    ev = evaluate_bag(bag)
    call_s, call_cpu = time.perf_counter() - t0, time.process_time() - cpu0
    t0, child0 = time.perf_counter(), _children_cpu_s()
    subprocess.run([sys.executable, "-m", "teamsearch", "evaluate", str(bag), "--out",
                    str(tmp / "eval-out")], check=True, capture_output=True)
    cli_s, cli_cpu = time.perf_counter() - t0, _children_cpu_s() - child0
    poses = sum(ev.summary["evaluate"]["poses"].values())
    say(f"### (c) evaluate, paper-13m-3r-v1, {eval_s:.0f} s simulated, 3 robots")
    say("")
    say("| bag size | poses | evaluate_bag() wall (CPU) | `teamsearch evaluate` (fresh process, "
        "figures) wall (CPU) |")
    say("|---|---|---|---|")
    say(f"| {_size_mb(bag):.2f} MB | {poses} | {call_s:.2f} s ({call_cpu:.2f} s) | "
        f"{cli_s:.2f} s ({cli_cpu:.2f} s) |")
    say("(wall times on the shared 2-core machine hold other jobs' slices: the CPU time is "
        "this process's own work)")
    say("")
    say("### (d) evaluate reproduces the run's summary.json (the same 600 s bag)")
    say("")
    say("| key | run | evaluate | difference |")
    say("|---|---|---|---|")
    for key in ("final_coverage", "time_to_95_coverage_s", "time_to_find_s", "sim_time_s"):
        a, b = run.get(key), ev.summary.get(key)
        diff = "-" if a is None or b is None else f"{b - a:+.4g}"
        say(f"| {key} | {a} | {b} | {diff} |")
    dt = run["sim_time_s"] / max(1, run["steps"])
    say(f"(one step = {dt:.3g} s; targets: coverage within 0.01, times within one step)")
    if args.write:
        atomic_write_text(RESULTS, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
