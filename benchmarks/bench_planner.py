"""Benchmark: one full team plan of the hierarchical planner (and the baselines, as ratios).

Cases (issue 3 targets, one core):
  A. 10 robots, 35x35 cells (the paper's largest case, 1 m cells)        target ≤ 5 ms
  B. 10 robots, 200x200 cells (0.25 m cells, a 50 m floor)              target ≤ 20 ms
  C. 50 robots, 1000x1000 cells: the nav2 warehouse ROS map (0.03 m), a 1000x1000 crop,
     unknown cells as walls, with the robots' explored part known and the rest unknown
                                                                        target ≤ 1 s
Each "team plan" is ``planner.plan(view, robots, rng)`` on a fixed, partly explored map; the
median and p95 over repeats are printed, then the growth with robots and cells, then the peak
memory of one plan (tracemalloc, a separate run so it does not slow the timings).

Run: ``.venv/bin/python benchmarks/bench_planner.py [--quick]``
"""

from __future__ import annotations

import argparse
import sys
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from scipy import ndimage

from _machine import machine_line
from teamsearch.geometry import Frame
from teamsearch.maps import load_map
from teamsearch.maps.grid import OccupancyMap
from teamsearch.planning import (
    PlannerConfig,
    PlanningView,
    RobotSpec,
    RobotState,
    make_planner,
)

REPO = Path(__file__).resolve().parents[1]
WAREHOUSE = REPO.parent / "shared" / "data" / "rosmaps" / "nav2_bringup" / "warehouse.yaml"


def rect_world(rows: int, cols: int, n_rect: int, rng: np.random.Generator) -> np.ndarray:
    """True occupancy (bool) of a room with random rectangular obstacles, as in the paper."""
    occ = np.zeros((rows, cols), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    for _ in range(n_rect):
        h = int(rng.integers(1, max(2, rows // 8)))
        w = int(rng.integers(1, max(2, cols // 8)))
        r, c = int(rng.integers(1, rows - h)), int(rng.integers(1, cols - w))
        occ[r : r + h, c : c + w] = True
    return occ


def explored_view(
    truth: np.ndarray, frame: Frame, robots_rc: np.ndarray, seen_radius_cells: int,
    rng: np.random.Generator,
) -> PlanningView:
    """A view where the cells within ``seen_radius_cells`` of the robots (and of a short random
    walk behind each) are known, the rest unknown; entropy 1 bit unknown, small noise known."""
    seen = np.zeros(truth.shape, dtype=bool)
    pts = [robots_rc]
    walk = robots_rc.astype(np.float64)
    for _ in range(4):
        walk = walk + rng.normal(0.0, seen_radius_cells, walk.shape)
        pts.append(np.clip(walk, 0, np.array(truth.shape) - 1).astype(np.int64))
    allp = np.concatenate(pts)
    seen[allp[:, 0], allp[:, 1]] = True
    seen = ndimage.distance_transform_edt(~seen) <= seen_radius_cells
    occ = np.where(truth, 100, 0).astype(np.int8)
    occ[~seen] = -1
    ent = np.where(seen, rng.uniform(0.0, 0.05, truth.shape), 1.0)
    return PlanningView(frame, OccupancyMap(frame, occ), ent)


def team(n: int, free_rc: np.ndarray, frame: Frame, rng: np.random.Generator,
         speed_mps: float, fov_m: float, radius_m: float) -> list[RobotState]:
    """n robots on distinct random free cells; heterogeneous speeds/FOVs around the base."""
    idx = rng.choice(len(free_rc), size=n, replace=False)
    xy = frame.cell_to_world(free_rc[idx])
    out = []
    for k in range(n):
        spec = RobotSpec(f"r{k:02d}", speed_mps * (0.75 + 0.5 * (k % 3) / 2),
                         fov_m * (1.0 if k % 2 else 0.75), 2 * fov_m, radius_m, rank=k + 1)
        out.append(RobotState(spec, float(xy[k, 0]), float(xy[k, 1])))
    return out


def synthetic_case(rows: int, res_m: float, n_robots: int, seed: int, *, speed: float,
                   fov: float, radius: float) -> tuple[PlanningView, list[RobotState]]:
    rng = np.random.default_rng(seed)
    truth = rect_world(rows, rows, max(4, rows // 4), rng)
    frame = Frame(0.0, 0.0, res_m, rows, rows)
    free = np.argwhere(ndimage.binary_erosion(~truth, iterations=2))
    robots = team(n_robots, free, frame, rng, speed, fov, radius)
    rc = frame.world_to_cell([r.xy for r in robots])
    view = explored_view(truth, frame, rc, max(2, rows // 12), rng)
    return view, robots


def warehouse_case(n_robots: int, seed: int) -> tuple[PlanningView, list[RobotState]]:
    rng = np.random.default_rng(seed)
    full = load_map(WAREHOUSE)
    r0 = (full.shape[0] - 1000) // 2
    c0 = max(0, (full.shape[1] - 1000) // 2)
    occ = full.occupancy[r0 : r0 + 1000, c0 : c0 + 1000]
    frame = full.frame.subframe(r0, c0, *occ.shape)
    truth = occ != 0  # unknown cells of the SLAM map count as walls
    free = np.argwhere(ndimage.binary_erosion(~truth, iterations=12))
    robots = team(n_robots, free, frame, rng, 0.5, 0.6, 0.2)
    rc = frame.world_to_cell([r.xy for r in robots])
    return explored_view(truth, frame, rc, 60, rng), robots


def timeit(fn: Callable[[], object], repeats: int) -> tuple[float, float, float]:
    """(median wall s, p95 wall s, median CPU s of this thread) over ``repeats`` calls.

    The CPU time excludes the time the process waited for a core, which matters on a shared
    machine (the load average is printed with the machine line)."""
    fn()  # warm-up (numba JIT, caches)
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    a = np.array(wall)
    return float(np.median(a)), float(np.percentile(a, 95)), float(np.median(cpu))


def peak_mib(fn: Callable[[], object]) -> float:
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    args = ap.parse_args(argv)
    rep = 5 if args.quick else 30
    rep_c = 3 if args.quick else 10
    rng = np.random.default_rng(0)
    print(f"machine: {machine_line()}")
    print(f"threads: numba {numba.get_num_threads()} (searches are single-threaded)\n")

    cases = {
        "A 10 robots 35x35 (1 m)": (synthetic_case(35, 1.0, 10, 1, speed=1.0, fov=1.0,
                                                   radius=0.2), 0.005, rep * 4),
        "B 10 robots 200x200 (0.25 m)": (synthetic_case(200, 0.25, 10, 2, speed=1.0, fov=1.5,
                                                        radius=0.2), 0.020, rep),
        "C 50 robots 1000x1000 warehouse (0.03 m)": (warehouse_case(50, 3), 1.0, rep_c),
    }
    hier = make_planner("hierarchical", PlannerConfig())
    print("| case | median ms | p95 ms | CPU median ms | target ms | met (median) | peak MiB |")
    print("|---|---|---|---|---|---|---|")
    for label, ((view, robots), target, n) in cases.items():
        med, p95, cpu = timeit(lambda v=view, r=robots: hier.plan(v, r, rng), n)
        mem = peak_mib(lambda v=view, r=robots: hier.plan(v, r, rng))
        ok = "yes" if med <= target else ("CPU only" if cpu <= target else "no")
        print(f"| {label} | {med * 1e3:.2f} | {p95 * 1e3:.2f} | {cpu * 1e3:.2f} "
              f"| {target * 1e3:.0f} | {ok} | {mem:.1f} |")

    print("\nbaselines on case B, CPU median as a ratio to hierarchical (same run, interleaved):")
    (view, robots), _, n = cases["B 10 robots 200x200 (0.25 m)"]
    names = ("hierarchical", "independent", "nearest-frontier", "coordinated-frontier",
             "random-frontier", "lawnmower")
    planners = {name: make_planner(name) for name in names}
    cpu_of: dict[str, list[float]] = {name: [] for name in names}
    for _ in range(3):  # interleave rounds so load changes hit every planner alike
        for name, p in planners.items():
            cpu_of[name].append(timeit(lambda p=p: p.plan(view, robots, rng), max(3, n // 3))[2])
    base = float(np.median(cpu_of["hierarchical"]))
    print("| planner | CPU median ms | ratio |")
    print("|---|---|---|")
    for name in names:
        cpu = float(np.median(cpu_of[name]))
        print(f"| {name} | {cpu * 1e3:.2f} | {cpu / base:.2f} |")

    print("\noptions on case B, CPU median (same run):")
    print("| option | CPU median ms | ratio |")
    print("|---|---|---|")
    variants = {
        "default (exact search, square FOV)": PlannerConfig(),
        "occlusion=True (FOV clipped by known walls)": PlannerConfig(occlusion=True),
        "search_downsample=2 (coarse search)": PlannerConfig(search_downsample=2),
        "search_radius_factor=3 (wider search)": PlannerConfig(search_radius_factor=3.0),
    }
    ref = None
    for label, cfg in variants.items():
        p = make_planner("hierarchical", cfg)
        _, _, cpu = timeit(lambda p=p: p.plan(view, robots, rng), max(3, n // 2))
        ref = cpu if ref is None else ref
        print(f"| {label} | {cpu * 1e3:.2f} | {cpu / ref:.2f} |")

    print("\ngrowth with robots (200x200, 0.25 m):")
    print("| robots | CPU median ms | ms per robot |")
    print("|---|---|---|")
    for k in (1, 5, 10, 20, 40):
        view, robots = synthetic_case(200, 0.25, k, 2, speed=1.0, fov=1.5, radius=0.2)
        _, _, cpu = timeit(lambda v=view, r=robots: hier.plan(v, r, rng), max(3, n // 2))
        print(f"| {k} | {cpu * 1e3:.2f} | {cpu * 1e3 / k:.2f} |")

    print("\ngrowth with cells (10 robots, a 50 m square floor):")
    print("| cells | resolution m | search factor | CPU median ms |")
    print("|---|---|---|---|")
    for side in (50, 100, 200, 400, 800):
        view, robots = synthetic_case(side, 50.0 / side, 10, 2, speed=1.0, fov=1.5, radius=0.2)
        f = hier.config.downsample_for(view.frame.shape)  # type: ignore[attr-defined]
        _, _, cpu = timeit(lambda v=view, r=robots: hier.plan(v, r, rng), max(3, n // 3))
        print(f"| {side}x{side} | {50.0 / side:.4f} | {f} | {cpu * 1e3:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
