"""Bench plumbing with a trivial picklable runner: tasks, seeds, resume, backends, statistics."""

from __future__ import annotations

import json
import math
import signal
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from teamsearch.errors import InputError
from teamsearch.experiments.bench import (
    BenchSettings,
    BenchTask,
    ProcessBackend,
    SerialBackend,
    bench_tasks,
    episode_seed,
    run_bench,
    summarize_rows,
)
from teamsearch.experiments.results import (
    ResultsTable,
    flatten_summary,
    format_cell,
    parse_cell,
    row_key,
    throughput,
)
from teamsearch.experiments.stats import summarize


def fake_runner(task: BenchTask) -> Mapping[str, Any]:
    """A deterministic stand-in for an episode: the row depends on the seed and team only."""
    rng = np.random.default_rng(task.seed)
    found = bool(rng.random() < 0.8)
    t = float(rng.exponential(10.0) / task.agents)
    return {
        "scenario": task.scenario,
        "planner": task.planner,
        "agents": task.agents,
        "episode": task.episode,
        "seed": task.seed,
        "found": found,
        "time_to_find_s": t if found else None,
        "coverage_efficiency": 0.5,
        "collisions": 0,
        "wall_s": 0.0,
    }


def failing_runner(task: BenchTask) -> Mapping[str, Any]:
    """An episode whose input turns out bad inside the worker."""
    if task.episode == 1:
        raise InputError(task.scenario, "broken on the worker", key="world")
    return fake_runner(task)


def sleeping_runner(task: BenchTask) -> Mapping[str, Any]:
    """An episode that never ends on its own: it says it started (a file named by its pid in
    the folder ``task.scenario``), then sleeps."""
    import os
    import time

    (Path(task.scenario) / f"started-{os.getpid()}").write_text("")
    time.sleep(600)
    (Path(task.scenario) / "finished").write_text("")
    return fake_runner(task)


def dying_runner(task: BenchTask) -> Mapping[str, Any]:
    """Episode 2 kills its own worker process (as the kernel's OOM killer or a `kill -9`
    would); the others are the fake episodes."""
    import os
    import signal

    if task.episode == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return fake_runner(task)


def keyless_runner(task: BenchTask) -> Mapping[str, Any]:
    """A broken runner: its row lacks the seed column."""
    row = dict(fake_runner(task))
    del row["seed"]
    return row


SETTINGS = BenchSettings(("s1", "s2"), ("p", "q"), (1, 3), episodes=3, seed=11)


def _rows(out: Path) -> list[str]:
    return (out / "results.csv").read_text().splitlines()


# ---------------------------------------------------------------- tasks and seeds
def test_tasks_cover_every_combination_once() -> None:
    tasks = bench_tasks(SETTINGS)
    keys = [t.key for t in tasks]
    assert len(keys) == len(set(keys)) == 2 * 2 * 2 * 3


def test_seeds_are_paired_across_planners_and_team_sizes() -> None:
    tasks = bench_tasks(SETTINGS)
    for t in tasks:
        assert t.seed == episode_seed(11, t.episode)
    assert len({t.seed for t in tasks}) == 3


@given(st.integers(0, 2**32 - 1), st.integers(0, 200))
def test_episode_seeds_are_63_bit_and_distinct_across_episodes(seed: int, episode: int) -> None:
    value = episode_seed(seed, episode)
    assert 0 <= value < 2**63  # fits a signed 64-bit CSV cell and any int seed argument
    assert value == episode_seed(seed, episode)
    assert value != episode_seed(seed, episode + 1)
    # another bench seed gives other episodes, not the same ones shifted
    assert value != episode_seed(seed + 1, episode)
    assert episode_seed(seed, episode + 1) != episode_seed(seed + 1, episode)


def test_episode_seed_does_not_depend_on_how_many_episodes_the_bench_has() -> None:
    # The k-th child of SeedSequence(s): the same whether 3 or 300 episodes are spawned, so a
    # bench extended with more episodes keeps the seeds of the first ones.
    three = BenchSettings(("a",), ("p",), (1,), episodes=3, seed=5)
    many = BenchSettings(("a",), ("p",), (1,), episodes=300, seed=5)
    assert [t.seed for t in bench_tasks(three)] == [t.seed for t in bench_tasks(many)][:3]
    # and episode k's generator is independent of episode j's: their first draws differ
    draws = {np.random.default_rng(episode_seed(5, k)).integers(2**62) for k in range(50)}
    assert len(draws) == 50


def test_default_team_size_comes_from_the_scenario() -> None:
    s = BenchSettings(("a", "b"), ("p",), None, episodes=1, seed=0)
    tasks = bench_tasks(s, team_size={"a": 2, "b": 5}.__getitem__)
    assert [(t.scenario, t.agents, t.override_agents) for t in tasks] == [
        ("a", 2, False),
        ("b", 5, False),
    ]


@pytest.mark.parametrize(
    "kwargs",
    [{"episodes": 0}, {"agents": (0, 1)}, {"agents": ()}, {"seed": -1}, {"max_time_s": 0.0}],
)
def test_bad_settings_are_input_errors(kwargs: dict[str, Any]) -> None:
    base: dict[str, Any] = {
        "scenarios": ("a",),
        "planners": ("p",),
        "agents": (1,),
        "episodes": 1,
        "seed": 0,
    }
    with pytest.raises(InputError):
        BenchSettings(**{**base, **kwargs})


def test_settings_round_trip_through_json() -> None:
    d = json.loads(json.dumps(SETTINGS.to_dict()))
    assert BenchSettings.from_dict(d) == SETTINGS


# ---------------------------------------------------------------- cells
@given(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-(10**12), 10**12),
        st.floats(allow_nan=False, allow_infinity=True),
    )
)
def test_cells_round_trip(value: Any) -> None:
    assert parse_cell(format_cell(value)) == value


def test_flatten_keeps_scalars_and_encodes_per_agent_dicts() -> None:
    row = flatten_summary(
        {
            "found": False,
            "time_to_find_s": None,
            "plan_ms": {"median": 1.0, "p95": 2.0, "max": 3.0, "count": 4},
            "path_length_m": {"r1": 1.25, "r2": 0.5},
            "coverage_curve": [[0.0, 0.0], [1.0, 0.1]],
            "config": {"agents": [{"name": "r1"}]},
        }
    )
    assert row == {
        "found": False,
        "time_to_find_s": None,
        "plan_ms_median": 1.0,
        "plan_ms_p95": 2.0,
        "plan_ms_max": 3.0,
        "plan_ms_count": 4,
        "path_length_m": '{"r1":1.25,"r2":0.5}',
    }


# ---------------------------------------------------------------- driver and resume
def test_serial_bench_writes_every_row_and_a_summary(tmp_path: Path) -> None:
    out = run_bench(SETTINGS, tmp_path, runner=fake_runner)
    assert out.ran == 24 and out.skipped == 0
    lines = _rows(tmp_path)
    assert len(lines) == 25
    table = ResultsTable.open(tmp_path / "results.csv")
    assert [(r["scenario"], r["planner"], r["agents"], r["episode"]) for r in table.rows] == [
        t.key for t in out.tasks
    ]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert len(summary["groups"]) == 8
    assert summary["settings"] == SETTINGS.to_dict()


def test_longest_expected_episodes_run_first_and_the_rows_do_not_change(
        tmp_path: Path) -> None:
    order: list[tuple[str, str, int, int]] = []

    def cost(task: BenchTask) -> float:  # more robots and later episodes: longer
        return 10.0 * task.agents + task.episode

    ref = run_bench(SETTINGS, tmp_path / "ref", runner=fake_runner)
    run_bench(SETTINGS, tmp_path / "lpt", runner=fake_runner, cost=cost,
              on_row=lambda row: order.append(row_key(row)))
    by_task = {t.key: t for t in ref.tasks}
    costs = [cost(by_task[k]) for k in order]
    assert costs == sorted(costs, reverse=True) and costs[0] > costs[-1]
    assert _rows(tmp_path / "lpt") == _rows(tmp_path / "ref")


def test_throughput_counts_the_rows_with_a_cpu_time() -> None:
    speed = throughput([{"cpu_s": 2.0}, {"cpu_s": 1.0}, {"cpu_s": None}, {}])
    assert speed == {"episodes": 2, "episode_cpu_s": 3.0, "episodes_per_cpu_minute": 40.0}
    assert throughput([])["episodes_per_cpu_minute"] is None


def test_resume_skips_finished_and_drops_a_torn_line(tmp_path: Path) -> None:
    ref = tmp_path / "ref"
    run_bench(SETTINGS, ref, runner=fake_runner)
    part = tmp_path / "part"
    run_bench(SETTINGS, part, runner=fake_runner)
    lines = _rows(part)
    # keep 10 complete rows and half of the 11th, as a kill -9 mid-write would
    torn = "\n".join(lines[:11]) + "\n" + lines[11][: len(lines[11]) // 2]
    (part / "results.csv").write_text(torn)
    (part / "summary.json").unlink()
    out = run_bench(SETTINGS, part, runner=fake_runner)
    assert out.skipped == 10 and out.ran == 14
    assert _rows(part) == _rows(ref)
    assert json.loads((part / "summary.json").read_text()) == json.loads(
        (ref / "summary.json").read_text()
    )


def test_resume_of_a_finished_bench_runs_nothing(tmp_path: Path) -> None:
    run_bench(SETTINGS, tmp_path, runner=fake_runner)
    before = _rows(tmp_path)
    out = run_bench(SETTINGS, tmp_path, runner=fake_runner)
    assert out.ran == 0 and out.skipped == 24
    assert _rows(tmp_path) == before


def test_other_settings_in_the_same_folder_are_refused(tmp_path: Path) -> None:
    run_bench(SETTINGS, tmp_path, runner=fake_runner)
    other = BenchSettings(("s1", "s2"), ("p", "q"), (1, 3), episodes=3, seed=12)
    with pytest.raises(InputError, match="seed"):
        run_bench(other, tmp_path, runner=fake_runner)
    fewer = BenchSettings(("s1", "s2"), ("p", "q"), (1, 3), episodes=2, seed=11)
    with pytest.raises(InputError, match="holds 3 episodes per combination"):
        run_bench(fewer, tmp_path, runner=fake_runner)


def test_more_episodes_extend_a_finished_bench(tmp_path: Path) -> None:
    run_bench(SETTINGS, tmp_path / "a", runner=fake_runner)
    first = _rows(tmp_path / "a")
    more = BenchSettings(("s1", "s2"), ("p", "q"), (1, 3), episodes=5, seed=11)
    out = run_bench(more, tmp_path / "a", runner=fake_runner)
    assert out.skipped == 24 and out.ran == 16
    # the same rows as a bench of 5 episodes run at once, the first 3 kept as they were
    run_bench(more, tmp_path / "b", runner=fake_runner)
    assert _rows(tmp_path / "a") == _rows(tmp_path / "b")
    assert [r for r in _rows(tmp_path / "a") if r in first] == first


def test_a_foreign_csv_is_refused(tmp_path: Path) -> None:
    (tmp_path / "results.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="not a teamsearch results table"):
        run_bench(SETTINGS, tmp_path, runner=fake_runner)


def test_new_columns_extend_the_header(tmp_path: Path) -> None:
    table = ResultsTable.open(tmp_path / "r.csv")
    key = {"scenario": "s", "planner": "p", "agents": 1, "seed": 0}
    table.append({**key, "episode": 0, "x": 1})
    table.append({**key, "episode": 1, "x": 2, "y": 3.5})
    again = ResultsTable.open(tmp_path / "r.csv")
    assert again.header == ["scenario", "planner", "agents", "seed", "episode", "x", "y"]
    assert [r["y"] for r in again.rows] == [None, 3.5]


def test_process_pool_gives_the_serial_rows(tmp_path: Path) -> None:
    run_bench(SETTINGS, tmp_path / "serial", runner=fake_runner, backend=SerialBackend())
    pool = ProcessBackend(2)
    try:
        run_bench(SETTINGS, tmp_path / "pool", runner=fake_runner, backend=pool)
    finally:
        pool.close()
    assert _rows(tmp_path / "pool") == _rows(tmp_path / "serial")


def test_close_stops_a_worker_in_the_middle_of_an_episode(tmp_path: Path) -> None:
    import os
    import threading
    import time

    pool = ProcessBackend(1)
    task = BenchTask(str(tmp_path), "p", 1, 0, 0)
    errors: list[BaseException] = []

    def consume() -> None:
        try:
            list(pool.map_unordered(sleeping_runner, [task]))
        except BaseException as exc:  # the pool breaks when its worker is stopped
            errors.append(exc)

    consumer = threading.Thread(target=consume, daemon=True)
    consumer.start()
    deadline = time.monotonic() + 120  # generous: a loaded machine starts the worker slowly
    while not list(tmp_path.glob("started-*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    started = list(tmp_path.glob("started-*"))
    assert started, "the worker never started the episode"
    pid = int(started[0].name.split("-")[1])
    pool.close()  # must not wait for the 600 s episode
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # the worker is gone (terminated and reaped)
    consumer.join(timeout=60)
    assert not consumer.is_alive() and errors, "the caller was not released"
    assert not (tmp_path / "finished").exists()


def test_rows_of_another_bench_in_results_csv_are_refused(tmp_path: Path) -> None:
    small = BenchSettings(("s1",), ("p",), (1,), episodes=2, seed=11)
    run_bench(SETTINGS, tmp_path / "big", runner=fake_runner)
    # a results table whose rows do not all belong to the bench (settings file lost)
    (tmp_path / "small").mkdir()
    big_csv = (tmp_path / "big" / "results.csv").read_text()
    (tmp_path / "small" / "results.csv").write_text(big_csv)
    with pytest.raises(InputError, match="holds 22 episodes that are not in this bench"):
        run_bench(small, tmp_path / "small", runner=fake_runner)
    assert (tmp_path / "small" / "results.csv").read_text() == big_csv  # left as it was


def test_a_runner_row_without_the_key_columns_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"row without \['seed'\]"):
        run_bench(SETTINGS, tmp_path, runner=keyless_runner)
    assert not (tmp_path / "results.csv").exists() or not ResultsTable.open(
        tmp_path / "results.csv"
    ).rows


# ---------------------------------------------------------------- statistics
def test_t_interval_by_hand() -> None:
    s = summarize([2.0, 4.0, 9.0, float("nan"), None])
    t_975_2 = 4.302652729911275  # Student t quantile, 2 degrees of freedom
    half = t_975_2 * math.sqrt(13.0) / math.sqrt(3.0)
    assert (s.n, s.mean, s.median) == (3, 5.0, 4.0)
    assert s.std == pytest.approx(math.sqrt(13.0))
    assert s.ci_low == pytest.approx(5.0 - half) and s.ci_high == pytest.approx(5.0 + half)


def test_interval_is_undefined_below_two_values() -> None:
    assert summarize([]).mean is None
    one = summarize([3.0])
    assert (one.mean, one.median, one.ci_low, one.ci_high) == (3.0, 3.0, None, None)


def test_t_interval_covers_the_true_mean_95_percent_of_the_time() -> None:
    # 10000 samples of 5 values from N(3, 2): the 95 % Student t interval of each sample's
    # mean must cover 3 in 95 % of them (binomial sd 0.22 %). Too narrow an interval is caught:
    # the normal quantile covers about 88 %, the n-denominator std about 93 %. A fixed seed:
    # the figure is the same on every run.
    rng = np.random.default_rng(20240611)
    covered = 0
    trials = 10_000
    for _ in range(trials):
        s = summarize(list(rng.normal(3.0, 2.0, size=5)))
        assert s.ci_low is not None and s.ci_high is not None
        covered += s.ci_low <= 3.0 <= s.ci_high
    assert 0.94 <= covered / trials <= 0.96, covered / trials


@given(
    st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=30),
    st.floats(0.01, 100.0),
    st.floats(-1e3, 1e3),
)
def test_interval_moves_and_scales_with_the_data(
    values: list[float], scale: float, shift: float
) -> None:
    # summarize(a*x + b) = a*summarize(x) + b for a > 0: the interval is a property of the
    # data's location and spread, not of its units
    s = summarize(values)
    t = summarize([scale * v + shift for v in values])
    assert s.ci_low is not None and s.ci_high is not None and s.std is not None
    assert t.ci_low is not None and t.ci_high is not None and t.std is not None
    tol = 1e-6 * (1 + scale * max(abs(v) for v in values) + abs(shift))
    assert t.ci_low == pytest.approx(scale * s.ci_low + shift, abs=tol)
    assert t.ci_high == pytest.approx(scale * s.ci_high + shift, abs=tol)
    assert t.std == pytest.approx(scale * s.std, abs=tol)


def test_group_statistics_by_hand() -> None:
    rows = []
    data = [(True, 4.0, 0.5, 2.0), (False, None, 0.3, 6.0), (True, 8.0, None, 4.0)]
    for k, (found, t, eff, plan) in enumerate(data):
        rows.append(
            {
                "scenario": "s",
                "planner": "p",
                "agents": 2,
                "episode": k,
                "found": found,
                "time_to_find_s": t,
                "coverage_efficiency": eff,
                "plan_ms_median": plan,
                "plan_ms_p95": plan * 2,
                "plan_ms_max": plan * 3,
                "collisions": k,
            }
        )
    rows.append({**rows[0], "agents": 3})
    groups = summarize_rows(rows)
    assert [(g["agents"], g["episodes"]) for g in groups] == [(2, 3), (3, 1)]
    g = groups[0]
    assert g["found"] == 2 and g["success_rate"] == pytest.approx(2 / 3)
    assert g["time_to_find_s"]["mean"] == 6.0 and g["time_to_find_s"]["n"] == 2
    assert g["coverage_efficiency"]["mean"] == pytest.approx(0.4)
    assert g["plan_ms"] == {"median": 4.0, "p95": 12.0, "max": 18.0}
    assert g["collisions"] == 3


def test_dask_local_cluster_gives_the_serial_rows(tmp_path: Path) -> None:
    from teamsearch.experiments.distributed import DaskBackend

    run_bench(SETTINGS, tmp_path / "serial", runner=fake_runner)
    dask = DaskBackend("local", workers=2)
    try:
        run_bench(SETTINGS, tmp_path / "dask", runner=fake_runner, backend=dask)
    finally:
        dask.close()
    assert _rows(tmp_path / "dask") == _rows(tmp_path / "serial")


def test_an_unreachable_scheduler_is_an_input_error() -> None:
    from teamsearch.experiments.distributed import DaskBackend

    with pytest.raises(InputError, match="--scheduler"):
        DaskBackend("tcp://127.0.0.1:9", timeout_s=1.0)
    with pytest.raises(InputError, match="--scheduler"):
        DaskBackend("not-an-address")


def test_an_existing_scheduler_by_address(tmp_path: Path) -> None:
    import distributed

    from teamsearch.experiments.distributed import DaskBackend

    handler_before = signal.getsignal(signal.SIGINT)  # SIG_IGN when pytest runs in background
    run_bench(SETTINGS, tmp_path / "serial", runner=fake_runner)
    with distributed.LocalCluster(
        n_workers=1, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        backend = DaskBackend(cluster.scheduler_address)
        try:
            run_bench(SETTINGS, tmp_path / "remote", runner=fake_runner, backend=backend)
        finally:
            backend.close()
    assert _rows(tmp_path / "remote") == _rows(tmp_path / "serial")
    # the in-process workers did not take Ctrl-C away from this process
    assert signal.getsignal(signal.SIGINT) is handler_before


def test_an_input_error_in_a_worker_reaches_the_caller_intact(tmp_path: Path) -> None:
    pool = ProcessBackend(2)
    try:
        with pytest.raises(InputError) as info:
            run_bench(SETTINGS, tmp_path, runner=failing_runner, backend=pool)
    finally:
        pool.close()
    assert info.value.key == "world" and "broken on the worker" in str(info.value)
    # the episodes that finished before the error are kept for a resume
    kept = ResultsTable.open(tmp_path / "results.csv").rows
    assert all(r["episode"] != 1 for r in kept)


@given(st.lists(st.floats(0, 1), min_size=2, max_size=30))
def test_clipped_interval_stays_in_range_and_keeps_the_mean(values: list[float]) -> None:
    free = summarize(values)
    s = summarize(values, bounds=(0.0, 1.0))
    assert s.ci_low is not None and s.ci_high is not None and s.mean is not None
    assert free.ci_low is not None and free.ci_high is not None
    assert 0.0 <= s.ci_low <= s.mean + 1e-12 and s.mean - 1e-12 <= s.ci_high <= 1.0
    assert s.ci_low == max(0.0, free.ci_low) and s.ci_high == min(1.0, free.ci_high)


def test_a_worker_that_dies_stops_the_bench_with_one_clear_error_and_the_rest_resumes(
        tmp_path: Path) -> None:
    from teamsearch.errors import WorkerLostError

    settings = BenchSettings(("s1",), ("p",), (1,), episodes=4, seed=11)
    pool = ProcessBackend(1)
    try:
        with pytest.raises(WorkerLostError, match="run the same command to resume"):
            run_bench(settings, tmp_path, runner=dying_runner, backend=pool)
    finally:
        pool.close()
    kept = _rows(tmp_path)[1:]
    assert 1 <= len(kept) < 4  # what finished before the death is on disk, not the rest
    out = run_bench(settings, tmp_path, runner=fake_runner)  # the same bench resumes
    assert out.skipped == len(kept) and out.ran == 4 - len(kept)
    ref = run_bench(settings, tmp_path / "ref", runner=fake_runner)
    assert _rows(tmp_path) == _rows(tmp_path / "ref") and ref.ran == 4
