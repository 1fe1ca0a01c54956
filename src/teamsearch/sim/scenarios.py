"""A versioned registry of scenarios, in the style of Gymnasium's ``make("CartPole-v1")``.

Ids end in ``-v<N>``; a scenario's behaviour never changes under the same id — a change gets a
new version. The built-in scenarios are package-data YAML files
(``teamsearch/data/scenarios/<id>.yaml``) validated by the same schema as a user's file
(:func:`teamsearch.sim.loading.load_scenario`). Those on real maps name them relative to the
shared data folder (:func:`teamsearch.sim.loading.data_dir`), resolved when loaded.

>>> "paper-13m-3r-v1" in list_scenarios()
True
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import yaml

from teamsearch.errors import InputError
from teamsearch.sim.loading import load_scenario
from teamsearch.sim.specs import ScenarioSpec

__all__ = [
    "ScenarioEntry",
    "get_scenario",
    "list_scenarios",
    "register_scenario",
    "resolve_scenario",
    "scenario_entries",
    "scenario_entry",
]

_ID = re.compile(r"^[a-z0-9][a-z0-9._-]*-v[0-9]+$")
SCENARIO_DIR = Path(__file__).resolve().parent.parent / "data" / "scenarios"
"""Folder of the built-in scenario YAML files."""


@dataclass(frozen=True)
class ScenarioEntry:
    """A registered scenario, not yet loaded.

    Attributes:
        id: versioned id, ``name-vN``.
        description: one line.
        requires_data: True when it needs the shared data folder.
        path: its YAML file, or None for one registered by a factory.
    """

    id: str
    description: str
    requires_data: bool
    path: Path | None = None


_entries: dict[str, ScenarioEntry] = {}
_factories: dict[str, Callable[[], ScenarioSpec]] = {}
_cache: dict[str, ScenarioSpec] = {}


def register_scenario(
    scenario_id: str,
    source: Path | str | Callable[[], ScenarioSpec],
    *,
    description: str = "",
    requires_data: bool = False,
    overwrite: bool = False,
) -> ScenarioEntry:
    """Register a scenario under a versioned id.

    Args:
        scenario_id: ``name-vN`` (lower case, digits, ``.``, ``_``, ``-``).
        source: a scenario YAML path, or a zero-argument factory returning a
            :class:`ScenarioSpec`.
        description: one line shown by ``teamsearch scenarios``.
        requires_data: the scenario needs the shared data folder.
        overwrite: replace an existing registration (otherwise a ValueError).

    >>> e = register_scenario("doc-example-v1", SCENARIO_DIR / "demo-3r-v1.yaml")
    >>> e.id, e.requires_data
    ('doc-example-v1', False)
    >>> _ = _entries.pop("doc-example-v1")
    """
    if not _ID.match(scenario_id):
        raise ValueError(f"scenario id {scenario_id!r} must look like 'name-v1'")
    if scenario_id in _entries and not overwrite:
        raise ValueError(f"scenario {scenario_id!r} is already registered")
    if callable(source):
        entry = ScenarioEntry(scenario_id, description, requires_data, None)
        _factories[scenario_id] = source
    else:
        entry = ScenarioEntry(scenario_id, description, requires_data, Path(source))
        _factories.pop(scenario_id, None)
    _entries[scenario_id] = entry
    _cache.pop(scenario_id, None)
    return entry


def list_scenarios() -> tuple[str, ...]:
    """The registered ids, sorted."""
    return tuple(sorted(_entries))


def scenario_entries() -> tuple[ScenarioEntry, ...]:
    """Every registered :class:`ScenarioEntry`, sorted by id."""
    return tuple(_entries[k] for k in sorted(_entries))


def scenario_entry(scenario_id: str) -> ScenarioEntry:
    """The entry of ``scenario_id``; InputError listing the known ids if unknown."""
    try:
        return _entries[scenario_id]
    except KeyError:
        raise InputError(
            "scenario", f"unknown scenario {scenario_id!r}; known: {', '.join(list_scenarios())}"
        ) from None


def get_scenario(scenario_id: str) -> ScenarioSpec:
    """Load (once, then cached) and validate a registered scenario.

    Raises:
        InputError: unknown id, a missing shared data folder, or an invalid definition.
    """
    entry = scenario_entry(scenario_id)
    spec = _cache.get(scenario_id)
    if spec is None:
        if entry.path is None:
            spec = _factories[scenario_id]()
        else:
            spec = load_scenario(entry.path, default_id=scenario_id)
            if spec.id != scenario_id:
                spec = spec.with_overrides(id=scenario_id)
        _cache[scenario_id] = spec
    return spec


def resolve_scenario(name: str, *, agents: int | None = None,
                     resolution_m: float | None = None) -> ScenarioSpec:
    """A registered id, a scenario YAML file, or any map file (random placement).

    This is what ``teamsearch run SCENARIO|MAP|FILE.yaml`` accepts. ``agents`` sets the team
    size for a bare map (default 3); for a scenario it must be None or match.
    ``resolution_m`` is the cell side for a bare map (needed for a plain image; for other
    maps a whole multiple of their cells, to downsample); a scenario sets its own.
    """
    from teamsearch.sim.loading import scenario_from_map

    def no_resolution() -> None:
        if resolution_m is not None:
            raise InputError("--resolution", f"applies to a map file, not to the scenario "
                             f"{name!r} (set resolution_m in a scenario file instead)")

    if name in _entries:
        no_resolution()
        spec = get_scenario(name)
    else:
        p = Path(name)
        if not p.exists():
            raise InputError(name, "neither a registered scenario nor an existing file; "
                             f"known scenarios: {', '.join(list_scenarios())}")
        is_scenario = False
        if p.suffix in (".yaml", ".yml"):
            try:
                head = yaml.safe_load(p.read_text(encoding="utf-8"))
            except (OSError, yaml.YAMLError):
                head = None
            is_scenario = isinstance(head, dict) and "world" in head
        if not is_scenario:
            return scenario_from_map(p, agents=3 if agents is None else agents,
                                     resolution_m=resolution_m)
        no_resolution()
        spec = load_scenario(p)
    if agents is not None and agents != len(spec.agents):
        raise InputError(name, f"the scenario defines {len(spec.agents)} agents, not {agents}",
                         key="--agents")
    return spec


def _register_builtins() -> None:
    for path in sorted(SCENARIO_DIR.glob("*.yaml")):
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except yaml.YAMLError as e:  # a broken package file is a bug, say where
            raise RuntimeError(f"{path}: {e}") from e
        world = data.get("world", {}) if isinstance(data, dict) else {}
        register_scenario(
            path.stem,
            path,
            description=str(data.get("description", "")),
            requires_data=isinstance(world, dict) and "data_map" in world,
        )


_register_builtins()
