"""Experiments: Monte Carlo benchmarks of planners and team sizes (paired, resumable).

- :mod:`teamsearch.experiments.bench`: tasks, seeds, the resumable driver, group statistics.
- :mod:`teamsearch.experiments.results`: the crash-safe ``results.csv``.
- :mod:`teamsearch.experiments.stats`: mean, median and Student t intervals.
- :mod:`teamsearch.experiments.episode`: scenario references, team-size overrides, one task.
- :mod:`teamsearch.experiments.distributed`: the Dask backend (the only module importing dask).
"""

from teamsearch.experiments.bench import (
    BenchOutcome,
    BenchSettings,
    BenchTask,
    ProcessBackend,
    SerialBackend,
    bench_tasks,
    episode_seed,
    run_bench,
    summarize_rows,
)
from teamsearch.experiments.stats import SampleSummary, summarize

__all__ = [
    "BenchOutcome",
    "BenchSettings",
    "BenchTask",
    "ProcessBackend",
    "SampleSummary",
    "SerialBackend",
    "bench_tasks",
    "episode_seed",
    "run_bench",
    "summarize",
    "summarize_rows",
]
