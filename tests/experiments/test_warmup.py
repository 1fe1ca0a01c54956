"""``teamsearch warm-up``: it fills numba's on-disk cache so that a later run compiles nothing."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from teamsearch.experiments.warmup import warm_up, warm_up_scenarios
from teamsearch.planning import available_planners

# A later process: run registered scenarios with every planner while counting numba
# compilations (numba's event API reports a compile, never a load from the cache).
_COUNT_COMPILES = """
from numba.core import event
from teamsearch.experiments.episode import resolve_scenario
from teamsearch.planning import available_planners
from teamsearch.sim.simulator import Simulator

compiled = []
class Listener(event.Listener):
    def on_start(self, ev): pass
    def on_end(self, ev): compiled.append(ev.data["dispatcher"].py_func.__qualname__)
event.register("numba:compile", Listener())
for scenario in ("paper-13m-3r-v1", "paper-13m-3r-continuous-v1", "apartment-2r-v1"):
    spec = resolve_scenario(scenario, max_time_s=12.0)
    for planner in available_planners():
        Simulator(spec, planner, 3).run()
print("compiled", len(compiled), sorted(set(compiled)))
"""


@pytest.mark.timeout(900)  # a whole warm-up on an empty cache: about a minute of CPU, idle
def test_warm_up_fills_the_cache_so_later_runs_compile_nothing(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}
    warm = subprocess.run(
        [sys.executable, "-m", "teamsearch", "warm-up"],
        env=env, capture_output=True, text=True, timeout=1800, check=False,
    )
    assert warm.returncode == 0, warm.stderr
    m = re.search(r"warm-up: (\d+) kernel specialisations compiled, (\d+) short episodes",
                  warm.stdout)
    assert m is not None, warm.stdout
    assert int(m.group(1)) > 0  # an empty cache: everything had to be compiled
    index_files = list((tmp_path / "numba-cache").rglob("*.nbi"))
    names = " ".join(p.name for p in index_files)
    for kernel in ("search_jps", "dijkstra_buckets", "_visible_kernel", "_dwa_select"):
        assert kernel in names, names

    later = subprocess.run(
        [sys.executable, "-c", _COUNT_COMPILES],
        env=env, capture_output=True, text=True, timeout=1800, check=False,
    )
    assert later.returncode == 0, later.stderr
    assert later.stdout.strip().startswith("compiled 0 "), later.stdout


def test_warm_up_runs_every_planner_and_once_per_process() -> None:
    planners = {p for _, names in warm_up_scenarios() for p in names}
    assert planners == set(available_planners())
    first = warm_up()
    assert first.episodes == sum(len(names) for _, names in warm_up_scenarios())
    again = warm_up()
    assert again is first  # the second call does nothing
