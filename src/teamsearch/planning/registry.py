"""Planners by name, so the simulator, CLI and ROS node can pick one from a config string.

Built in: ``hierarchical`` (the default team planner), ``paper`` (the paper's Algorithm 1 as
first implemented here: :meth:`PlannerConfig.paper`), ``independent``, ``nearest-frontier``,
``coordinated-frontier``, ``random-frontier`` and ``lawnmower``. A user adds their own with
:func:`register_planner`; any object with a ``name`` and a ``plan(view, robots, rng)`` method
satisfies the :class:`~teamsearch.planning.types.Planner` protocol.

>>> "hierarchical" in available_planners()
True
>>> make_planner("lawnmower").name
'lawnmower'
"""

from __future__ import annotations

import re
from collections.abc import Callable

from teamsearch.errors import InputError
from teamsearch.planning.baselines import (
    CoordinatedFrontierPlanner,
    LawnmowerPlanner,
    NearestFrontierPlanner,
    RandomFrontierPlanner,
)
from teamsearch.planning.hierarchical import HierarchicalPlanner
from teamsearch.planning.types import Planner, PlannerConfig

__all__ = ["PlannerFactory", "available_planners", "make_planner", "register_planner"]

PlannerFactory = Callable[[PlannerConfig], Planner]
"""Builds a planner from a :class:`PlannerConfig`."""

POLICY_PREFIX = "policy:"
"""``policy:PATH`` names an ONNX policy file (see :mod:`teamsearch.planning.policy`)."""
_NAME = re.compile(r"^[a-z0-9][a-z0-9_.-]*$")
_REGISTRY: dict[str, PlannerFactory] = {}


def register_planner(name: str, factory: PlannerFactory, *, replace: bool = False) -> None:
    """Register ``factory`` under ``name`` (lower-case letters, digits, ``-``, ``_``, ``.``).

    Raises:
        ValueError: the name is malformed, or taken and ``replace`` is False.
    """
    if not _NAME.match(name):
        raise ValueError(f"planner name must match {_NAME.pattern}, got {name!r}")
    if name in _REGISTRY and not replace:
        raise ValueError(f"planner {name!r} is already registered (pass replace=True)")
    _REGISTRY[name] = factory


def available_planners() -> tuple[str, ...]:
    """The registered names, sorted."""
    return tuple(sorted(_REGISTRY))


def make_planner(name: str, config: PlannerConfig | None = None, *,
                 source: str = "planner") -> Planner:
    """A new planner ``name`` built with ``config`` (default :class:`PlannerConfig`).

    Args:
        name: a registered name, or ``policy:PATH`` (an ONNX policy file, or the name of a
            policy shipped in ``teamsearch/data/policies``).
        config: planner options.
        source: where the name came from, for the error message (a file, ``--planner``).

    Raises:
        InputError: ``name`` is not registered (the message lists the available names), or
            its policy file is missing or unusable.
        TypeError: the factory did not return a :class:`Planner`.
    """
    if name.startswith(POLICY_PREFIX):  # policy:PATH.onnx or policy:<shipped policy>
        from teamsearch.planning.policy import PolicyPlanner, policy_path

        return PolicyPlanner(policy_path(name[len(POLICY_PREFIX):]), config, name=name)
    if name not in _REGISTRY:
        raise InputError(
            source, f"unknown planner {name!r}; available: {', '.join(available_planners())}",
            key="planner",
        )
    planner = _REGISTRY[name](config or PlannerConfig())
    if not isinstance(planner, Planner):
        raise TypeError(f"factory of planner {name!r} returned {type(planner).__name__}, "
                        "which lacks name/plan()")
    return planner


def _builtin() -> None:
    register_planner("hierarchical", lambda c: HierarchicalPlanner(c))
    register_planner("paper", lambda c: HierarchicalPlanner(c.as_paper(), name="paper"))
    register_planner(
        "independent", lambda c: HierarchicalPlanner(c, coordinate=False, name="independent")
    )
    register_planner("nearest-frontier", lambda c: NearestFrontierPlanner(c))
    register_planner("coordinated-frontier", lambda c: CoordinatedFrontierPlanner(c))
    register_planner("random-frontier", lambda c: RandomFrontierPlanner(c))
    register_planner("lawnmower", lambda c: LawnmowerPlanner(c))


_builtin()
