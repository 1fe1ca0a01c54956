"""Shortest-path benchmark: Moving AI exactness and speed against pyastar2d, side by side.

Run: ``.venv/bin/python benchmarks/bench_shortest_path.py [--quick] [--write]``.

(a) Exactness: every problem of the five ``.scen`` files in ``../shared/data/movingai`` (≈18,800;
    ``--quick``: every 10th) through :func:`teamsearch.planning.shortest_path`; prints the count
    and the max |length − optimal| (target ≤ 1e-6).
(b) Speed: on 1,000 evenly spaced problems of each of the five maps (``--quick``: 100), each
    query is run by teamsearch and by ``pyastar2d.astar_path`` (a C++ A*; weights float32 with
    inf for blocked, allow_diagonal) alternately, so both see the same machine load; mean and
    median time per query of each and the ratio of the means per map (target: teamsearch ≤
    pyastar2d on EVERY map, i.e. each ratio of means ≤ 1, while exact). pyastar2d's own error under
    the Moving AI rules is reported too: its diagonal steps cost the same as straight ones and it
    may cut corners, so its paths are measured here with the octile metric and checked for
    corner cuts.
(c) One-to-many: one :func:`shortest_paths_from` Dijkstra against separate A* queries for 32
    goals from one start (the planner's use), median over starts, as a ratio.

``--write`` also stores the markdown section in ``benchmarks/results/shortest-path.md``
(atomically: temp file + rename).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from _machine import machine_lines
from teamsearch.maps.movingai import load_movingai_grid, load_movingai_scenarios
from teamsearch.planning.paths import shortest_path, shortest_paths_from

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data" / "movingai"
RESULTS = REPO / "benchmarks" / "results" / "shortest-path.md"
SCENARIOS = [
    "dao/arena2.map.scen",
    "maze/maze512-1-0.map.scen",
    "random/random512-10-0.map.scen",
    "room/8room_000.map.scen",
    "street/Berlin_0_512.map.scen",
]
TOLERANCE = 1e-6
SQRT2 = float(np.sqrt(2.0))


def load(scen: str) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64]]:
    """Passable grid ``[y, x]``, problems ``(K, 4)`` as ``sx sy gx gy`` and optimal lengths."""
    path = DATA / scen
    grid = load_movingai_grid(path.with_suffix(""))
    problems = load_movingai_scenarios(path)
    return grid, np.hstack([problems.start_xy, problems.goal_xy]), problems.optimal_length


def octile_length_and_cuts(
    cells: NDArray[np.integer], grid: NDArray[np.bool_]
) -> tuple[float, int]:
    """Octile length of a cell sequence and how many of its diagonal steps cut a corner."""
    c = np.asarray(cells, dtype=np.int64)
    if len(c) < 2:
        return 0.0, 0
    d = np.diff(c, axis=0)
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    r0, c0 = c[:-1, 0], c[:-1, 1]
    cut = diag & ~(grid[r0 + d[:, 0], c0] & grid[r0, c0 + d[:, 1]])
    return float((~diag).sum() + SQRT2 * diag.sum()), int(cut.sum())


def timed(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[float, Any]:
    """Seconds taken by ``fn(*args, **kwargs)`` and its result."""
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return time.perf_counter() - t0, out


def run(quick: bool) -> list[str]:
    import pyastar2d

    step = 10 if quick else 1
    lines = ["## Shortest paths", "", *machine_lines(), ""]
    lines.append(f"Mode: {'quick (every 10th problem)' if quick else 'full (every problem)'}.")
    lines.append("")
    lines += [
        "| map | problems | max abs error | timed | teamsearch mean / median ms "
        "| pyastar2d mean / median ms | ratio of means | ratio of medians | pyastar2d exact "
        "| pyastar2d corner-cutting paths | pyastar2d max abs error |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    total = 0
    worst = 0.0
    ts_all: list[float] = []
    pa_all: list[float] = []
    worst_ratio = 0.0
    # Warm the numba cache before any timing.
    shortest_path(np.ones((4, 4), dtype=bool), (0, 0), (3, 3))
    for scen in SCENARIOS:
        grid, xy, optimal = load(scen)
        weights = np.where(grid, 1.0, np.inf).astype(np.float32)
        pick = np.arange(0, len(xy), step)
        n_timed = min(100 if quick else 1000, len(pick))
        timed_set = set(pick[np.linspace(0, len(pick) - 1, n_timed).astype(np.int64)].tolist())
        errors = np.empty(len(pick))
        t_ts: list[float] = []
        t_pa: list[float] = []
        pa_err: list[float] = []
        pa_cut = 0
        for k, i in enumerate(pick):
            sx, sy, gx, gy = (int(v) for v in xy[i])
            dt, path = timed(shortest_path, grid, (sy, sx), (gy, gx))
            if path is None:
                raise SystemExit(f"{scen}: problem {i} unreachable")
            errors[k] = abs(path.length - optimal[i])
            if int(i) not in timed_set:
                continue
            t_ts.append(dt)
            dt_pa, pa = timed(
                pyastar2d.astar_path, weights, (sy, sx), (gy, gx), allow_diagonal=True
            )
            t_pa.append(dt_pa)
            length, cuts = octile_length_and_cuts(np.asarray(pa), grid)
            pa_err.append(abs(length - optimal[i]))
            pa_cut += cuts > 0
        total += len(pick)
        worst = max(worst, float(errors.max()))
        name = scen.split("/")[1].removesuffix(".map.scen")
        ts_all += t_ts
        pa_all += t_pa
        mean_ts, mean_pa = np.mean(t_ts) * 1e3, np.mean(t_pa) * 1e3
        m_ts, m_pa = np.median(t_ts) * 1e3, np.median(t_pa) * 1e3
        worst_ratio = max(worst_ratio, mean_ts / mean_pa)
        exact = np.mean(np.array(pa_err) <= TOLERANCE) * 100
        lines.append(
            f"| {name} ({grid.shape[1]}x{grid.shape[0]}) | {len(pick)} | {errors.max():.1e} "
            f"| {len(t_ts)} | {mean_ts:.3f} / {m_ts:.3f} | {mean_pa:.3f} / {m_pa:.3f} "
            f"| {mean_ts / mean_pa:.2f} | {m_ts / m_pa:.2f} | {exact:.1f}% | {pa_cut} "
            f"| {max(pa_err):.2f} |"
        )
        print(lines[-1], flush=True)
    m_ts, m_pa = np.median(ts_all) * 1e3, np.median(pa_all) * 1e3
    ratio = m_ts / m_pa
    lines += [
        "",
        f"**(a) Exactness:** {total} problems, max |error| = {worst:.2e} "
        f"(target ≤ 1e-6: {'met' if worst <= TOLERANCE else 'NOT met'}).",
        "",
        f"**(b) Speed, five maps, {len(ts_all)} timed queries:** worst ratio of means per map "
        f"{worst_ratio:.2f} (target ≤ 1 on every map: "
        f"{'met' if worst_ratio <= 1 else 'NOT met'}). All queries: median teamsearch "
        f"{m_ts:.3f} ms, pyastar2d {m_pa:.3f} ms (ratio {ratio:.2f}); mean teamsearch "
        f"{np.mean(ts_all) * 1e3:.3f} ms, pyastar2d {np.mean(pa_all) * 1e3:.3f} ms. teamsearch "
        "reuses the bit-packed grid of the previous query while the grid is equal (checked "
        "8 cells per compare); pyastar2d gets its weight array built once. "
        "pyastar2d solves a different problem "
        "(diagonal = straight cost, corner cutting), so its paths are not Moving AI optimal.",
        "",
    ]
    lines += one_to_many(quick)
    return lines


def one_to_many(quick: bool) -> list[str]:
    """(c): one Dijkstra to 32 goals against 32 A* queries, median over starts per map."""
    rng = np.random.default_rng(np.random.SeedSequence(2012))
    out = [
        "**(c) One-to-many (32 goals from one start):**",
        "",
        "| map | one Dijkstra ms | 32 A* ms | ratio Dijkstra / A* |",
        "|---|---|---|---|",
    ]
    for scen in SCENARIOS[1:]:
        grid, xy, _ = load(scen)
        t_one: list[float] = []
        t_many: list[float] = []
        for _ in range(3 if quick else 10):
            rows = rng.choice(len(xy), size=33, replace=False)
            start = (int(xy[rows[0], 1]), int(xy[rows[0], 0]))
            goals = xy[rows[1:]][:, [3, 2]]
            dt, tree_paths = timed(shortest_paths_from, grid, start, goals)
            t_one.append(dt)
            t0 = time.perf_counter()
            single = [shortest_path(grid, start, g) for g in goals]
            t_many.append(time.perf_counter() - t0)
            for a, b in zip(tree_paths, single):
                la = math.inf if a is None else a.length
                lb = math.inf if b is None else b.length
                if la != lb and abs(la - lb) > 1e-9:
                    raise SystemExit(f"{scen}: Dijkstra and A* disagree: {la} != {lb}")
        name = scen.split("/")[1].removesuffix(".map.scen")
        one, many = np.median(t_one) * 1e3, np.median(t_many) * 1e3
        out.append(f"| {name} | {one:.2f} | {many:.2f} | {one / many:.2f} |")
        print(out[-1], flush=True)
    out.append("")
    return out


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="every 10th problem only")
    parser.add_argument("--write", action="store_true", help=f"write {RESULTS.name}")
    args = parser.parse_args(argv)
    text = "\n".join(run(args.quick)) + "\n"
    print()
    print(text)
    if args.write:
        write_atomic(RESULTS, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
