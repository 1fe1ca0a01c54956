"""Cold start and scaling: the first run after an install, a fresh Dask worker, 1 → 2 workers.

Run: ``.venv/bin/python benchmarks/bench_coldstart.py [--episodes N]``.

(a) Install → first run. An empty numba cache (a fresh ``NUMBA_CACHE_DIR``) stands for a fresh
    install. ``teamsearch warm-up`` (what ``make`` runs after ``pip install``) is timed, then
    ``teamsearch run paper-13m-3r-v1 --no-animation`` twice: the first run after the install and
    a warm run. Each is a real subprocess, timed end to end; the first run's plan-time p95 comes
    from its ``summary.json``. Targets: first run ≤ 4× the warm run; plan p95 ≤ 200 ms.
(b) A fresh Dask worker: a ``LocalCluster`` of one worker is started (its warm-up plugin runs
    as it joins) and sent one episode; the time from submitting the episode to its result, and
    that episode's first plan time. Target: the worker plans within 5 s of its first episode.
(c) Scaling of ``teamsearch bench paper-13m-3r-v1``: ``--episodes N`` on 1 and 2 local workers
    and on a 2-worker Dask LocalCluster, end to end; efficiency = T(1) / (2 · T(2)).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import machine_lines

SCENARIO = "paper-13m-3r-v1"


def _timed(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return time.perf_counter() - t0


def cold_start(tmp: Path) -> list[str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / "numba-cache")}
    exe = [sys.executable, "-m", "teamsearch"]
    t_warm_up = _timed([*exe, "warm-up"], env)
    runs = []
    for k in range(2):
        out = tmp / f"run{k}"
        wall = _timed([*exe, "run", SCENARIO, "--no-animation", "--out", str(out)], env)
        plan = json.loads((out / "summary.json").read_text())["plan_ms"]
        runs.append((wall, plan))
    (first, plan1), (warm, plan2) = runs
    ratio = first / warm
    return [
        "### (a) Install → first run (empty numba cache, real subprocesses)",
        "",
        "| step | wall s | plan ms median / p95 / max |",
        "|---|---|---|",
        f"| `teamsearch warm-up` (install time, run by `make`) | {t_warm_up:.1f} | |",
        f"| first `teamsearch run {SCENARIO} --no-animation` | {first:.1f} "
        f"| {plan1['median']:.1f} / {plan1['p95']:.1f} / {plan1['max']:.1f} |",
        f"| warm run (same command again) | {warm:.1f} "
        f"| {plan2['median']:.1f} / {plan2['p95']:.1f} / {plan2['max']:.1f} |",
        "",
        f"first run / warm run = {ratio:.2f} (target ≤ 4: {'met' if ratio <= 4 else 'NOT met'});"
        f" first-run plan p95 {plan1['p95']:.1f} ms (target ≤ 200 ms: "
        f"{'met' if plan1['p95'] <= 200 else 'NOT met'})",
        "",
    ]


def dask_worker() -> list[str]:
    from teamsearch.experiments.bench import BenchTask, episode_seed
    from teamsearch.experiments.distributed import DaskBackend
    from teamsearch.experiments.episode import run_task

    t0 = time.perf_counter()
    backend = DaskBackend("local", workers=1)
    t_up = time.perf_counter() - t0
    try:
        task = BenchTask(SCENARIO, "hierarchical", 3, 0, episode_seed(0, 0))
        t1 = time.perf_counter()
        row = next(iter(backend.map_unordered(run_task, [task])))
        t_first = time.perf_counter() - t1
    finally:
        backend.close()
    plan_max = float(row.get("plan_ms_max", float("nan")))
    return [
        "### (b) A fresh Dask worker (LocalCluster of one worker, warm-up plugin)",
        "",
        f"cluster start + worker warm-up {t_up:.1f} s; first episode submitted → result "
        f"{t_first:.2f} s, its slowest plan {plan_max:.1f} ms (target: plans within 5 s of "
        f"its first episode: {'met' if t_first <= 5 else 'NOT met'})",
        "",
    ]


def scaling(tmp: Path, episodes: int) -> list[str]:
    exe = [sys.executable, "-m", "teamsearch", "bench", SCENARIO, "--episodes", str(episodes),
           "--no-plots"]
    env = dict(os.environ)
    rows = []
    times: dict[str, float] = {}
    for name, extra in (("1 worker", ["--workers", "1"]), ("2 workers", ["--workers", "2"]),
                        ("Dask LocalCluster, 2 workers", ["--scheduler", "local",
                                                          "--workers", "2"])):
        out = tmp / name.replace(" ", "-").replace(",", "")
        times[name] = _timed([*exe, *extra, "--out", str(out)], env)
        rows.append(f"| {name} | {episodes} | {times[name]:.1f} | {episodes / times[name]:.2f} |")
    t1 = times["1 worker"]
    eff = t1 / (2 * times["2 workers"])
    eff_dask = t1 / (2 * times["Dask LocalCluster, 2 workers"])
    return [
        f"### (c) `teamsearch bench {SCENARIO} --episodes {episodes}`, end to end",
        "",
        "| backend | episodes | wall s | episodes/s |",
        "|---|---|---|---|",
        *rows,
        "",
        f"efficiency T(1) / (2 · T(2)): local processes {eff:.2f}, Dask {eff_dask:.2f}",
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200, help="episodes for (c)")
    parser.add_argument("--skip-scaling", action="store_true")
    args = parser.parse_args(argv)
    lines = ["## Cold start and scaling", "", *machine_lines(), ""]
    with tempfile.TemporaryDirectory(prefix="teamsearch-coldstart-") as d:
        tmp = Path(d)
        lines += cold_start(tmp)
        print("\n".join(lines), flush=True)
        part = dask_worker()
        print("\n".join(part), flush=True)
        lines += part
        if not args.skip_scaling:
            part = scaling(tmp, args.episodes)
            print("\n".join(part), flush=True)
            lines += part
    return 0


if __name__ == "__main__":
    sys.exit(main())
