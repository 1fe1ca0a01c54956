"""World-model speed: ray sensor, occupancy-grid update, target-belief update and predict.

Run: ``.venv/bin/python benchmarks/bench_sensor.py [--quick]``. Prints the machine, then median
and p95 times. Targets (issue 2): sensing one agent on a 200x200 map "well under a
millisecond" (we take ≤ 0.5 ms for fov half-width 2 m); the map and belief updates of a
10-robot team well under a control period (we take ≤ 1 ms each on 200x200).
The numba ray caster is compared, in the same run, with a vectorised-numpy dense line sampling
of the same field of view (the obvious pure-numpy alternative), as a ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

import numpy as np

from _machine import machine_line
from teamsearch.belief import RandomWalkMotion, TargetBelief
from teamsearch.geometry import Frame
from teamsearch.maps.logodds import OccupancyGridMap
from teamsearch.sensing import RaySensor, SensorSpec, visible_cells

SIZE = 200


def world(rng: np.random.Generator, n_rect: int = 40) -> np.ndarray:
    """A 200x200 world with random rectangular obstacles, as in the paper's simulations."""
    occ = np.zeros((SIZE, SIZE), dtype=bool)
    for _ in range(n_rect):
        r, c = rng.integers(0, SIZE - 20, size=2)
        h, w = rng.integers(2, 20, size=2)
        occ[r : r + h, c : c + w] = True
    return occ


def free_points(occ: np.ndarray, frame: Frame, n: int, rng: np.random.Generator) -> np.ndarray:
    free = np.argwhere(~occ)
    pick = free[rng.choice(len(free), size=n, replace=False)]
    return frame.cell_to_world(pick) + rng.uniform(-0.4, 0.4, (n, 2)) * frame.resolution_m


def timed(fn: Callable[[int], object], n: int) -> tuple[float, float]:
    """Median and p95 of ``fn(i)`` over ``n`` calls, microseconds (after one warm-up)."""
    fn(0)
    ts = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn(i)
        ts[i] = time.perf_counter() - t0
    return float(np.median(ts) * 1e6), float(np.percentile(ts, 95) * 1e6)


def numpy_visible(
    occ: np.ndarray, frame: Frame, x: float, y: float, half_w: float, range_m: float
) -> np.ndarray:
    """Reference: candidate cells, each line sampled densely (2 samples per cell), vectorised."""
    res = frame.resolution_m
    u, v = (x - frame.origin_x_m) / res, (y - frame.origin_y_m) / res
    hw = half_w / res
    r_lo, r_hi = max(0, int(v - hw - 1)), min(frame.rows, int(v + hw + 2))
    c_lo, c_hi = max(0, int(u - hw - 1)), min(frame.cols, int(u + hw + 2))
    rr, cc = np.mgrid[r_lo:r_hi, c_lo:c_hi]
    du, dv = cc + 0.5 - u, rr + 0.5 - v
    cand = (np.abs(du) <= hw) & (np.abs(dv) <= hw) & (np.hypot(du, dv) <= range_m / res)
    tr, tc = rr[cand], cc[cand]
    n_s = int(2 * np.ceil(hw * np.sqrt(2))) + 2
    t = np.linspace(0.0, 1.0, n_s)[1:-1]
    pu = u + t[None, :] * (tc[:, None] + 0.5 - u)
    pv = v + t[None, :] * (tr[:, None] + 0.5 - v)
    sr, sc = np.floor(pv).astype(int), np.floor(pu).astype(int)
    self_hit = (sr == tr[:, None]) & (sc == tc[:, None])
    blocked = (occ[sr, sc] & ~self_hit).any(axis=1)
    return np.stack([tr[~blocked], tc[~blocked]], axis=1)


def sense_row(rng: np.random.Generator, res: float, half_w: float, reps: int) -> str:
    """One table row: sense(), visible_cells() and the numpy reference at one setting."""
    frame = Frame(0.0, 0.0, res, SIZE, SIZE)
    occ = world(rng)
    pts = free_points(occ, frame, 64, rng)
    range_m = half_w * 1.5
    sensor = RaySensor(SensorSpec(half_w, range_m, 0.9, 0.01))
    targets = pts[:3]
    g = np.random.default_rng(1)
    k = np.mean([len(visible_cells(occ, frame, *p, half_w, range_m)[0]) for p in pts])
    s_med, s_p95 = timed(lambda i: sensor.sense(occ, frame, *pts[i % 64], targets, g), reps)
    v_med, _ = timed(lambda i: visible_cells(occ, frame, *pts[i % 64], half_w, range_m), reps)
    n_med, _ = timed(
        lambda i: numpy_visible(occ, frame, *pts[i % 64], half_w, range_m), max(reps // 5, 20)
    )
    verdict = ("met" if s_med <= 500 else "NOT met") if half_w <= 2.0 else "(no target)"
    return (
        f"| {res} m | {half_w} m | {range_m} m | {k:.0f} | {s_med:.0f} / {s_p95:.0f} "
        f"| {v_med:.0f} | {n_med:.0f} | {n_med / v_med:.1f}x | {verdict} |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args(argv)
    reps = 100 if args.quick else 500
    rng = np.random.default_rng(20240611)
    print(f"machine: {machine_line()}")
    print(f"map: {SIZE}x{SIZE} cells, 40 random rectangles; {reps} calls per figure\n")

    print("## visible_cells / RaySensor.sense, one agent (median / p95 µs)\n")
    print(
        "| resolution | fov half-width | range | mean cells seen | numba sense "
        "| numba visible_cells | numpy sampling | ratio numpy/numba | target ≤ 500 µs |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for res, half_w in ((0.1, 2.0), (0.25, 2.0), (0.05, 2.0), (0.1, 5.0), (0.25, 10.0)):
        print(sense_row(rng, res, half_w, reps))

    print("\n## team updates, 10 agents, 0.1 m, fov half-width 2 m (median / p95 µs)\n")
    frame = Frame(0.0, 0.0, 0.1, SIZE, SIZE)
    occ = world(rng)
    pts = free_points(occ, frame, 10, rng)
    sensor = RaySensor(SensorSpec(2.0, 3.0, 0.9, 0.01))
    g = np.random.default_rng(2)
    obs = [sensor.sense(occ, frame, x, y, [[1.0, 1.0]], g, agent=f"r{i}")
           for i, (x, y) in enumerate(pts)]
    cells = np.concatenate([o.cells for o in obs])
    state = np.concatenate([o.occupied for o in obs])
    grid = OccupancyGridMap(frame)
    belief = TargetBelief.uniform(frame, ~occ)
    blocked = occ
    rows = []
    rows.append((f"OccupancyGridMap.update (all 10 scans, {len(cells)} cells)",
                 timed(lambda i: grid.update(cells, state), reps), 1000))
    rows.append(("TargetBelief.update (10 observations)",
                 timed(lambda i: belief.update(obs, blocked), reps), 1000))
    rows.append(("TargetBelief.predict, random walk 0.5 m/s, dt 0.1 s, with walls",
                 timed(lambda i: belief.predict(0.1, RandomWalkMotion(0.5), blocked), reps // 2),
                 None))
    rows.append(("OccupancyGridMap.entropy_bits (200x200)",
                 timed(lambda i: grid.entropy_bits(), reps), None))
    print("| operation | median µs | p95 µs | target |")
    print("|---|---|---|---|")
    for name, (med, p95), target in rows:
        verdict = "—" if target is None else (
            f"≤ {target} µs: {'met' if med <= target else 'NOT met'}"
        )
        print(f"| {name} | {med:.0f} | {p95:.0f} | {verdict} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
