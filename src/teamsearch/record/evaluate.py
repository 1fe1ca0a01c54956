"""The simulator's metrics from a bag: ``teamsearch evaluate``.

From a map, the robots' poses and (optionally) detections, with the robots' field of view and
range from a parameters file (a teamsearch bag carries its own):

* **coverage** ``c(t)``: the share of the reachable free area ``A`` some robot has seen by
  ``t``: every pose is a look, its cells ray-cast on the reference map
  (:func:`teamsearch.sensing.raycast.visible_cells`, the simulator's own sensor geometry).
  The reference map is ``/truth/map`` when the bag has it (a simulated run), else the newest
  map. ``A`` is :func:`teamsearch.sim.config.reachable_region` of the reference map for this
  team, seeded at the first robot's first pose (or at the cell the run record names);
* **time to 95 % coverage** ``T_95`` and the **coverage efficiency** ``T_lb / T_95`` with
  ``T_lb = 0.95 · A / Σ 2 w_i v_i`` (:mod:`teamsearch.sim.metrics`);
* the **entropy curve** (``/entropy_map`` when present, else the map's cell entropies);
* per robot the **path length** (sum of the steps between poses) and the **idle time** (time
  between consecutive poses at under ``IDLE_SPEED_MPS``);
* the **field-of-view overlap**: the share of the seen area that more than one robot saw;
* the **time to find**: the first detection's stamp (no detection: not found).

On a bag recorded by ``teamsearch run --record`` (a pose every step) this reproduces the run's
``summary.json``: the same cells are looked at from the same poses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from teamsearch.errors import InputError
from teamsearch.maps.grid import OccupancyMap
from teamsearch.record.reader import BagData, RawBag, load_bag, read_bag
from teamsearch.ros.params import RobotParams, RosParams, params_from_document
from teamsearch.sim.metrics import (
    COVERAGE_GOAL,
    coverage_efficiency,
    coverage_lower_bound_s,
    subsample_curve,
    time_decomposition,
)

__all__ = ["IDLE_SPEED_MPS", "Evaluation", "evaluate_bag", "parse_remaps"]

IDLE_SPEED_MPS = 0.05
"""A robot moving slower than this between two poses is idle."""


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate_bag` computed: the ``summary.json`` dict (the keys of
    ``teamsearch run``'s, None where a bag cannot tell, plus ``evaluate``), the reference map,
    and each robot's poses for the figures."""

    summary: dict[str, Any]
    reference_map: OccupancyMap
    known: NDArray[np.int8] | None
    tracks: Mapping[str, NDArray[np.float64]]
    target_xy: tuple[float, float] | None


def parse_remaps(text: str | None) -> dict[str, str]:
    """``--topics`` as ``{canonical: actual}``: comma-separated ``FROM:=TO`` pairs.

    >>> parse_remaps("/map:=/slam/map,/r1/pose:=/r1/odom")
    {'/map': '/slam/map', '/r1/pose': '/r1/odom'}
    """
    out: dict[str, str] = {}
    for part in (text or "").split(","):
        if not part.strip():
            continue
        src, sep, dst = part.strip().partition(":=")
        if not sep or not src or not dst:
            raise InputError("--topics", f"expected FROM:=TO pairs, got {part.strip()!r}")
        out[src if src.startswith("/") else "/" + src] = dst if dst.startswith("/") else "/" + dst
    return out


def _params(raw: RawBag, params_file: Path | None) -> tuple[RosParams, dict[str, Any] | None]:
    from teamsearch.fileio import parse_yaml, read_text
    from teamsearch.ros.params import SERVER_NODE

    if params_file is not None:
        doc = parse_yaml(read_text(params_file), str(params_file))
        return params_from_document(doc, node_names=(SERVER_NODE,),
                                    source=str(params_file)), None
    bag = raw.path
    params_text, run = raw.own()
    if params_text is None:
        raise InputError(str(bag), "carries no /teamsearch/params (not recorded by teamsearch):"
                         " give the robots' specs with --params FILE")
    doc = parse_yaml(params_text, f"{bag}:/teamsearch/params")
    return (params_from_document(doc, node_names=(SERVER_NODE,),
                                 source=f"{bag}:/teamsearch/params"), run)


def _agents(robots: tuple[RobotParams, ...]) -> tuple[Any, ...]:
    from teamsearch.sim.config import AgentSpec

    return tuple(AgentSpec(r.name, r.rank, None, None, r.max_speed_mps, 1.0, 1.0, 1.0,
                           r.radius_m, r.fov_half_width_m, r.effective_range_m,
                           r.detection_probability, r.false_alarm_probability,
                           r.detection_sigma_m) for r in robots)


def _cell_entropy_bits(occ: NDArray[np.int8]) -> float:
    p = np.where(occ < 0, 50, occ).astype(np.float64) / 100.0
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -(p * np.log2(p) + (1 - p) * np.log2(1 - p))
    return float(np.nan_to_num(h, nan=0.0).sum())


def evaluate_bag(bag: Path, *, params_file: Path | None = None,
                 remap: Mapping[str, str] | None = None) -> Evaluation:
    """The metrics of the search in ``bag`` (see the module docstring).

    Raises:
        InputError: see :func:`teamsearch.record.reader.read_bag`, and a parameters file
            that does not validate, or robots with no pose.
    """
    from teamsearch.sensing.raycast import visible_cells
    from teamsearch.sim.config import reachable_region
    from teamsearch.sim.specs import agent_footprints

    remap = dict(remap or {})
    raw = load_bag(bag)
    params, run = _params(raw, params_file)
    ranked = params.ranked()
    data: BagData = read_bag(raw, {r.name: r.resolved_base_frame for r in ranked},
                             global_frame=params.global_frame, topics=remap)
    run = data.run or run or {}
    ref = data.truth_map if data.truth_map is not None else data.maps[-1][1]
    frame = ref.frame
    blocking = ~ref.passable()
    agents = _agents(ranked)
    first = data.tracks[ranked[0].name]
    region_cfg = run.get("region") or {}
    seed_cell = region_cfg.get("seed_cell")
    if seed_cell is None and len(first.times_s):
        x0, y0 = first.poses[0, :2]
        seed_cell = frame.point_to_cell(float(x0), float(y0))
    seed = None if seed_cell is None else tuple(seed_cell)
    region = reachable_region(ref, *agent_footprints(agents), seed,
                              safety_margin_m=region_cfg.get("safety_margin_m", 0.05),
                              inflation_radius_m=region_cfg.get("inflation_radius_m"),
                              frame_is_wall=region_cfg.get("frame_is_wall", True))
    region_free = region & ref.passable()
    count = max(1, int(region_free.sum()))
    t_lb = coverage_lower_bound_s(count * frame.resolution_m ** 2,
                                  [r.fov_half_width_m for r in ranked],
                                  [r.max_speed_mps for r in ranked])
    # every pose of every robot is a look, in time order
    looks = sorted((float(t), k) for k, r in enumerate(ranked)
                   for t in data.tracks[r.name].times_s)
    index = {r.name: 0 for r in ranked}
    inside = {r.name: frame.contains_world(data.tracks[r.name].poses[:, :2]) for r in ranked}
    seen_by = np.zeros((len(ranked), *frame.shape), dtype=bool)
    seen = np.zeros(frame.shape, dtype=bool)
    covered = 0
    curve: list[tuple[float, float]] = []
    t95: float | None = None
    for t, k in looks:
        r = ranked[k]
        track = data.tracks[r.name]
        j = index[r.name]
        index[r.name] += 1
        if not inside[r.name][j]:
            continue
        x, y, _ = track.poses[j]
        cells, _ = visible_cells(blocking, frame, float(x), float(y), r.fov_half_width_m,
                                 r.effective_range_m)
        rows, cols = cells[:, 0], cells[:, 1]
        seen_by[k, rows, cols] = True
        fresh = ~seen[rows, cols]
        if fresh.any():
            fr, fc = rows[fresh], cols[fresh]
            seen[fr, fc] = True
            covered += int(region_free[fr, fc].sum())
        c = covered / count
        if curve and curve[-1][0] == t:
            curve[-1] = (t, c)
        else:
            curve.append((t, c))
        if t95 is None and c >= COVERAGE_GOAL:
            t95 = t
    end_s = max([data.end_s] + [float(tr.times_s[-1]) for tr in data.tracks.values()
                                if len(tr.times_s)])
    lengths: dict[str, float] = {}
    idle: dict[str, float] = {}
    for r in ranked:
        tr = data.tracks[r.name]
        step = np.diff(tr.poses[:, :2], axis=0)
        dist = np.hypot(step[:, 0], step[:, 1])
        dt = np.diff(tr.times_s)
        lengths[r.name] = float(dist.sum())
        slow = dist < IDLE_SPEED_MPS * np.maximum(dt, 1e-12)
        idle[r.name] = float(dt[slow].sum())
    in_region = seen_by[:, region_free]
    looked = in_region.any(axis=0)
    overlap = (float((in_region.sum(axis=0) > 1).sum() / looked.sum())
               if looked.any() else None)
    entropy = data.entropy or [(t, _cell_entropy_bits(m.occupancy)) for t, m in data.maps]
    found = bool(data.detections)
    t_find = data.detections[0][0] if found else None
    gaps = _detection_events(data.detections, float(run.get("dt_s", 0.0)))
    plans = [e for e in data.events if e.get("event") == "plan"]
    end = next((e.get("reason") for e in reversed(data.events) if e.get("event") == "end"),
               None)
    from teamsearch.sim.metrics import plan_time_stats

    # T / T_lb split as the simulator does: at the first find, else at the end of the bag
    t_dec = t_find if t_find is not None else end_s
    bound = t_lb if run.get("mode") == "coverage" else t_lb / (2.0 * COVERAGE_GOAL)
    driven = [_driven_by(data.tracks[r.name].times_s, data.tracks[r.name].poses, t_dec)
              for r in ranked]
    seen_share = next((c for t, c in reversed(curve) if t <= t_dec), 0.0)
    dec = time_decomposition(t_dec, bound, driven, [r.max_speed_mps for r in ranked],
                             [r.fov_half_width_m for r in ranked],
                             seen_share * count * frame.resolution_m ** 2) if bound > 0 else None

    summary: dict[str, Any] = {
        "scenario": run.get("scenario"),
        "planner": run.get("planner"),
        "seed": run.get("seed"),
        "mode": run.get("mode"),
        "found": found,
        "time_to_find_s": t_find,
        "time_to_95_coverage_s": t95,
        "coverage_efficiency": coverage_efficiency(t_lb, t95),
        "t_lb_s": t_lb,
        "final_coverage": curve[-1][1] if curve else 0.0,
        "collisions": None,
        "robot_contacts": None,
        "false_alarms": None,
        "detections": gaps,
        "fraction_in_view": None,
        "mean_time_between_detections_s": None,
        "sim_time_s": end_s,
        "steps": None,
        "end_reason": "cut" if data.cut else (end or "bag-end"),
        "replans": len(plans) if plans else None,
        "recoveries": None,
        "speed_efficiency": None if dec is None else dec.speed_efficiency,
        "sweep_efficiency": None if dec is None else dec.sweep_efficiency,
        "order_factor": None if dec is None else dec.order_factor,
        "decomposition": None if dec is None else dec.to_dict(),
        # a bag holds no identity scores or target list: the crowd and multi-target keys
        "time_to_confirmed_find_s": None,
        "time_to_find_each_s": None,
        "targets_found": None,
        "wrong_confirmation": None,
        "verification_looks": None,
        "plan_ms": plan_time_stats([float(e["plan_ms"]) for e in plans if "plan_ms" in e]),
        "wall_s": None,
        "path_length_m": lengths,
        "entropy_curve": subsample_curve(np.array(entropy).reshape(-1, 2)).tolist(),
        "coverage_curve": subsample_curve(np.array(curve).reshape(-1, 2)).tolist(),
        "config": params.model_dump(mode="json", exclude_none=True),
        "evaluate": {
            "bag": str(bag),
            "reference_map": "/truth/map" if data.truth_map is not None else "map",
            "reachable_free_cells": count,
            "pose_sources": {r: tr.source for r, tr in data.tracks.items()},
            "poses": {r: len(tr.times_s) for r, tr in data.tracks.items()},
            "idle_time_s": idle,
            "fov_overlap": overlap,
            "cut": data.cut,
        },
    }
    known = data.maps[-1][1].occupancy if data.maps else None
    target = next(((e["target_xy"][0], e["target_xy"][1]) for e in data.events
                   if e.get("event") == "found" and e.get("target_xy")), None)
    return Evaluation(summary, ref, None if known is None or known.shape != frame.shape
                      else known, {r: data.tracks[r].poses for r in data.tracks}, target)


def _driven_by(times_s: NDArray[np.float64], poses: NDArray[np.float64], t_s: float) -> float:
    """Distance along the poses stamped at or before ``t_s``, m."""
    n = int(np.searchsorted(times_s, t_s, side="right"))
    step = np.diff(poses[:n, :2], axis=0)
    return float(np.hypot(step[:, 0], step[:, 1]).sum())


def _detection_events(detections: list[tuple[float, str]], dt_s: float) -> int:
    """Detection events: a detection with none in the step before it starts one."""
    gap = max(dt_s, 1e-9) * 1.5
    events, last = 0, -math.inf
    for t, _ in detections:
        if t - last > gap:
            events += 1
        last = t
    return events
