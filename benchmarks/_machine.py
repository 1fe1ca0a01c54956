"""The machine a benchmark ran on: every benchmark script prints this with its figures."""

from __future__ import annotations

import os
import platform
from pathlib import Path

import numba
import numpy as np


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo, or what :mod:`platform` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def load_average() -> str:
    """The 1/5/15-minute load averages (the machine is shared: figures depend on them)."""
    if not hasattr(os, "getloadavg"):
        return "n/a"
    return ", ".join(f"{x:.1f}" for x in os.getloadavg())


def machine_line() -> str:
    """One line: platform, CPU, cores, Python/numpy/numba versions and the load average."""
    return (
        f"{platform.platform()} | {cpu_model()} | {os.cpu_count()} cores | python "
        f"{platform.python_version()} | numpy {np.__version__} | numba {numba.__version__}"
        f" | load average {load_average()}"
    )


def machine_lines() -> list[str]:
    """The same facts as a markdown bullet list."""
    return [
        f"- platform: {platform.platform()}",
        f"- CPU: {cpu_model()}, {os.cpu_count()} logical cores (load average {load_average()})",
        f"- python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}",
    ]
