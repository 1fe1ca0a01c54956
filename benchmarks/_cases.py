"""Load a test module's scenario into a benchmark (the scenario lives with its test; a
benchmark loads it rather than copies it)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[1]


def load_ros_case(test_file: str, name: str) -> ModuleType:
    """The module ``tests/ros/<test_file>``, importable helpers of tests/ros on the path."""
    sys.path.insert(0, str(REPO / "tests" / "ros"))
    spec = importlib.util.spec_from_file_location(name, REPO / "tests" / "ros" / test_file)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
