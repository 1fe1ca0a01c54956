"""Loading a scenario: the world it names, its robots and the geometry checks.

:func:`load_scenario` reads a YAML file (the keys: :mod:`teamsearch.sim.schema`),
:func:`scenario_from_dict` validates a parsed mapping into a frozen
:class:`~teamsearch.sim.specs.ScenarioSpec`, loading the world (a builtin map, a map file, a map
in the shared data folder or an inline boundary) and checking that the starts and the target
lie where the robots can go; :func:`scenario_from_map` wraps any map file with default robots.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import ValidationError

from teamsearch.errors import InputError, TeamsearchError
from teamsearch.fileio import parse_yaml, read_text
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.world import Rect
from teamsearch.planning.region import fits_mask
from teamsearch.planning.types import PlannerConfig
from teamsearch.sim.schema import AgentModel, ScenarioModel, TargetModel, WorldModel
from teamsearch.sim.specs import (
    AGENT_DEFAULTS,
    AgentSpec,
    ControlSpec,
    CrowdSpec,
    MotionSpec,
    ScenarioSpec,
    SearchSpec,
    StartSpec,
    TargetSpec,
    WorldRef,
    _jsonable,
)
from teamsearch.validation import input_error_from_validation

__all__ = [
    "DATA_ENV",
    "data_dir",
    "load_scenario",
    "scenario_from_dict",
    "scenario_from_map",
]

DATA_ENV = "TEAMSEARCH_DATA"
"""Environment variable overriding the shared data folder (default ``<repo>/../shared/data``)."""


def data_dir() -> Path:
    """The shared data folder: ``$TEAMSEARCH_DATA`` or ``<repo>/../shared/data``."""
    env = os.environ.get(DATA_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3].parent / "shared" / "data"


def _load_world(model: WorldModel, resolution_m: float | None, base: Path, source: str
                ) -> tuple[OccupancyMap, WorldRef]:
    from teamsearch.maps import ops

    if model.builtin is not None:
        from teamsearch.maps.builtin import builtin_map

        try:
            m = builtin_map(model.builtin)
        except (KeyError, ValueError, TeamsearchError) as e:
            raise InputError(source, f"unknown builtin world: {e}", key="world.builtin") from None
        ref = WorldRef("builtin", model.builtin)
    elif model.boundary is not None:
        from teamsearch.maps.world import rasterize_world

        res = 0.1 if resolution_m is None else resolution_m
        try:
            m = rasterize_world(model.boundary, model.obstacles, res, source=source)
        except ValueError as e:
            raise InputError(source, str(e), key="world.boundary") from None
        ref = WorldRef("inline", "boundary+obstacles")
    else:
        from teamsearch.maps import load_map

        if model.map is not None:
            path = Path(model.map)
            path = path if path.is_absolute() else base / path
            ref, key = WorldRef("map", model.map), "world.map"
        else:
            assert model.data_map is not None
            root = data_dir()
            if not root.is_dir():
                raise InputError(source, f"the shared data folder {root} is missing (set "
                                 f"${DATA_ENV} to where ../shared/data lives)",
                                 key="world.data_map")
            path = root / model.data_map
            ref, key = WorldRef("data_map", model.data_map), "world.data_map"
        if not path.is_file():
            raise InputError(source, f"map file {path} does not exist", key=key)
        try:
            m = load_map(path, resolution_m=resolution_m)
        except InputError:
            raise
        except (OSError, ValueError) as e:
            raise InputError(str(path), f"cannot read map: {e}") from None
    if model.crop_to_known and ref.kind in ("map", "data_map"):
        m = ops.crop_to_known(m, margin_cells=1)
    if model.crop is not None:
        m = _crop(m, model.crop, source)
    if resolution_m is not None and ref.kind != "inline":
        factor = resolution_m / m.frame.resolution_m
        k = round(factor)
        if k < 1 or abs(k - factor) > 1e-6:
            raise InputError(source, f"must be a whole multiple (>= 1) of the map's "
                             f"{m.frame.resolution_m} m cells, got {resolution_m}",
                             key="resolution_m")
        m = ops.downsample(m, k)
    if model.unknown_as_occupied:
        m = ops.unknown_as_occupied(m)
    return m, ref


def _crop(m: OccupancyMap, box: Rect, source: str) -> OccupancyMap:
    """The cells of ``m`` whose centres lie inside ``box`` (metres, the map's frame)."""
    f = m.frame
    c0 = max(0, math.ceil((box.x_min_m - f.origin_x_m) / f.resolution_m - 0.5))
    r0 = max(0, math.ceil((box.y_min_m - f.origin_y_m) / f.resolution_m - 0.5))
    c1 = min(f.cols, math.floor((box.x_max_m - f.origin_x_m) / f.resolution_m - 0.5) + 1)
    r1 = min(f.rows, math.floor((box.y_max_m - f.origin_y_m) / f.resolution_m - 0.5) + 1)
    if c1 - c0 < 2 or r1 - r0 < 2:
        raise InputError(source, f"the window holds fewer than 2 x 2 cells of the map "
                         f"{f.extent}", key="world.crop")
    occ = np.array(m.occupancy[r0:r1, c0:c1])
    if not (occ == 0).any():
        raise InputError(source, "the window holds no free cell", key="world.crop")
    return OccupancyMap(f.subframe(r0, c0, r1 - r0, c1 - c0), occ, source=m.source)


def _resolve_agents(model: ScenarioModel) -> tuple[AgentSpec, ...]:
    defaults = dict(AGENT_DEFAULTS)
    defaults.update({k: v for k, v in model.agent_defaults.model_dump().items() if v is not None})
    raw = model.agents or [AgentModel() for _ in range(model.agents_count or 0)]
    out: list[AgentSpec] = []
    for i, a in enumerate(raw):
        vals = dict(defaults)
        vals.update({k: v for k, v in a.model_dump().items() if v is not None and k in defaults})
        xy = None if a.start_xy_m == "random" else (float(a.start_xy_m[0]), float(a.start_xy_m[1]))
        th = None if a.start_theta_rad == "random" else float(a.start_theta_rad)
        out.append(AgentSpec(name=a.name or f"robot{i + 1}", rank=a.rank or i + 1,
                             start_xy_m=xy, start_theta_rad=th, **vals))
    return tuple(out)


def _check_agents(source: str, agents: tuple[AgentSpec, ...]) -> tuple[AgentSpec, ...]:
    names = [a.name for a in agents]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise InputError(source, f"duplicate agent name {n!r}", key=f"agents[{i}].name")
    ranks = sorted(a.rank for a in agents)
    if ranks != list(range(1, len(agents) + 1)):
        raise InputError(source, f"ranks must be 1..{len(agents)} each once, got {ranks}",
                         key="agents")
    for i, a in enumerate(agents):
        if a.range_m < a.radius_m:
            raise InputError(source, "range_m must be >= radius_m", key=f"agents[{i}].range_m")
    return tuple(sorted(agents, key=lambda a: a.rank))


def _check_geometry(source: str, spec: ScenarioSpec, order: list[int]) -> None:
    m = spec.true_map
    frame = m.frame
    found = spec.search_region()
    region = found.visible
    entry = spec.start.entry_xy_m
    if entry is not None:
        key = "start.entry_xy_m"
        if not bool(frame.contains_world([entry])[0]):
            raise InputError(source, f"{list(entry)} is outside the map {frame.extent}", key=key)
        if not found.core[frame.point_to_cell(*entry)]:
            raise InputError(source, f"{list(entry)} is not a cell every robot can enter (too "
                             "close to an obstacle for the planner's footprint)", key=key)
    if not region.any():
        raise InputError(source, f"no free cell fits a robot of radius "
                         f"{max(a.radius_m for a in spec.agents)} m", key="world")
    for a, i in zip(spec.agents, order):
        if a.start_xy_m is None:
            continue
        key = f"agents[{i}].start_xy_m"
        if not bool(frame.contains_world([a.start_xy_m])[0]):
            raise InputError(source, f"{list(a.start_xy_m)} is outside the map {frame.extent}",
                             key=key)
        cell = frame.point_to_cell(*a.start_xy_m)
        if not m.passable()[cell]:
            raise InputError(source, f"{list(a.start_xy_m)} is inside an obstacle", key=key)
        if not fits_mask(m, a.radius_m)[cell]:
            raise InputError(source, f"{list(a.start_xy_m)} is closer than the robot radius "
                             f"{a.radius_m} m to an obstacle", key=key)
        if not region[cell]:
            raise InputError(source, f"{list(a.start_xy_m)} is not reachable from the other "
                             "robots' region", key=key)
    keys = (["target"] if spec.resolved.get("targets") is None else
            [f"targets[{i}]" for i in range(1 + len(spec.extra_targets))])
    for t, name in zip((spec.target, *spec.extra_targets), keys):
        if t.start_xy_m is None:
            continue
        key = f"{name}.start_xy_m"
        if not bool(frame.contains_world([t.start_xy_m])[0]):
            raise InputError(source, f"{list(t.start_xy_m)} is outside the map", key=key)
        cell = frame.point_to_cell(*t.start_xy_m)
        if not m.passable()[cell]:
            raise InputError(source, f"{list(t.start_xy_m)} is inside an obstacle", key=key)
        if not region[cell]:
            raise InputError(source, f"{list(t.start_xy_m)} is not reachable by the robots",
                             key=key)
    free = int((region & m.passable()).sum())
    if free < len(spec.agents) + 1 + len(spec.extra_targets):
        raise InputError(source, "too little free space for the robots and the target",
                         key="world")


def _target_spec(t: TargetModel) -> TargetSpec:
    return TargetSpec(
        t.motion,
        None if t.start_xy_m == "random" else (float(t.start_xy_m[0]), float(t.start_xy_m[1])),
        float(t.speed_mps),
        None if t.heading_rad == "random" else float(t.heading_rad),
        t.min_start_distance_m,
        float(t.view_range_m),
        None if t.score is None else float(t.score.mean),
        0.15 if t.score is None else float(t.score.sigma),
    )


def scenario_from_dict(data: Any, *, source: str = "<memory>", base_dir: Path | None = None,
                       default_id: str | None = None) -> ScenarioSpec:
    """Validate a parsed scenario mapping (the keys: :mod:`teamsearch.sim.schema`).

    Args:
        data: the parsed YAML.
        source: the file name used in error messages.
        base_dir: folder that relative map paths start from (default: the current one).
        default_id: id when the data has none.

    Raises:
        InputError: naming ``source``, the key path and the reason.
    """
    if not isinstance(data, dict):
        raise InputError(source, f"a scenario must be a mapping, got {type(data).__name__}")
    try:
        model = ScenarioModel.model_validate(data)
    except ValidationError as e:
        raise input_error_from_validation(source, e) from None
    base = Path.cwd() if base_dir is None else base_dir
    true_map, ref = _load_world(model.world, model.resolution_m, base, source)
    agents_raw = _resolve_agents(model)
    agents = _check_agents(source, agents_raw)
    order = [agents_raw.index(a) for a in agents]
    planner_keys = {f.name for f in dataclasses.fields(PlannerConfig)}
    for k in model.planner:
        if k not in planner_keys:
            known = ", ".join(sorted(planner_keys))
            raise InputError(source, f"unknown key; planner keys: {known}", key=f"planner.{k}")
    try:
        planner = PlannerConfig(**model.planner)
    except (TypeError, ValueError) as e:
        bad = next((k for k in model.planner if k in str(e)), None)
        raise InputError(source, str(e), key=f"planner.{bad}" if bad else "planner") from None
    if model.belief_motion is not None:
        bm = model.belief_motion
        motion = MotionSpec(bm.model, bm.sigma_m, bm.vx_mps, bm.vy_mps, bm.speed_sigma_mps)
    elif model.target.motion == "static":
        motion = MotionSpec("static", 0.0)
    else:
        motion = MotionSpec("random-walk", speed_sigma_mps=max(model.target.speed_mps, 0.05))
    target = _target_spec(model.target)
    st = model.start
    start = StartSpec(
        st.mode,
        None if st.entry_xy_m == "random" else (float(st.entry_xy_m[0]),
                                                float(st.entry_xy_m[1])),
        float(st.gap_m),
        float(st.min_target_distance_m),
    )
    if model.prior == "unknown":
        search_mask = np.ones(true_map.shape, dtype=bool)
    else:
        search_mask = ~true_map.occupied_mask
    search_mask.setflags(write=False)
    decay = model.decay_half_life_s
    if model.mode == "continuous" and decay is None:
        decay = 30.0
    resolved = _jsonable(model.model_dump(mode="python"))
    resolved["agents"] = [_jsonable(a.__dict__) for a in agents]
    resolved.pop("agents_count", None)
    resolved.pop("agent_defaults", None)
    resolved["planner"] = _jsonable(dict(planner.__dict__))
    resolved["belief_motion"] = _jsonable(dict(motion.__dict__))
    resolved["decay_half_life_s"] = decay
    resolved["start"] = _jsonable(dict(start.__dict__))
    resolved["map"] = {"shape": list(true_map.shape), "resolution_m": true_map.frame.resolution_m,
                       "origin_m": [true_map.frame.origin_x_m, true_map.frame.origin_y_m]}
    spec = ScenarioSpec(
        id=model.id or default_id or Path(source).stem,
        source=source,
        description=model.description,
        world=ref,
        true_map=true_map,
        search_mask=search_mask,
        agents=agents,
        target=target,
        belief_motion=motion,
        prior=model.prior,
        mode=model.mode,
        max_time_s=model.max_time_s,
        dt_s=model.dt_s,
        replan_period_s=model.replan_period_s,
        decay_half_life_s=decay,
        planner=planner,
        control=ControlSpec(**model.control.model_dump()),
        resolved=resolved,
        search=SearchSpec(**model.search.model_dump()),
        start=start,
        extra_targets=tuple(_target_spec(t) for t in (model.targets or [])[1:]),
        goal=model.goal,
        crowd=CrowdSpec(model.crowd.count, model.crowd.motion, float(model.crowd.speed_mps),
                        float(model.crowd.look_alike.mean_score),
                        float(model.crowd.look_alike.sigma)),
    )
    _check_geometry(source, spec, order)
    if not math.isfinite(spec.max_time_s / spec.dt_s) or spec.max_time_s / spec.dt_s > 1e7:
        raise InputError(source, "max_time_s / dt_s is more than 10^7 steps", key="max_time_s")
    return spec


def load_scenario(path: str | os.PathLike[str], *, default_id: str | None = None) -> ScenarioSpec:
    """Read and validate a scenario YAML file.

    Relative ``world.map`` paths start from the file's folder.

    Raises:
        InputError: the file is missing, is not YAML, or any key is wrong (named).
    """
    p = Path(path)
    data = parse_yaml(read_text(p), str(p))
    return scenario_from_dict(data, source=str(p), base_dir=p.parent, default_id=default_id)


def scenario_from_map(
    path: str | os.PathLike[str],
    *,
    agents: int = 3,
    resolution_m: float | None = None,
    mode: Literal["one-time", "continuous"] = "one-time",
    max_time_s: float = 300.0,
) -> ScenarioSpec:
    """A scenario on any map file, with ``agents`` default robots and a static target.

    The robots (:data:`AGENT_DEFAULTS`) and the target are placed at random reachable free
    cells from the run's seed.
    """
    p = Path(path)
    data: dict[str, Any] = {
        "id": p.stem,
        "description": f"{agents} default robots on {p.name}",
        "world": {"map": str(p.resolve())},
        "agents_count": int(agents),
        "mode": mode,
        "max_time_s": float(max_time_s),
    }
    if resolution_m is not None:
        data["resolution_m"] = float(resolution_m)
    return scenario_from_dict(data, source=str(p), base_dir=p.parent)
