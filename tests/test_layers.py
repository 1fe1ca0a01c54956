"""The import graph of ``src/teamsearch`` points one way (docs/ARCHITECTURE.md, "Layers").

Every ``import`` / ``from ... import`` of a teamsearch module, at module level or inside a
function, is parsed with :mod:`ast` (nothing is imported); a module may import its own layer and
the layers below it, never one above.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "teamsearch"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "fileio", "validation"),  # shared utilities every layer may use
    ("geometry",),
    ("maps",),
    ("sensing",),
    ("belief",),
    ("planning",),
    ("control",),
    ("session",),
    ("sim",),
    ("experiments",),
    ("envs",),  # Gymnasium / PettingZoo environments over the simulator
    ("cli", "viz", "ros", "record"),  # the adapters
)
"""Lowest first, as docs/ARCHITECTURE.md lists them."""

ROOT = ("__init__", "__main__")
"""The package's own entry points sit above every layer."""

RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def _layer(dotted: str) -> str:
    """``teamsearch.sim.config`` → ``sim``; ``teamsearch.__init__`` → ``__init__``."""
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _module_name(path: Path) -> str:
    """``src/teamsearch/sim/__init__.py`` → ``teamsearch.sim.__init__`` (so that the package a
    relative import starts from is always the name less its last part)."""
    return ".".join(path.relative_to(SRC.parent).with_suffix("").parts)


def imported_modules(source: str, module: str) -> list[tuple[int, str]]:
    """``(line, dotted name)`` of every teamsearch module the source imports."""
    package = module.rsplit(".", 1)[0]
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.startswith("teamsearch")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # a relative import: resolve it against the package
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join([*base, *([node.module] if node.module else [])])
            else:
                name = node.module or ""
            if name == "teamsearch" or name.startswith("teamsearch."):
                if name == "teamsearch":  # `from teamsearch import sim`: the modules among
                    # the names (the root package's own names, ``__version__``, belong to none)
                    out += [(node.lineno, f"teamsearch.{a.name}") for a in node.names
                            if (SRC / a.name).is_dir() or (SRC / f"{a.name}.py").is_file()]
                else:
                    out.append((node.lineno, name))
    return out


def upward_imports(source: str, module: str) -> list[str]:
    """The imports of ``module`` that reach a layer above its own, one line each."""
    own = _layer(module)
    if own in ROOT:
        return []
    bad = []
    for line, name in imported_modules(source, module):
        target = _layer(name)
        if target in ROOT or RANK[target] > RANK[own]:
            bad.append(f"{module}:{line} ({own}) imports {name} ({target})")
    return bad


MODULES = sorted(SRC.rglob("*.py"))


def test_every_module_belongs_to_a_layer() -> None:
    unplaced = {_layer(_module_name(p)) for p in MODULES} - set(RANK) - set(ROOT)
    assert not unplaced, f"add {sorted(unplaced)} to LAYERS (and to docs/ARCHITECTURE.md)"


def test_no_module_imports_a_layer_above_it() -> None:
    bad = [b for p in MODULES
           for b in upward_imports(p.read_text(encoding="utf-8"), _module_name(p))]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize(
    ("source", "module", "found"),
    [
        ("from teamsearch.sim.specs import AgentSpec", "teamsearch.maps.region", True),
        ("def f():\n    import teamsearch.planning.paths", "teamsearch.sensing.raycast", True),
        ("from teamsearch import sim", "teamsearch.control.dwa", True),
        ("from ..sim import specs", "teamsearch.planning.region", True),
        ("from teamsearch.maps.grid import OccupancyMap", "teamsearch.planning.region", False),
        ("from teamsearch.control.dwa import DWAConfig", "teamsearch.control.controller", False),
        ("from teamsearch.errors import InputError", "teamsearch.geometry.frame", False),
        ("import numpy as np", "teamsearch.geometry.frame", False),
        ("from teamsearch import __version__", "teamsearch.cli", False),
    ],
)
def test_the_check_sees_upward_imports(source: str, module: str, found: bool) -> None:
    assert bool(upward_imports(source, module)) is found
