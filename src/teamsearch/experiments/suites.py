"""Versioned benchmark suites: worlds × team sizes × start modes × planners, split by world.

A suite is package data, ``teamsearch/data/suites/<id>.yaml``, validated when loaded (unknown
keys, bad values, a world in both halves, quick worlds outside the ``tune`` half are one
:class:`~teamsearch.errors.InputError` naming the file and the key). Its id ends in ``-v<N>``:
a suite never changes under the same id.

Each world of a suite is a scenario (a registered id or an inline scenario mapping) in one
half of the split: ``tune`` (tune planners on it) or ``report`` (the only figures to report).
The suite expands into *cells* ``(world, start mode, team sizes)``; a cell's scenario
reference is ``<suite>/<world>/<start>`` (e.g. ``quality-v1/house-5c4be7/entry``), which
:func:`teamsearch.experiments.episode.resolve_scenario` (and so ``teamsearch run`` and
``teamsearch bench``) accepts like a scenario id.

>>> s = get_suite("quality-v1")
>>> sorted({w.split for w in s.worlds})
['report', 'tune']
>>> s.select(split="report").cells[0].ref
'quality-v1/house-5c4be7/entry'
"""

from __future__ import annotations

import functools
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from teamsearch.errors import InputError
from teamsearch.fileio import parse_yaml, read_text
from teamsearch.sim.loading import scenario_from_dict
from teamsearch.sim.specs import ScenarioSpec
from teamsearch.validation import input_error_from_validation

__all__ = [
    "SUITE_DIR",
    "Suite",
    "SuiteCell",
    "SuiteSelection",
    "SuiteWorld",
    "cell_scenario",
    "get_suite",
    "list_suites",
    "load_suite",
    "parse_cell_ref",
]

SUITE_DIR = Path(__file__).resolve().parent.parent / "data" / "suites"
"""Folder of the built-in suite YAML files."""

Split = Literal["tune", "report"]
StartMode = Literal["entry", "random"]
_NAME = r"^[a-z0-9][a-z0-9._-]*$"
_ID = r"^[a-z0-9][a-z0-9._-]*-v[0-9]+$"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


Sizes = list[int]


class _WorldModel(_Strict):
    name: str = Field(pattern=_NAME, max_length=60)
    split: Split
    scenario: str | dict[str, Any]
    agents: Sizes | None = Field(default=None, min_length=1)


class _QuickModel(_Strict):
    worlds: list[str] = Field(min_length=1)
    agents: Sizes | None = Field(default=None, min_length=1)
    starts: list[StartMode] | None = Field(default=None, min_length=1)
    episodes: int = Field(ge=1, le=100_000)
    planners: list[str] | None = Field(default=None, min_length=1)


class _SuiteModel(_Strict):
    id: str = Field(pattern=_ID, max_length=100)
    description: str = ""
    planners: list[str] = Field(min_length=1)
    frontier_baselines: list[str] = Field(default_factory=list)
    agents: Sizes = Field(min_length=1)
    starts: list[StartMode] = Field(min_length=1)
    episodes: int = Field(ge=1, le=100_000)
    seed: int = Field(default=0, ge=0)
    quick: _QuickModel
    worlds: list[_WorldModel] = Field(min_length=1)

    @model_validator(mode="after")
    def _consistent(self) -> _SuiteModel:
        names = [w.name for w in self.worlds]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"world names must be unique (each world in one half), "
                             f"repeated: {dup}")
        for sizes in [self.agents, self.quick.agents or [], *(w.agents or [] for w in self.worlds)]:
            if any(n < 1 for n in sizes) or len(set(sizes)) != len(sizes):
                raise ValueError(f"team sizes must be distinct whole numbers >= 1, got {sizes}")
        for p in self.frontier_baselines:
            if p not in self.planners:
                raise ValueError(f"frontier baseline {p!r} is not one of the planners")
        split = {w.name: w.split for w in self.worlds}
        for n in self.quick.worlds:
            if n not in split:
                raise ValueError(f"quick world {n!r} is not a world of the suite")
            if split[n] != "tune":
                raise ValueError(f"quick world {n!r} is in the report half: quick is for tuning")
        return self


@dataclass(frozen=True)
class SuiteWorld:
    """One world of a suite.

    Attributes:
        name: short name, unique in the suite.
        split: ``tune`` or ``report``.
        scenario: a registered scenario id, or an inline scenario mapping.
        agents: its team sizes.
    """

    name: str
    split: Split
    scenario: str | Mapping[str, Any]
    agents: tuple[int, ...]


@dataclass(frozen=True)
class SuiteCell:
    """One world in one start mode, with its team sizes.

    Attributes:
        suite: the suite id.
        world: the world's name.
        split: its half.
        start: ``entry`` or ``random``.
        agents: team sizes to run.
    """

    suite: str
    world: str
    split: Split
    start: StartMode
    agents: tuple[int, ...]

    @property
    def ref(self) -> str:
        """The scenario reference ``<suite>/<world>/<start>``."""
        return f"{self.suite}/{self.world}/{self.start}"


@dataclass(frozen=True)
class SuiteSelection:
    """What a ``teamsearch bench --suite`` runs: cells, planners and episodes per cell."""

    suite: str
    split: Split | None
    quick: bool
    cells: tuple[SuiteCell, ...]
    planners: tuple[str, ...]
    episodes: int


@dataclass(frozen=True)
class Suite:
    """A validated suite (see the module docstring).

    Attributes:
        id: versioned id.
        description: one line.
        planners: planners compared (the first is the one under test).
        frontier_baselines: the planners whose best is the reference of the ratios.
        agents: default team sizes.
        starts: start modes.
        episodes: default episodes per cell and planner.
        seed: default bench seed.
        worlds: the worlds, in file order.
        quick: the quick variant's worlds, sizes, starts, episodes and planners.
        source: the file.
    """

    id: str
    description: str
    planners: tuple[str, ...]
    frontier_baselines: tuple[str, ...]
    agents: tuple[int, ...]
    starts: tuple[StartMode, ...]
    episodes: int
    seed: int
    worlds: tuple[SuiteWorld, ...]
    quick_worlds: tuple[str, ...]
    quick_agents: tuple[int, ...] | None
    quick_starts: tuple[StartMode, ...] | None
    quick_episodes: int
    quick_planners: tuple[str, ...] | None
    source: Path

    def world(self, name: str) -> SuiteWorld:
        """The world called ``name``; InputError listing the names if there is none."""
        for w in self.worlds:
            if w.name == name:
                return w
        raise InputError(str(self.source), f"no world {name!r}; worlds: "
                         f"{', '.join(w.name for w in self.worlds)}")

    def select(self, *, split: Split | None = None, quick: bool = False,
               agents: tuple[int, ...] | None = None, starts: tuple[str, ...] | None = None,
               ) -> SuiteSelection:
        """The cells of one half (``None``: both) or of the quick variant.

        Args:
            split: ``tune``, ``report`` or None for every world.
            quick: the quick variant (its worlds are all in ``tune``).
            agents: keep only these team sizes (a world keeps the ones it has).
            starts: keep only these start modes.

        Raises:
            InputError: ``--quick`` with ``--split report``, or nothing left to run.
        """
        if quick and split == "report":
            raise InputError("--quick", "the quick variant is for tuning (its worlds are in "
                             "the tune half); use --split report --episodes N instead")
        worlds = [w for w in self.worlds if split is None or w.split == split]
        sizes_default: tuple[int, ...] | None = None
        start_modes: tuple[StartMode, ...] = self.starts
        if quick:
            worlds = [self.world(n) for n in self.quick_worlds]
            sizes_default = self.quick_agents
            start_modes = self.quick_starts or self.starts
        cells: list[SuiteCell] = []
        for w in worlds:
            sizes = sizes_default or w.agents
            if agents is not None:
                sizes = tuple(n for n in sizes if n in agents)
            for st in start_modes:
                if starts is not None and st not in starts:
                    continue
                if sizes:
                    cells.append(SuiteCell(self.id, w.name, w.split, st, tuple(sizes)))
        if not cells:
            raise InputError("--suite", f"{self.id}: no world, team size and start mode left "
                             "to run with these options")
        planners = (self.quick_planners or self.planners) if quick else self.planners
        episodes = self.quick_episodes if quick else self.episodes
        return SuiteSelection(self.id, split, quick, tuple(cells), planners, episodes)


def load_suite(path: Path) -> Suite:
    """Read and validate a suite file.

    Raises:
        InputError: naming the file, the key path and the reason.
    """
    data = parse_yaml(read_text(path), str(path))
    if not isinstance(data, dict):
        raise InputError(str(path), "a suite must be a mapping")
    try:
        m = _SuiteModel.model_validate(data)
    except ValidationError as e:
        raise input_error_from_validation(str(path), e) from None
    if m.id != path.stem:
        raise InputError(str(path), f"the id {m.id!r} must be the file name {path.stem!r}",
                         key="id")
    q = m.quick
    return Suite(
        id=m.id,
        description=m.description,
        planners=tuple(m.planners),
        frontier_baselines=tuple(m.frontier_baselines),
        agents=tuple(m.agents),
        starts=tuple(m.starts),
        episodes=m.episodes,
        seed=m.seed,
        worlds=tuple(SuiteWorld(w.name, w.split, w.scenario,
                                tuple(w.agents) if w.agents else tuple(m.agents))
                     for w in m.worlds),
        quick_worlds=tuple(q.worlds),
        quick_agents=tuple(q.agents) if q.agents else None,
        quick_starts=tuple(q.starts) if q.starts else None,
        quick_episodes=q.episodes,
        quick_planners=tuple(q.planners) if q.planners else None,
        source=path,
    )


def list_suites() -> tuple[str, ...]:
    """The ids of the built-in suites, sorted."""
    return tuple(sorted(p.stem for p in SUITE_DIR.glob("*.yaml")))


@functools.lru_cache(maxsize=8)
def get_suite(suite_id: str) -> Suite:
    """A built-in suite by id (loaded once per process).

    Raises:
        InputError: an unknown id (the known ones listed), or an invalid file.
    """
    path = SUITE_DIR / f"{suite_id}.yaml"
    if not re.match(_ID, suite_id) or not path.is_file():
        raise InputError("--suite", f"unknown suite {suite_id!r}; known: "
                         f"{', '.join(list_suites())}")
    return load_suite(path)


def parse_cell_ref(ref: str) -> tuple[str, str, StartMode] | None:
    """``(suite, world, start)`` of a cell reference ``<suite>/<world>/<start>``, else None
    (the reference is not a suite cell: a scenario id or a file).

    >>> parse_cell_ref("quality-v1/paper-13m/entry")
    ('quality-v1', 'paper-13m', 'entry')
    >>> parse_cell_ref("paper-13m-3r-v1") is None
    True
    """
    parts = ref.split("/")
    if len(parts) != 3 or not re.match(_ID, parts[0]) or parts[2] not in ("entry", "random"):
        return None
    if not (SUITE_DIR / f"{parts[0]}.yaml").is_file():
        return None
    start: StartMode = "entry" if parts[2] == "entry" else "random"
    return parts[0], parts[1], start


def world_scenario(suite: Suite, world: SuiteWorld) -> ScenarioSpec:
    """The scenario of a suite world, with its own start mode (see :func:`cell_scenario`)."""
    if isinstance(world.scenario, str):
        from teamsearch.sim.scenarios import get_scenario

        return get_scenario(world.scenario)
    index = suite.worlds.index(world)
    return scenario_from_dict(dict(world.scenario),
                              source=f"{suite.source}: worlds[{index}].scenario",
                              base_dir=suite.source.parent,
                              default_id=f"{suite.id}/{world.name}")


def cell_scenario(ref: str) -> ScenarioSpec:
    """The scenario of a cell reference ``<suite>/<world>/<start>``, with that start mode
    and the reference as its id (its own team size: apply a size with
    :func:`teamsearch.experiments.episode.with_team_size`).

    Raises:
        InputError: not a cell reference, an unknown world, or a world that does not load.
    """
    parsed = parse_cell_ref(ref)
    if parsed is None:
        raise InputError(ref, "not a suite cell <suite>/<world>/<entry|random>")
    suite_id, name, start = parsed
    suite = get_suite(suite_id)
    spec = world_scenario(suite, suite.world(name)).with_start_mode(start)
    return spec.with_overrides(id=ref)
