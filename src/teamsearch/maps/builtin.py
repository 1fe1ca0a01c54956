"""Worlds shipped with the package (``teamsearch/data/worlds/*.yaml``), loaded by name.

``paper-13m``, ``paper-25m`` and ``paper-35m`` are rectangular areas with rectangular
obstacles like the simulation setups of Kim, Gupta & Sentis (Fig. 4), at 0.25 m per cell
(52², 100² and 140² cells); ``apartment-20x10`` is a 20 m × 10 m apartment like their
experiment (a hallway along the south side, four rooms, 1.2 m doors) at 0.1 m (200 × 100).
Every free region of every world is one connected component after inflating obstacles by
0.25 m (8-connected moves without corner cutting).

>>> builtin_world_names()
('apartment-20x10', 'paper-13m', 'paper-25m', 'paper-35m')
>>> builtin_map("paper-13m").shape
(52, 52)
"""

from __future__ import annotations

import functools
from importlib import resources
from importlib.resources.abc import Traversable

import yaml

from teamsearch.errors import InputError
from teamsearch.maps.grid import OccupancyMap
from teamsearch.maps.world import WorldSpec, parse_world_spec, world_map

BUILTIN_PREFIX: str = "builtin:"
"""``load_map("builtin:paper-13m")`` loads a built-in world."""


def _worlds_dir() -> Traversable:
    return resources.files("teamsearch") / "data" / "worlds"


@functools.cache
def builtin_world_names() -> tuple[str, ...]:
    """Names of the embedded worlds, sorted."""
    names = (
        entry.name[: -len(".yaml")]
        for entry in _worlds_dir().iterdir()
        if entry.is_file() and entry.name.endswith(".yaml")
    )
    return tuple(sorted(names))


def builtin_world_spec(name: str) -> WorldSpec:
    """The :class:`WorldSpec` of an embedded world (parsed once; specs are immutable).

    Raises:
        InputError: for an unknown name (the message lists the known ones).
    """
    names = builtin_world_names()
    if name not in names:
        reason = f"unknown built-in world; known: {', '.join(names)}"
        raise InputError(f"{BUILTIN_PREFIX}{name}", reason)
    return _parse_builtin(name)


@functools.cache
def _parse_builtin(name: str) -> WorldSpec:
    text = (_worlds_dir() / f"{name}.yaml").read_text(encoding="utf-8")
    return parse_world_spec(yaml.safe_load(text), f"{BUILTIN_PREFIX}{name}")


def builtin_map(name: str, resolution_m: float | None = None) -> OccupancyMap:
    """Rasterise an embedded world at ``resolution_m`` (default: the world's own).

    Raises:
        InputError: unknown name, or a resolution that does not divide the boundary.
    """
    return world_map(
        builtin_world_spec(name), resolution_m=resolution_m, source=f"{BUILTIN_PREFIX}{name}"
    )
