"""Monte Carlo benchmarks: every (scenario, planner, team size, episode), paired, resumable.

A bench is a grid of episodes. Episode ``k`` of a bench with seed ``S`` runs with the seed of
the ``k``-th child of ``numpy.random.SeedSequence(S)``, whatever its planner and team size, so
all planners meet the same target and start positions in episode ``k`` (a paired comparison)
and the results do not depend on how many workers run them, or in which order.

The driver :func:`run_bench` writes into one folder:

- ``bench.json``: the settings; a restart with the same settings resumes, one with more
  ``episodes`` (nothing else changed) extends the bench, any other is refused.
- ``results.csv``: one row per finished episode (:mod:`teamsearch.experiments.results`),
  appended durably as each episode finishes and sorted in task order at the end.
- ``summary.json``: per scenario × planner × team size, the statistics of
  :func:`summarize_rows` (written when every episode is done).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np

from teamsearch.errors import InputError, WorkerLostError
from teamsearch.experiments.quality import FACTORS, aggregate, compare, time_quantiles
from teamsearch.experiments.results import (
    KEY_COLUMNS,
    ResultsTable,
    Row,
    atomic_write_text,
    row_key,
    throughput,
)
from teamsearch.experiments.stats import success_rate, summarize
from teamsearch.sim.metrics import TimeDecomposition

T = TypeVar("T")
R = TypeVar("R")

WALL_CLOCK_COLUMNS: frozenset[str] = frozenset(
    {"wall_s", "plan_ms_median", "plan_ms_p95", "plan_ms_max", "plan_ms_mean", "cpu_s"}
)
"""Columns measured on a clock (wall or CPU): they differ between runs of the same seed."""


def episode_seed(seed: int, episode: int) -> int:
    """The seed of episode ``episode`` of a bench seeded with ``seed``.

    It is drawn from ``SeedSequence(seed).spawn(episode + 1)[episode]`` (equivalently the
    sequence with ``spawn_key=(episode,)``) as one 63-bit integer, so that it can be written in
    a CSV row and passed to any function that takes an ``int`` seed.

    >>> episode_seed(7, 0) == episode_seed(7, 0), episode_seed(7, 0) == episode_seed(7, 1)
    (True, False)
    """
    if seed < 0 or episode < 0:
        raise ValueError(f"seed and episode must be >= 0, got {seed}, {episode}")
    child = np.random.SeedSequence(seed).spawn(episode + 1)[episode]
    return int(child.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class BenchSettings:
    """What a bench runs; stored in ``bench.json`` so that a restart can be checked.

    Attributes:
        scenarios: scenario ids, map paths or scenario files, as given by the user.
        planners: planner names.
        agents: team sizes to run, or ``None`` for each scenario's own team.
        episodes: episodes per combination (> 0).
        seed: the bench seed (≥ 0).
        max_time_s: simulated time limit of an episode, ``None`` for the scenario's own.
        start: start mode of every scenario (``entry`` / ``random``), ``None`` for its own.
        resolution_m: cell side of bare map files, ``None`` for the file's own.
        mode: search mode of every scenario (``one-time`` / ``continuous`` / ``coverage``),
            ``None`` for its own.
        team_sizes: per scenario, its team sizes (a suite's cells; overrides ``agents``).
        suite: the suite these scenarios are the cells of, with its ``split`` and ``quick``
            (a record of what was asked for).
    """

    scenarios: tuple[str, ...]
    planners: tuple[str, ...]
    agents: tuple[int, ...] | None
    episodes: int
    seed: int
    max_time_s: float | None = None
    start: str | None = None
    resolution_m: float | None = None
    mode: str | None = None
    team_sizes: tuple[tuple[int, ...], ...] | None = None
    suite: str | None = None
    split: str | None = None
    quick: bool = False

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise InputError("bench", "at least one scenario is needed", key="scenarios")
        if not self.planners:
            raise InputError("bench", "at least one planner is needed", key="planners")
        if self.episodes <= 0:
            raise InputError("bench", f"must be > 0, got {self.episodes}", key="episodes")
        if self.seed < 0:
            raise InputError("bench", f"must be >= 0, got {self.seed}", key="seed")
        if self.agents is not None and (not self.agents or min(self.agents) <= 0):
            raise InputError("bench", f"team sizes must be > 0, got {self.agents}", key="agents")
        if self.max_time_s is not None and not self.max_time_s > 0:
            raise InputError("bench", f"must be > 0, got {self.max_time_s}", key="max_time_s")
        if self.start not in (None, "entry", "random"):
            raise InputError("bench", f"must be entry or random, got {self.start!r}", key="start")
        if self.resolution_m is not None and not self.resolution_m > 0:
            raise InputError("bench", f"must be > 0, got {self.resolution_m}", key="resolution_m")
        if self.mode not in (None, "one-time", "continuous", "coverage"):
            raise InputError("bench", f"must be one-time, continuous or coverage, got "
                             f"{self.mode!r}", key="mode")
        if self.team_sizes is not None and (
            len(self.team_sizes) != len(self.scenarios)
            or any(not s or min(s) <= 0 for s in self.team_sizes)
        ):
            raise InputError("bench", "one non-empty tuple of sizes > 0 per scenario",
                             key="team_sizes")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (lists for tuples)."""
        d = asdict(self)
        d["scenarios"] = list(self.scenarios)
        d["planners"] = list(self.planners)
        d["agents"] = None if self.agents is None else list(self.agents)
        d["team_sizes"] = None if self.team_sizes is None else [list(t) for t in self.team_sizes]
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], *, source: str = "bench.json") -> BenchSettings:
        """Inverse of :meth:`to_dict`; raises :class:`InputError` naming ``source``."""
        try:
            agents = d["agents"]
            return cls(
                scenarios=tuple(str(s) for s in d["scenarios"]),
                planners=tuple(str(p) for p in d["planners"]),
                agents=None if agents is None else tuple(int(a) for a in agents),
                episodes=int(d["episodes"]),
                seed=int(d["seed"]),
                max_time_s=None if d.get("max_time_s") is None else float(d["max_time_s"]),
                start=None if d.get("start") is None else str(d["start"]),
                resolution_m=None if d.get("resolution_m") is None else float(d["resolution_m"]),
                mode=None if d.get("mode") is None else str(d["mode"]),
                team_sizes=None if d.get("team_sizes") is None
                else tuple(tuple(int(n) for n in t) for t in d["team_sizes"]),
                suite=None if d.get("suite") is None else str(d["suite"]),
                split=None if d.get("split") is None else str(d["split"]),
                quick=bool(d.get("quick", False)),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(source, f"not a bench settings file ({exc!r})") from None


@dataclass(frozen=True)
class BenchTask:
    """One episode of a bench: picklable, so it can travel to a worker process or machine.

    Attributes:
        scenario: scenario id, map path or scenario file.
        planner: planner name.
        agents: team size.
        episode: episode index (0-based); with the bench seed it fixes :attr:`seed`.
        seed: the episode seed, :func:`episode_seed` of the bench seed and :attr:`episode`.
        max_time_s: simulated time limit, ``None`` for the scenario's own.
        override_agents: whether :attr:`agents` overrides the scenario's team size.
        start: start mode override (``entry`` / ``random``), ``None`` for the scenario's own.
        resolution_m: cell side of a bare map file, ``None`` for the file's own.
        mode: search mode override, ``None`` for the scenario's own.
    """

    scenario: str
    planner: str
    agents: int
    episode: int
    seed: int
    max_time_s: float | None = None
    override_agents: bool = True
    start: str | None = None
    resolution_m: float | None = None
    mode: str | None = None

    @property
    def key(self) -> tuple[str, str, int, int]:
        """``(scenario, planner, agents, episode)``, the identity of its results row."""
        return (self.scenario, self.planner, self.agents, self.episode)


def bench_tasks(
    settings: BenchSettings, team_size: Callable[[str], int] | None = None
) -> tuple[BenchTask, ...]:
    """Every episode of a bench, in a fixed order: scenario, team size, episode, planner.

    Args:
        settings: the bench.
        team_size: the scenario's own team size, used when neither ``settings.agents`` nor
            ``settings.team_sizes`` is set.

    Raises:
        ValueError: if ``settings.agents`` is ``None`` and no ``team_size`` is given.

    >>> s = BenchSettings(("a",), ("p", "q"), (1, 2), episodes=2, seed=0)
    >>> [t.key for t in bench_tasks(s)][:3]
    [('a', 'p', 1, 0), ('a', 'q', 1, 0), ('a', 'p', 1, 1)]
    >>> len(bench_tasks(s))
    8
    """
    seeds = [episode_seed(settings.seed, k) for k in range(settings.episodes)]
    tasks: list[BenchTask] = []
    for i, scenario in enumerate(settings.scenarios):
        sizes: tuple[int, ...]
        if settings.team_sizes is not None:
            sizes, override = settings.team_sizes[i], True
        elif settings.agents is None:
            if team_size is None:
                raise ValueError("team_size is needed when settings.agents is None")
            sizes, override = (team_size(scenario),), False
        else:
            sizes, override = settings.agents, True
        for n in sizes:
            for k in range(settings.episodes):
                for planner in settings.planners:
                    tasks.append(
                        BenchTask(
                            scenario,
                            planner,
                            n,
                            k,
                            seeds[k],
                            settings.max_time_s,
                            override_agents=override,
                            start=settings.start,
                            resolution_m=settings.resolution_m,
                            mode=settings.mode,
                        )
                    )
    return tuple(tasks)


class Backend(Protocol):
    """Where episodes run: :class:`SerialBackend`, :class:`ProcessBackend` or Dask."""

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """``fn(item)`` for every item, yielded as they finish (any order)."""
        ...

    def close(self) -> None:
        """Release workers; after an interrupt, without waiting for running items."""
        ...


class SerialBackend:
    """Runs every item in this process, in order."""

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """``fn(item)`` for each item in order."""
        for item in items:
            yield fn(item)

    def close(self) -> None:
        """Nothing to release."""


def _ignore_sigint() -> None:
    # Workers leave Ctrl-C to the parent, which stops them; no traceback from each worker.
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class ProcessBackend:
    """A local ``concurrent.futures.ProcessPoolExecutor`` (``forkserver`` on Linux, else ``spawn``).

    Neither start method forks a process that holds threads or numba state, so a worker starts
    from a clean interpreter; numba's on-disk cache keeps the JIT cost to the first episode.

    Args:
        workers: number of worker processes (> 0).
        preload: modules the ``forkserver`` imports once before forking the workers, so that
            each worker starts with them imported (e.g. ``teamsearch.experiments.episode``).
    """

    def __init__(self, workers: int, *, preload: Sequence[str] = ()) -> None:
        import multiprocessing
        import sys
        from concurrent.futures import ProcessPoolExecutor

        if workers <= 0:
            raise InputError("--workers", f"must be > 0, got {workers}")
        method = "forkserver" if sys.platform.startswith("linux") else "spawn"
        context = multiprocessing.get_context(method)
        if method == "forkserver" and preload:
            context.set_forkserver_preload(list(preload))
        self._pool = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=context,
            initializer=_ignore_sigint,
        )

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """Submit every item, yield results as they complete.

        Raises:
            WorkerLostError: a worker process died (killed, out of memory) before its item
                finished; the results yielded before stand.
        """
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        futures = [self._pool.submit(fn, item) for item in items]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except BrokenProcessPool:
            raise WorkerLostError(
                "a bench worker process died in the middle of an episode (killed, or out of "
                "memory); the finished episodes are kept: run the same command to resume"
            ) from None

    def close(self) -> None:
        """Cancel pending items and stop the workers without waiting for running ones."""
        # ProcessPoolExecutor has no public terminate before Python 3.14; shutdown() forgets
        # its processes, so take them first.
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=5)


def _group_key(row: Mapping[str, Any]) -> tuple[str, str, int]:
    scenario, planner, agents, _ = row_key(row)
    return (scenario, planner, agents)


def _identity_stats(rs: list[Mapping[str, Any]], confidence: float) -> dict[str, Any]:
    """With identity scores: ``confirmed`` finds, ``wrong_confirmations`` (a look-alike
    confirmed; also as a rate of the episodes) and ``verification_looks``; empty without."""
    marks = [r.get("wrong_confirmation") for r in rs]
    if all(m is None for m in marks) and not any(r.get("time_to_confirmed_find_s") is not None
                                                 for r in rs):
        return {}
    wrong = sum(m is True for m in marks)
    looks = [None if r.get("verification_looks") is None else float(r["verification_looks"])
             for r in rs]
    return {
        "confirmed": sum(m is not None for m in marks),
        "wrong_confirmations": wrong,
        "wrong_confirmation_rate": wrong / len(rs),
        "verification_looks": summarize(looks, confidence=confidence,
                                        bounds=(0.0, None)).to_dict(),
    }


def summarize_rows(
    rows: Iterable[Mapping[str, Any]], *, confidence: float = 0.95
) -> list[dict[str, Any]]:
    """Statistics per ``(scenario, planner, agents)`` group of results rows.

    For each group: ``episodes``; ``found``; ``success_rate`` (found / episodes);
    ``time_to_find_s`` (:func:`~teamsearch.experiments.stats.summarize` over the episodes that
    found the target: mean, median, std and the Student t ``confidence`` interval of the mean);
    ``coverage_efficiency`` and ``time_to_95_coverage_s`` (over the episodes where they are
    defined); ``plan_ms`` (median of the episodes' median plan times, and the max of their p95
    and max); ``collisions`` (total); ``final_coverage`` (share of the reachable free area seen
    by the end); ``fraction_in_view`` and ``detections`` (for a continuous
    search: the share of the time the target was in some robot's view, and the detection
    events); with identity scores, :func:`_identity_stats`. Groups come in first-seen order.

    >>> rows = [{"scenario": "s", "planner": "p", "agents": 1, "episode": k, "found": f,
    ...          "time_to_find_s": t} for k, (f, t) in enumerate([(True, 2.0), (False, None)])]
    >>> g = summarize_rows(rows)[0]
    >>> g["episodes"], g["success_rate"], g["time_to_find_s"]["mean"]
    (2, 0.5, 2.0)
    """
    groups: dict[tuple[str, str, int], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(_group_key(r), []).append(r)
    out: list[dict[str, Any]] = []
    for (scenario, planner, agents), rs in groups.items():
        found = [bool(r.get("found")) for r in rs]
        times = [float(r["time_to_find_s"]) if f and r.get("time_to_find_s") is not None
                 else math.inf for r, f in zip(rs, found)]

        def col(name: str, rs: list[Mapping[str, Any]] = rs) -> list[float | None]:
            return [None if r.get(name) is None else float(r[name]) for r in rs]

        med = [v for v in col("plan_ms_median") if v is not None]
        p95 = [v for v in col("plan_ms_p95") if v is not None]
        mx = [v for v in col("plan_ms_max") if v is not None]
        out.append(
            {
                "scenario": scenario,
                "planner": planner,
                "agents": agents,
                "episodes": len(rs),
                "found": sum(found),
                "success_rate": success_rate(found),
                "time_to_find_s": {
                    **summarize(
                        [t if f else None for t, f in zip(col("time_to_find_s"), found)],
                        confidence=confidence,
                        bounds=(0.0, None),
                    ).to_dict(),
                    **{k: v for k, v in time_quantiles(times).items() if k != "median"},
                },
                "time_to_95_coverage_s": {
                    **summarize(col("time_to_95_coverage_s"), confidence=confidence,
                                bounds=(0.0, None)).to_dict(),
                    # p90 and worst over every episode, one that never covered counting as never
                    **{k: v for k, v in time_quantiles(
                        math.inf if v is None else v for v in col("time_to_95_coverage_s")
                    ).items() if k != "median"},
                },
                "coverage_efficiency": summarize(
                    col("coverage_efficiency"), confidence=confidence, bounds=(0.0, 1.0)
                ).to_dict(),
                "plan_ms": {
                    "median": float(np.median(med)) if med else None,
                    "p95": max(p95) if p95 else None,
                    "max": max(mx) if mx else None,
                },
                "collisions": int(sum(int(r.get("collisions") or 0) for r in rs)),
                "final_coverage": summarize(
                    col("final_coverage"), confidence=confidence, bounds=(0.0, 1.0)
                ).to_dict(),
                "fraction_in_view": summarize(
                    col("fraction_in_view"), confidence=confidence, bounds=(0.0, 1.0)
                ).to_dict(),
                "detections": summarize(
                    col("detections"), confidence=confidence, bounds=(0.0, None)
                ).to_dict(),
                **_identity_stats(rs, confidence),
                "exhausted": sum(r.get("end_reason") == "exhausted" for r in rs),
                "covered": sum(r.get("end_reason") == "covered" for r in rs),
                "find_efficiency": _find_efficiency(times, col("find_bound_s")),
                "time_decomposition": pooled_decomposition(rs),
                "path_ratio": {
                    **summarize(col("path_ratio"), confidence=confidence).to_dict(),
                    "max": max((v for v in col("path_ratio") if v is not None), default=None),
                },
            }
        )
    return out


def pooled_decomposition(rows: Sequence[Mapping[str, Any]]) -> dict[str, float | None]:
    """The time decomposition of a group's mean time over its bound (the episodes' sums
    pooled, :meth:`~teamsearch.sim.metrics.TimeDecomposition.pooled`): ``speed_efficiency``,
    ``sweep_efficiency``, ``order_factor`` and ``time_ratio`` (None without the columns)."""
    keys = [f.name for f in dataclasses.fields(TimeDecomposition)]
    parts = [TimeDecomposition(**{k: float(r[f"decomposition_{k}"]) for k in keys})
             for r in rows if all(r.get(f"decomposition_{k}") is not None for k in keys)]
    d = TimeDecomposition.pooled(parts) if len(parts) == len(rows) else None
    if d is None:
        return dict.fromkeys(("time_ratio", *FACTORS))
    return {"time_ratio": d.time_ratio, **{k: getattr(d, k) for k in FACTORS}}


def _find_efficiency(times: Sequence[float], bounds: Sequence[float | None]) -> float | None:
    """mean(find bound) / mean(time to find), defined when every episode found the target."""
    b = [v for v in bounds if v is not None]
    if not times or len(b) != len(times) or not all(np.isfinite(times)):
        return None
    return float(np.mean(b) / max(float(np.mean(times)), 1e-12))


@dataclass(frozen=True)
class BenchOutcome:
    """What :func:`run_bench` did.

    Attributes:
        out_dir: the bench folder.
        tasks: every task of the bench, in task order.
        skipped: episodes found finished in ``results.csv`` at start (resumed).
        ran: episodes run by this call.
        groups: the per-group statistics (:func:`summarize_rows`) written to ``summary.json``.
        throughput: :func:`~teamsearch.experiments.results.throughput` of every row
            (also in ``summary.json``).
    """

    out_dir: Path
    tasks: tuple[BenchTask, ...]
    skipped: int
    ran: int
    groups: tuple[dict[str, Any], ...]
    throughput: dict[str, Any] = field(default_factory=dict)


FRONTIER_BASELINES: tuple[str, ...] = ("nearest-frontier", "coordinated-frontier")
"""The frontier baselines a bench outside a suite compares against (those it ran)."""


def reference_baselines(settings: BenchSettings) -> tuple[str, ...]:
    """The baselines of the bench's ratios: its suite's ``frontier_baselines``, else the
    :data:`FRONTIER_BASELINES` it ran."""
    names: tuple[str, ...] = FRONTIER_BASELINES
    if settings.suite is not None:
        from teamsearch.experiments.suites import get_suite

        names = get_suite(settings.suite).frontier_baselines
    return tuple(b for b in names if b in settings.planners)


def _check_settings(out_dir: Path, settings: BenchSettings) -> None:
    """Accept ``settings`` for ``out_dir``: a new folder, the same bench (resume), or the same
    bench with more episodes (extend: episode ``k`` keeps its seed, so the rows already there
    stay valid); refuse anything else."""
    path = out_dir / "bench.json"
    if path.exists():
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(str(path), f"unreadable ({exc})") from None
        old = BenchSettings.from_dict(stored.get("settings", {}), source=str(path))
        if old == settings:
            return
        if replace(old, episodes=settings.episodes) == settings:
            if settings.episodes < old.episodes:
                raise InputError(
                    str(out_dir), f"holds {old.episodes} episodes per combination; give "
                    f"--episodes {old.episodes} (or more, to extend it) or another --out")
        else:
            diff = [k for k, v in settings.to_dict().items() if old.to_dict().get(k) != v]
            raise InputError(
                str(out_dir),
                f"holds a bench with other settings ({', '.join(diff)} differ); "
                "use another --out, or the same settings to resume (more --episodes extend it)",
            )
    text = json.dumps({"format": "teamsearch-bench-1", "settings": settings.to_dict()}, indent=2)
    atomic_write_text(path, text + "\n")


def default_bench_folder(settings: BenchSettings, root: Path = Path("runs")) -> Path:
    """The ``--out`` of a bench that names none: ``runs/bench-<what it runs>-<hash>``, so that
    two different benches never share a folder and the same bench (with any number of
    episodes) always finds its own. The hash covers every setting but ``episodes``.

    >>> s = BenchSettings(("paper-13m-3r-v1",), ("hierarchical",), (1, 2), episodes=5, seed=7)
    >>> default_bench_folder(s).name.startswith("bench-paper-13m-3r-v1-a1-2-")
    True
    >>> default_bench_folder(s) == default_bench_folder(replace(s, episodes=50))
    True
    >>> default_bench_folder(s) == default_bench_folder(replace(s, seed=8))
    False
    """
    import hashlib

    if settings.suite is not None:
        parts = [settings.suite, settings.split or "", "quick" if settings.quick else ""]
    else:
        names = [Path(s).stem if Path(s).suffix else s.replace("/", "_")
                 for s in settings.scenarios]
        parts = [*names[:2], f"and{len(names) - 2}more" if len(names) > 2 else ""]
    parts += [settings.mode or "", settings.start or "",
              "a" + "-".join(map(str, settings.agents)) if settings.agents else ""]
    key = {k: v for k, v in settings.to_dict().items() if k != "episodes"}
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:6]
    return root / "-".join(["bench", *(p for p in parts if p), digest])


def run_bench(
    settings: BenchSettings,
    out_dir: Path,
    *,
    runner: Callable[[BenchTask], Mapping[str, Any]],
    backend: Backend | None = None,
    team_size: Callable[[str], int] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_row: Callable[[Row], None] | None = None,
    cost: Callable[[BenchTask], float] | None = None,
) -> BenchOutcome:
    """Run (or resume) a bench into ``out_dir``.

    Args:
        settings: the bench.
        out_dir: its folder (created); a folder holding another bench is refused.
        runner: a picklable top-level function from a task to its row (a flat mapping that
            includes the :data:`~teamsearch.experiments.results.KEY_COLUMNS` and ``seed``);
            :func:`teamsearch.experiments.episode.run_task` runs a simulated episode.
        backend: where to run; :class:`SerialBackend` by default. Not closed here.
        team_size: each scenario's own team size (needed when ``settings.agents`` is None).
        on_start: called once with ``(total, already_done)`` before any episode runs.
        on_row: called with each new row after it is on disk (e.g. a progress bar).
        cost: an episode's expected run time; the longest are handed out first, so that the
            workers finish together (no lone long episode at the end). Rows do not change.

    Returns:
        A :class:`BenchOutcome`.

    Raises:
        InputError: ``out_dir`` holds a bench with other settings, or a broken results file.
    """
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            str(out_dir), f"cannot create the output folder ({exc.strerror})"
        ) from None
    tasks = bench_tasks(settings, team_size)
    _check_settings(out_dir, settings)
    table = ResultsTable.open(out_dir / "results.csv")
    wanted = {t.key for t in tasks}
    stray = table.done_keys() - wanted
    if stray:
        raise InputError(str(table.path), f"holds {len(stray)} episodes that are not in this bench")
    done = table.done_keys()
    todo = [t for t in tasks if t.key not in done]
    if cost is not None:  # longest processing time first (a stable sort: ties keep order)
        todo.sort(key=lambda t: -cost(t))
    if on_start is not None:
        on_start(len(tasks), len(tasks) - len(todo))
    backend = backend or SerialBackend()
    ran = 0
    for result in backend.map_unordered(runner, todo):
        row: Row = dict(result)
        missing = [c for c in (*KEY_COLUMNS, "seed") if c not in row]
        if missing:
            raise ValueError(f"runner returned a row without {missing}")
        table.append(row)
        ran += 1
        if on_row is not None:
            on_row(row)
    table.finalize([t.key for t in tasks])
    groups = summarize_rows(table.rows)
    baselines = reference_baselines(settings)
    speed = throughput(table.rows)
    summary = {
        "format": "teamsearch-bench-summary-1",
        "settings": settings.to_dict(),
        "statistics": {
            "interval": "Student t interval of the mean, 95 % confidence, clipped to the "
            "quantity's range (times >= 0, efficiencies and fractions in [0, 1])",
            "time_to_find_s": "mean, median, interval over the episodes that found the "
            "target (see success_rate); p90 and worst count an unfound episode as never "
            "found (None when they reach one)",
            "find_efficiency": "mean find bound 1/2 A / sum(2 a_i v_i) over mean time to "
            "find, when every episode found",
            "comparisons": "paired (same episode seed) difference planner - baseline of the "
            "time to find over the episodes both found, and the ratio of means, each with a "
            "95 % percentile bootstrap interval (2000 resamples, seed 0)",
            "aggregate": "geometric mean over worlds of the per-world ratio of the mean (p90) "
            "time to find to the best frontier baseline's",
        },
        "baselines": list(baselines),
        "throughput": speed,
        "groups": groups,
        "comparisons": compare(table.rows, baselines),
        "aggregate": aggregate(groups, baselines, settings.start),
    }
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return BenchOutcome(out_dir, tasks, len(tasks) - len(todo), ran, tuple(groups),
                        speed)
