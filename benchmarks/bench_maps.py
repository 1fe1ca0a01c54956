"""Map I/O and map operations speed: readers, save, inflate, downsample, built-in worlds.

Run: ``.venv/bin/python benchmarks/bench_maps.py [--quick]``. Prints the machine, then median
times over repeats. Comparisons in the same run, as ratios:

* ROS image decoding through the 256-entry lookup table (what ``load_ros_map`` does for 8-bit
  grey images) against the direct per-pixel float rule on the same pixels;
* ``ops.inflate`` (disk dilation up to 3 cells, exact Euclidean distance transform beyond)
  against each method alone at every radius (results checked equal).

Targets (set by maps-io; the issue asks only for "fast" map handling so planning and the
demo never wait on maps): load any of the six shared ROS maps ≤ 0.5 s; a HouseExpo plan at
0.05 m ≤ 1.5 s; a Moving AI 512² map ≤ 50 ms; inflating a 200×200 map ≤ 5 ms; rasterising a
built-in world ≤ 5 ms.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy import ndimage

from _machine import machine_line
from teamsearch.geometry import Frame
from teamsearch.maps import (
    OccupancyMap,
    builtin_map,
    builtin_world_names,
    downsample,
    inflate,
    load_map,
    obstacle_distance_m,
    save_map,
)
from teamsearch.maps.ros_yaml import (
    decode_occupancy,
    occupancy_from_channels,
    open_image,
    read_ros_metadata,
)

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
ROS = [
    "nav2_bringup/depot.yaml",
    "nav2_bringup/warehouse.yaml",
    "nav2_bringup/tb3_sandbox.yaml",
    "turtlebot3_world/map.yaml",
    "willow_garage/willow-2010-02-18-0.10.yaml",
    "lse_arena/lse_arena.yaml",
]


def median_s(fn: Callable[[], object], repeats: int) -> float:
    fn()  # warm caches
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def verdict(value_s: float, target_s: float) -> str:
    return "met" if value_s <= target_s else "NOT met"


def dilation_inflate(m: OccupancyMap, radius_m: float) -> np.ndarray:
    """The alternative: binary dilation with a disk of the same centre-distance radius."""
    k = int(np.floor(radius_m / m.frame.resolution_m + 1e-9))
    i, j = np.mgrid[-k : k + 1, -k : k + 1]
    disk = np.hypot(i, j) * m.frame.resolution_m <= radius_m + 1e-9
    grown = ndimage.binary_dilation(m.occupied_mask, structure=disk)
    return np.where(grown, 100, m.occupancy).astype(np.int8)


def edt_inflate(m: OccupancyMap, radius_m: float) -> np.ndarray:
    """Inflation by the Euclidean distance transform alone, at every radius."""
    near = obstacle_distance_m(m) <= radius_m + 1e-9
    return np.where(near, 100, m.occupancy).astype(np.int8)


def main(argv: list[str] | None = None) -> int:
    args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    args.add_argument("--quick", action="store_true", help="fewer repeats")
    ns = args.parse_args(argv)
    reps = 3 if ns.quick else 7
    print(f"machine: {machine_line()}")
    print(f"repeats: {reps} (median reported)\n")

    print("| what | size | time | target | |")
    print("|---|---|---|---|---|")
    worst_ros = 0.0
    for name in ROS:
        path = DATA / "rosmaps" / name
        t = median_s(lambda path=path: load_map(path), reps)
        m = load_map(path)
        worst_ros = max(worst_ros, t)
        print(
            f"| load_map ROS {name} | {m.shape[1]}×{m.shape[0]} | {t * 1e3:.1f} ms | ≤ 500 ms "
            f"| {verdict(t, 0.5)} |"
        )

    mai = DATA / "movingai" / "street" / "Berlin_0_512.map"
    t = median_s(lambda: load_map(mai), reps)
    print(
        f"| load_map Moving AI Berlin_0_512 | 512×512 | {t * 1e3:.1f} ms | ≤ 50 ms "
        f"| {verdict(t, 0.05)} |"
    )

    house = sorted((DATA / "floorplans" / "houseexpo_png").glob("*.png"))[0]
    t = median_s(lambda: load_map(house, resolution_m=0.05), max(2, reps // 2))
    hm = load_map(house, resolution_m=0.05)
    print(
        f"| load_map HouseExpo {house.stem[:8]} → 0.05 m | 3746×3268 px → "
        f"{hm.shape[1]}×{hm.shape[0]} | {t * 1e3:.0f} ms | ≤ 1500 ms | {verdict(t, 1.5)} |"
    )

    for name in builtin_world_names():
        t = median_s(lambda name=name: builtin_map(name), reps)
        bm = builtin_map(name)
        print(
            f"| builtin_map {name} | {bm.shape[1]}×{bm.shape[0]} | {t * 1e3:.2f} ms | ≤ 5 ms "
            f"| {verdict(t, 0.005)} |"
        )

    warehouse = load_map(DATA / "rosmaps" / "nav2_bringup" / "warehouse.yaml")
    with tempfile.TemporaryDirectory() as d:
        t = median_s(lambda: save_map(warehouse, Path(d) / "w.yaml"), max(2, reps // 2))
    print(f"| save_map warehouse (trinary PGM) | 1006×1674 | {t * 1e3:.0f} ms | – | |")
    t = median_s(lambda: downsample(warehouse, 5), reps)
    print(f"| downsample warehouse ×5 | 1006×1674 | {t * 1e3:.1f} ms | – | |")

    paper = builtin_map("apartment-20x10")
    rng = np.random.default_rng(0)
    rnd = OccupancyMap(
        Frame(0, 0, 0.1, 200, 200),
        np.where(rng.random((200, 200)) < 0.05, 100, 0).astype(np.int8),
    )
    t = median_s(lambda: inflate(rnd, 0.25), reps * 3)
    print(
        f"| inflate 200×200 (5 % random obstacles) by 0.25 m | 200×200 | {t * 1e3:.2f} ms "
        f"| ≤ 5 ms | {verdict(t, 0.005)} |"
    )

    print("\nSide by side (same inputs, same run):\n")
    print(
        "| comparison | inflate (ours) | EDT only | disk dilation only | EDT / ours "
        "| dilation / ours |"
    )
    print("|---|---|---|---|---|---|")
    for label, grid, radius in (
        ("inflate apartment 200×100 by 0.25 m (2.5 cells)", paper, 0.25),
        ("inflate warehouse 1006×1674 by 0.09 m (3 cells)", warehouse, 0.09),
        ("inflate warehouse 1006×1674 by 0.25 m (8.3 cells)", warehouse, 0.25),
        ("inflate warehouse 1006×1674 by 0.6 m (20 cells)", warehouse, 0.6),
    ):
        ours = median_s(lambda g=grid, r=radius: inflate(g, r), reps)
        edt = median_s(lambda g=grid, r=radius: edt_inflate(g, r), reps)
        dil = median_s(lambda g=grid, r=radius: dilation_inflate(g, r), reps)
        got = inflate(grid, radius).occupancy
        same = np.array_equal(got, dilation_inflate(grid, radius)) and np.array_equal(
            got, edt_inflate(grid, radius)
        )
        print(
            f"| {label} (all equal: {same}) | {ours * 1e3:.2f} ms | {edt * 1e3:.2f} ms "
            f"| {dil * 1e3:.2f} ms | {edt / ours:.2f} | {dil / ours:.2f} |"
        )

    meta = read_ros_metadata(DATA / "rosmaps" / "nav2_bringup" / "warehouse.yaml")
    img = open_image(meta.image_path, source=str(meta.yaml_path))
    rule = {
        "mode": meta.mode,
        "negate": meta.negate,
        "occupied_thresh": meta.occupied_thresh,
        "free_thresh": meta.free_thresh,
    }

    def direct() -> np.ndarray:
        ch = (np.asarray(img, dtype=np.float64) / 255.0)[:, :, None]
        return occupancy_from_channels(ch, None, **rule)  # type: ignore[arg-type]

    print("\n| comparison | ours (LUT) | per-pixel float | ratio (float / LUT) |")
    print("|---|---|---|---|")
    ours = median_s(lambda: decode_occupancy(img, **rule), reps)  # type: ignore[arg-type]
    alt = median_s(direct, reps)
    same = np.array_equal(decode_occupancy(img, **rule), direct())  # type: ignore[arg-type]
    print(
        f"| decode warehouse pixels (equal: {same}) | "
        f"{ours * 1e3:.2f} ms | {alt * 1e3:.2f} ms | {alt / ours:.2f} |"
    )
    print(
        f"\nworst ROS load: {worst_ros * 1e3:.0f} ms (target ≤ 500 ms: {verdict(worst_ros, 0.5)})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
