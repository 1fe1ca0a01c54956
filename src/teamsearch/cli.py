"""The ``teamsearch`` command: parse, build the configuration, call the library, write results.

Subcommands::

    teamsearch demo [--out DIR]                      3 heterogeneous robots on demo-3r-v1
    teamsearch run SCENARIO|MAP|FILE.yaml [...]      one episode: summary.json + figures
    teamsearch bench SCENARIO|MAP... [...]           Monte Carlo comparison, resumable
    teamsearch bench --suite quality-v1 [--quick]    a versioned benchmark suite
    teamsearch evaluate BAG [--out DIR]              the same metrics from a ROS 2 bag
    teamsearch scenarios                             the registered scenarios
    teamsearch suites                                the benchmark suites
    teamsearch planners                              the registered planners
    teamsearch ros serve|agent|sim ...               ROS 2 nodes (needs rclpy)

Errors a user can cause (a bad flag, file or value) print ONE line
``teamsearch: error: <message>`` on stderr and exit with status 2; Ctrl-C exits with 130.
Every output file is written atomically (a temporary file in the same folder, then
``os.replace``), so an interrupted command leaves either the old file or the new one.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn, TextIO

from teamsearch.errors import InputError, TeamsearchError

PROG = "teamsearch"
DEMO_SCENARIO = "demo-3r-v1"
"""The embedded scenario of ``teamsearch demo``."""


class _UsageError(Exception):
    """An argparse error, reported as one line (argparse would print the usage too)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        sub = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        hint = f" (see '{PROG} {sub} --help')" if sub else f" (see '{PROG} --help')"
        raise _UsageError(f"{message}{hint}")

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        ns, extras = super().parse_known_args(args, namespace)
        if not hasattr(ns, "_leaf_parser"):  # the innermost (sub)command parser: its help
            ns._leaf_parser = self
        return ns, extras

    def parse_args(self, args: Any = None, namespace: Any = None) -> Any:
        ns, extras = self.parse_known_args(args, namespace)
        if extras:  # argparse would blame the top-level parser and point to `teamsearch --help`
            ns._leaf_parser.error(f"unrecognized arguments: {' '.join(extras)}")
        return ns


# ------------------------------------------------------------------ flag value types
def _whole_number(text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a whole number >= {minimum}, got {text!r}"
        ) from None
    if value < minimum:
        raise argparse.ArgumentTypeError(
            f"must be {'> 0' if minimum == 1 else f'>= {minimum}'}, got {value}"
        )
    return value


def _positive_int(text: str) -> int:
    return _whole_number(text, 1)


def _seed(text: str) -> int:
    return _whole_number(text, 0)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _int_list(text: str) -> tuple[int, ...]:
    parts = [p.strip() for p in text.split(",")]
    if not parts or any(p == "" for p in parts):
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated list like 1,2,3, got {text!r}"
        )
    values = tuple(_positive_int(p) for p in parts)
    if len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"repeated value in {text!r}")
    return values


def _scheduler(text: str) -> str:
    if text == "local":
        return text
    scheme, sep, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not (sep and scheme and host and colon and port.isdigit()):
        raise argparse.ArgumentTypeError(
            f"expected 'local' or a scheduler address like tcp://HOST:PORT, got {text!r}"
        )
    return text


def _name_list(text: str) -> tuple[str, ...]:
    parts = tuple(p.strip() for p in text.split(","))
    if any(p == "" for p in parts):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of names, got {text!r}")
    if len(set(parts)) != len(parts):
        raise argparse.ArgumentTypeError(f"repeated name in {text!r}")
    return parts


# ------------------------------------------------------------------ the parser
def _add_video(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--video",
        choices=("gif", "mp4"),
        default="gif",
        help="animation format: gif (default, Pillow) or mp4 (needs ffmpeg on PATH)",
    )


def _add_max_time(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--max-time",
        type=_positive_float,
        metavar="SECONDS",
        help="episode limit in simulated seconds (default: the scenario's)",
    )


def _add_start_and_resolution(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--start",
        choices=("entry", "random"),
        help="how the team starts: entry (together at one seeded entry point, target >= 5 m "
        "away) or random (each robot on its own); default: the scenario's",
    )
    p.add_argument(
        "--mode",
        choices=("one-time", "continuous", "coverage"),
        help="search mode: one-time (until found), continuous (a moving target, decaying map) "
        "or coverage (no target: until 95 %% of the reachable free area was seen); default: "
        "the scenario's",
    )
    p.add_argument(
        "--resolution",
        type=_positive_float,
        metavar="METRES",
        help="cell side for a map file (needed for plain images; a whole multiple of a "
        "map's own cells downsamples it)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``teamsearch`` command (used by ``main`` and the docs)."""
    p = _Parser(
        prog=PROG,
        description="Information-theoretic multi-robot target search (Kim, Gupta, Sentis).",
    )
    from teamsearch import __version__

    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    d = sub.add_parser("demo", help="3 heterogeneous robots search the embedded demo world")
    d.add_argument("--out", type=Path, default=Path("runs/demo"), help="output folder")
    d.add_argument("--seed", type=_seed, default=0, help="episode seed (default 0)")
    d.add_argument("--planner", default="hierarchical", help="planner (default hierarchical)")
    d.add_argument("--no-animation", action="store_true", help="skip the animation")
    _add_video(d)
    d.set_defaults(handler=_cmd_demo)

    r = sub.add_parser("run", help="one episode: summary.json, figures and animation")
    r.add_argument(
        "scenario",
        metavar="SCENARIO|MAP|FILE.yaml",
        help="a registered scenario id, a scenario YAML file, or any map file (default robots)",
    )
    r.add_argument("--agents", type=_positive_int, help="team size (default: the scenario's)")
    r.add_argument("--planner", default="hierarchical", help="planner (default hierarchical)")
    r.add_argument("--seed", type=_seed, default=0, help="episode seed (default 0)")
    r.add_argument(
        "--out", type=Path, help="output folder (default runs/<scenario>-<planner>-s<seed>)"
    )
    _add_max_time(r)
    _add_start_and_resolution(r)
    r.add_argument("--no-animation", action="store_true", help="skip the animation")
    _add_video(r)
    _add_record(r)
    r.set_defaults(handler=_cmd_run)

    b = sub.add_parser("bench", help="Monte Carlo comparison of planners and team sizes")
    b.add_argument(
        "scenarios",
        nargs="*",
        metavar="SCENARIO|MAP",
        help="registered scenario ids (see `teamsearch scenarios`), suite cells "
        "SUITE/WORLD/START, scenario YAML files or maps (or --suite)",
    )
    b.add_argument(
        "--suite",
        metavar="ID",
        help="run a versioned suite (see `teamsearch suites`): its worlds, team sizes, start "
        "modes and planners; --agents, --start and --planners narrow it",
    )
    b.add_argument(
        "--split",
        choices=("tune", "report"),
        help="with --suite: only the worlds of this half (default: both)",
    )
    b.add_argument(
        "--quick",
        action="store_true",
        help="with --suite: its small tuning variant (a few tune worlds, few episodes)",
    )
    b.add_argument(
        "--agents",
        type=_int_list,
        help="team sizes, e.g. 1,2,3 (default: the scenario's). Fewer robots keep the top of "
        "the hierarchy; more add copies of the lowest-ranked robot at random starts",
    )
    b.add_argument(
        "--planners",
        type=_name_list,
        help="comma-separated planner names, or 'all' (default hierarchical; a suite's own)",
    )
    b.add_argument(
        "--episodes",
        type=_positive_int,
        help="episodes per combination (default 10; a suite's own)",
    )
    b.add_argument("--seed", type=_seed, help="bench seed (default 0; a suite's own)")
    b.add_argument(
        "--out", type=Path, help="output folder (default runs/bench-<what it runs>-<hash of the "
        "settings but --episodes>: the same bench resumes there, more --episodes extend it)"
    )
    b.add_argument(
        "--dry-run", action="store_true",
        help="only print the number of episodes, the estimated time and the folder",
    )
    _add_max_time(b)
    _add_start_and_resolution(b)
    b.add_argument(
        "--workers", type=_positive_int, default=1, help="local worker processes (default 1)"
    )
    b.add_argument(
        "--scheduler",
        type=_scheduler,
        metavar="ADDRESS",
        help="run on a Dask cluster: tcp://HOST:PORT of its scheduler, or 'local' to start a "
        "LocalCluster of --workers processes on this machine",
    )
    b.add_argument("--no-plots", action="store_true", help="skip the figures")
    _add_record_episodes(b)
    b.set_defaults(handler=_cmd_bench)

    s = sub.add_parser("scenarios", help="list the registered scenarios")
    s.set_defaults(handler=_cmd_scenarios)
    su = sub.add_parser("suites", help="list the benchmark suites, their worlds and halves")
    su.set_defaults(handler=_cmd_suites)
    pl = sub.add_parser("planners", help="list the registered planners")
    pl.set_defaults(handler=_cmd_planners)
    w = sub.add_parser(
        "warm-up", help="compile every numba kernel into its on-disk cache (run after install)"
    )
    w.set_defaults(handler=_cmd_warm_up)

    _add_evaluate_parser(sub)

    ros = sub.add_parser(
        "ros", help="ROS 2 nodes: serve | agent | sim | demo | params (needs rclpy)", add_help=False
    )
    ros.add_argument("ros_args", nargs=argparse.REMAINDER)
    ros.set_defaults(handler=_cmd_ros)
    return p


# ------------------------------------------------------------------ shared helpers
def _check_planner(name: str, source: str) -> None:
    from teamsearch.planning.registry import POLICY_PREFIX, available_planners, make_planner

    if name.startswith(POLICY_PREFIX):  # loads and checks the policy file
        make_planner(name, source=source)
        return
    names = available_planners()
    if name not in names:
        raise InputError(source, f"unknown planner {name!r} (available: {', '.join(names)})")


def _write_json(path: Path, data: Any) -> None:
    from teamsearch.experiments.results import atomic_write_text

    atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _make_dir(path: Path) -> Path:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(path), f"cannot create the output folder ({exc.strerror})") from None
    return path


def _fmt(value: Any, spec: str = ".1f", unit: str = "") -> str:
    if value is None:
        return "-"
    if isinstance(value, float) and not math.isfinite(value):
        return "-"
    return f"{value:{spec}}{unit}"


def _table(rows: Sequence[Sequence[str]], out: TextIO) -> None:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for k, r in enumerate(rows):
        out.write("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() + "\n")
        if k == 0:
            out.write("  ".join("-" * w for w in widths) + "\n")


def _say_written(paths: Sequence[Path], out: TextIO) -> None:
    folders = {p.parent for p in paths}
    if len(folders) == 1:
        out.write(f"\nwrote {folders.pop()}/: {'  '.join(p.name for p in paths)}\n")
    else:
        out.write("\nwrote " + ", ".join(str(p) for p in paths) + "\n")


def _print_episode(spec: Any, summary: dict[str, Any], out: TextIO) -> None:
    lengths = summary.get("path_length_m") or {}
    rows = [["robot", "rank", "speed", "coverage (FOV half-width)", "path length"]]
    for a in spec.agents:
        rows.append(
            [
                a.name,
                str(a.rank),
                f"{a.max_speed_mps:.2f} m/s",
                f"{a.fov_half_width_m:.2f} m",
                _fmt(lengths.get(a.name), ".1f", " m"),
            ]
        )
    _table(rows, out)
    plan = summary.get("plan_ms") or {}
    found = bool(summary.get("found"))
    out.write("\n")
    _table(
        [
            ["result", "value"],
            ["search ended", _end_words(summary)],
            ["target found", "yes" if found else "no"],
            ["time to find", _fmt(summary.get("time_to_find_s"), ".1f", " s (simulated)")],
            ["time to 95 % coverage", _fmt(summary.get("time_to_95_coverage_s"), ".1f", " s")],
            [
                "coverage efficiency",
                _fmt(summary.get("coverage_efficiency"), ".2f", " (T_lb / T_95, 1 = ideal)"),
            ],
            ["collisions", str(summary.get("collisions", "-"))],
            *(
                [
                    ["detections", str(summary.get("detections", "-"))],
                    [
                        "target in view",
                        _fmt(
                            100 * (summary.get("fraction_in_view") or 0.0), ".0f", " % of the time"
                        ),
                    ],
                    [
                        "mean time between detections",
                        _fmt(summary.get("mean_time_between_detections_s"), ".1f", " s"),
                    ],
                ]
                if summary.get("mode") == "continuous"
                else []
            ),
            [
                "plan time",
                f"median {_fmt(plan.get('median'), '.1f')} ms, "
                f"p95 {_fmt(plan.get('p95'), '.1f')} ms, {plan.get('count', 0)} plans",
            ],
            ["wall time", _fmt(summary.get("wall_s"), ".1f", " s")],
        ],
        out,
    )


END_REASONS = {
    "found": "target found",
    "covered": "95 % of the reachable free area seen",
    "max-time": "time limit",
    "exhausted": "nothing reachable left to look at",
}
"""The words of ``summary.json``'s ``end_reason`` in the result table."""


def _end_words(summary: dict[str, Any]) -> str:
    """``time limit at 300.0 s, 0.7 % of the reachable free area covered``."""
    reason = str(summary.get("end_reason", ""))
    words = END_REASONS.get(reason, reason or "-")
    coverage = summary.get("final_coverage")
    cov = "" if coverage is None else f", {100 * coverage:.1f} % of the reachable free area seen"
    return f"{words} at {_fmt(summary.get('sim_time_s'), '.1f', ' s')}{cov}"


def _run_one(
    ref: str,
    *,
    agents: int | None,
    planner: str,
    seed: int,
    out_dir: Path,
    max_time_s: float | None,
    animation: bool,
    video: str,
    stdout: TextIO,
    start: str | None = None,
    resolution_m: float | None = None,
    mode: str | None = None,
    record: Any = None,
) -> int:
    from teamsearch.experiments.episode import resolve_scenario, run_recorded

    _check_planner(planner, "--planner")
    figures = _figures_available(stdout)
    if figures and animation and video == "mp4":
        from teamsearch.viz.animation import ffmpeg_available

        if not ffmpeg_available():
            raise InputError("--video", "mp4 needs ffmpeg on PATH; use --video gif")
    spec = resolve_scenario(ref, agents, max_time_s, start, resolution_m, mode)
    _make_dir(out_dir)
    stdout.write(f"{spec.id}: {spec.description}\nplanner {planner}, seed {seed}\n")
    for note in size_notes(ref, spec, limit_given=max_time_s is not None):
        stdout.write(f"note: {note}\n")
    stdout.write("\n")
    stdout.flush()
    recorder = None
    if record is not None and (record.record or record.live):
        recorder = _open_recorder(out_dir, spec, planner, seed, record)
    with _bar(spec.max_time_s, "simulating", "sim s") as bar:
        try:
            result = run_recorded(
                spec,
                planner,
                seed,
                on_time=lambda t: bar.update(min(t, bar.total) - bar.n),
                on_step=None if recorder is None else recorder.observe,
            )
            if recorder is not None:
                recorder.close(result.end_reason, result.sim_time_s)
        finally:
            if recorder is not None:
                recorder.close()  # Ctrl-C: a complete bag up to the interruption
    summary = result.to_summary()
    _write_json(out_dir / "summary.json", summary)
    _print_episode(spec, summary, stdout)
    stdout.flush()
    written = [out_dir / "summary.json"]
    if recorder is not None and record.record:
        written.append(out_dir / "bag")
    if not figures:
        _say_written(written, stdout)
        return 0

    from teamsearch.viz.animation import save_animation
    from teamsearch.viz.episode_plots import plot_curves, plot_trajectories

    written.append(plot_trajectories(spec, result, out_dir / "trajectories.png"))
    written.append(plot_curves(summary, out_dir / "curves.png"))
    if animation:
        with _bar(0, "animation", "frame") as fbar:

            def on_frame(done: int, total: int) -> None:
                fbar.total = total
                fbar.update(done - fbar.n)

            written.append(
                save_animation(spec, result, out_dir / f"animation.{video}", on_frame=on_frame)
            )
    _say_written(written, stdout)
    return 0


def _figures_available(stdout: TextIO) -> bool:
    """Whether matplotlib imports; if not, one line says the figures are skipped and why.

    matplotlib is a base dependency, so this only catches an install that lost it (a venv
    that reuses a system Python, an ``--no-deps`` install): the results are still written.
    """
    try:
        import teamsearch.viz  # noqa: F401  (imports matplotlib)
    except ModuleNotFoundError as exc:
        if not (exc.name or "").startswith("matplotlib"):
            raise
        stdout.write("note: figures skipped: matplotlib is not installed "
                     "(pip install 'teamsearch[viz]' brings it)\n")
        stdout.flush()
        return False
    return True


LONG_EPISODE_S = 60.0
"""``run`` says so before simulating when an episode may take longer than this (wall s)."""
FEW_CELLS = 250_000
"""The cell count ``run`` suggests a ``--resolution`` for (an episode of seconds)."""
_IMAGE_SUFFIXES = (".png", ".pgm", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def size_notes(ref: str, spec: Any, *, limit_given: bool = False) -> list[str]:
    """What a user should know before an episode of ``spec`` starts: a grid so large that it
    takes minutes (cells, estimated time, the flag that fixes it), and (unless the user set
    the time limit, ``limit_given``) a world so large that the limit lets even a perfect team
    see only a sliver of it."""
    import numpy as np

    from teamsearch.experiments.bench import estimate_episode_wall_s, format_duration

    frame = spec.true_map.frame
    rows, cols = frame.shape
    notes = []
    wall = estimate_episode_wall_s(spec, sim_s=spec.max_time_s)
    if wall > LONG_EPISODE_S:
        res = frame.resolution_m
        need = math.sqrt(rows * cols / FEW_CELLS)
        factor = next((f for f in (2, 4, 5, 10, 20, 25, 50, 100) if f >= need), math.ceil(need))
        suffix = Path(ref).suffix.lower()
        if suffix in _IMAGE_SUFFIXES or (suffix in (".yaml", ".yml") and Path(ref).is_file()):
            fix = (f"--resolution {factor * res:g} (a whole multiple of its {res:g} m cells) "
                   f"makes it about {math.ceil(rows / factor)} x {math.ceil(cols / factor)}")
        else:
            fix = "--max-time shortens it (or crop the map in a scenario file)"
        notes.append(f"{cols} x {rows} cells at {res:g} m: up to {spec.max_time_s:g} simulated "
                     f"s may take about {format_duration(wall)} of wall time; {fix}")
    if spec.mode != "continuous" and not limit_given:
        area_m2 = float(np.count_nonzero(spec.true_map.free_mask)) * frame.resolution_m ** 2
        sweep = sum(2.0 * a.fov_half_width_m * a.max_speed_mps for a in spec.agents)
        share = spec.max_time_s * sweep / max(area_m2, 1e-12)
        if share < 0.5:
            notes.append(f"{area_m2:,.0f} m2 of free space: in {spec.max_time_s:g} s even a "
                         f"perfect sweep by {len(spec.agents)} robots sees at most "
                         f"{100 * share:.1f} % of it; --max-time or a smaller map")
    return notes


def _bar(total: float, desc: str, unit: str) -> Any:
    """A transient progress bar on stderr (gone when done, so the table stays readable)."""
    from tqdm import tqdm

    fmt = "{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} {unit} [{elapsed}<{remaining}]"
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        file=sys.stderr,
        leave=False,
        mininterval=0.3,
        bar_format=fmt,
        dynamic_ncols=True,
    )


# ------------------------------------------------------------------ subcommands
def _cmd_demo(args: argparse.Namespace, stdout: TextIO) -> int:
    return _run_one(
        DEMO_SCENARIO,
        agents=None,
        planner=args.planner,
        seed=args.seed,
        out_dir=args.out,
        max_time_s=None,
        animation=not args.no_animation,
        video=args.video,
        stdout=stdout,
    )


def _cmd_run(args: argparse.Namespace, stdout: TextIO) -> int:
    out = args.out
    if out is None:
        stem = Path(args.scenario).stem if Path(args.scenario).suffix else args.scenario
        out = Path("runs") / f"{stem}-{args.planner}-s{args.seed}"
    return _run_one(
        args.scenario,
        agents=args.agents,
        planner=args.planner,
        seed=args.seed,
        out_dir=out,
        max_time_s=args.max_time,
        animation=not args.no_animation,
        video=args.video,
        stdout=stdout,
        start=args.start,
        resolution_m=args.resolution,
        mode=args.mode,
        record=args,
    )


def _bench_backend(args: argparse.Namespace) -> Any:
    from teamsearch.experiments.bench import ProcessBackend, SerialBackend

    if args.scheduler is not None:
        from teamsearch.experiments.distributed import DaskBackend

        return DaskBackend(args.scheduler, workers=args.workers)
    if args.workers > 1:
        return ProcessBackend(args.workers, preload=("teamsearch.experiments.episode",))
    return SerialBackend()


def _cmd_bench(args: argparse.Namespace, stdout: TextIO) -> int:
    from tqdm import tqdm

    from teamsearch.experiments.bench import default_bench_folder, run_bench
    from teamsearch.experiments.episode import resolve_scenario, run_task, team_size

    settings = _bench_settings(args, stdout)
    for i, ref in enumerate(settings.scenarios):  # every scenario and size valid before any runs
        sizes = settings.team_sizes[i] if settings.team_sizes else settings.agents or (None,)
        for n in sizes:
            resolve_scenario(ref, n, settings.max_time_s, settings.start, settings.resolution_m,
                             settings.mode)
    if args.out is None:
        args.out = default_bench_folder(settings)
    _print_bench_size(settings, args, stdout)
    if args.dry_run:
        return 0
    bar: list[Any] = []

    def on_start(total: int, done: int) -> None:
        if done:
            stdout.write(f"resuming: {done} of {total} episodes already in {args.out}\n")
            stdout.flush()
        bar.append(
            tqdm(
                total=total,
                initial=done,
                unit="episode",
                file=sys.stderr,
                dynamic_ncols=True,
                mininterval=0.5,
                desc="bench",
            )
        )

    backend = _bench_backend(args)
    try:
        outcome = run_bench(
            settings,
            args.out,
            runner=run_task,
            backend=backend,
            team_size=team_size,
            on_start=on_start,
            on_row=lambda _row: bar[0].update(1),
        )
    finally:
        if bar:
            bar[0].close()
        backend.close()
    written = [args.out / "results.csv", args.out / "summary.json"]
    if not args.no_plots and _figures_available(stdout):
        from teamsearch.experiments.results import ResultsTable
        from teamsearch.viz.bench_plots import (
            plot_coverage_efficiency,
            plot_survival,
            plot_time_to_find,
        )

        written.append(plot_time_to_find(outcome.groups, args.out / "time_to_find.png"))
        written.append(
            plot_coverage_efficiency(outcome.groups, args.out / "coverage_efficiency.png")
        )
        rows_all = ResultsTable.open(args.out / "results.csv").rows
        written.append(plot_survival(rows_all, args.out / "survival.png"))
    written += _record_bench_episodes(args, settings, team_size, stdout)
    _print_bench(outcome.groups, settings, stdout)
    stdout.write(f"\nran {outcome.ran} episodes, kept {outcome.skipped} finished before\n")
    _say_written(written, stdout)
    return 0


def _print_bench_size(settings: Any, args: argparse.Namespace, stdout: TextIO) -> None:
    """``bench: 12,180 episodes (...), about 9.5 h on 2 workers; into runs/...`` before any
    episode runs (and all that ``--dry-run`` prints)."""
    from teamsearch.experiments.bench import (
        bench_tasks,
        estimate_episode_wall_s,
        format_duration,
    )
    from teamsearch.experiments.episode import resolve_scenario, team_size

    tasks = bench_tasks(settings, team_size)
    wall: dict[tuple[str, int, bool], float] = {}
    total = 0.0
    for task in tasks:
        key = (task.scenario, task.agents, task.override_agents)
        if key not in wall:
            spec = resolve_scenario(task.scenario, task.agents if task.override_agents else None,
                                    settings.max_time_s, settings.start, settings.resolution_m,
                                    settings.mode)
            wall[key] = estimate_episode_wall_s(spec)
        total += wall[key]
    workers = max(1, int(args.workers))
    worlds = len(settings.scenarios)
    teams = len({t.agents for t in tasks})
    stdout.write(
        f"bench: {len(tasks):,} episodes ({worlds} scenario{'s' * (worlds != 1)}, "
        f"{teams} team size{'s' * (teams != 1)}, {len(settings.planners)} "
        f"planner{'s' * (len(settings.planners) != 1)}, {settings.episodes} episodes each), "
        f"about {format_duration(total / workers)} on {workers} worker"
        f"{'s' * (workers != 1)} (a rough estimate); into {args.out}\n")
    stdout.flush()


def _print_bench(groups: Sequence[Any], settings: Any, stdout: TextIO) -> None:
    """The per (world, start, team, planner) table and, with baselines, the aggregate one."""
    from teamsearch.experiments.bench import reference_baselines
    from teamsearch.experiments.quality import FACTORS, aggregate, cell_labels

    coverage = settings.mode == "coverage"
    rows = [["world", "start", "robots", "planner", "found" if not coverage else "covered",
             "mean [95 % CI] s", "median", "p90", "worst", "exh.", "find eff.",
             "cov. eff.", "speed", "sweep", "order", "driven/planned", "plan ms"]]
    for g in groups:
        world, start = cell_labels(str(g["scenario"]), settings.start)
        t = g["time_to_find_s"] if not coverage else g["time_to_95_coverage_s"]
        ci = f"[{_fmt(t['ci_low'])}, {_fmt(t['ci_high'])}]" if t["ci_low"] is not None else ""
        done = g["covered"] if coverage else g["found"]
        rows.append([
            world, start, str(g["agents"]), g["planner"], f"{done}/{g['episodes']}",
            f"{_fmt(t['mean'])} {ci}".strip(), _fmt(t["median"]), _fmt(t.get("p90")),
            _fmt(t.get("worst")), str(g.get("exhausted", 0)), _fmt(g.get("find_efficiency"), ".2f"),
            _fmt(g["coverage_efficiency"]["mean"], ".2f"),
            *(_fmt((g.get("time_decomposition") or {}).get(k), ".2f") for k in FACTORS),
            _fmt(g["path_ratio"]["mean"], ".2f"),
            _fmt(g["plan_ms"]["median"]),
        ])
    _table(rows, stdout)
    baselines = reference_baselines(settings)
    if coverage or not baselines:
        return
    stdout.write(f"\nover worlds, against the best of {', '.join(baselines)} per world "
                 "(geometric mean of the per-world ratios; < 1 = faster):\n")
    agg = [["start", "robots", "planner", "worlds", "mean ratio", "p90 ratio", "success",
            "exhausted", "speed", "sweep", "order"]]
    for a in aggregate(groups, baselines, settings.start):
        agg.append([a["start"], str(a["agents"]), a["planner"], str(a["worlds"]),
                    _fmt(a["ratio_of_means"], ".2f"), _fmt(a["p90_ratio"], ".2f"),
                    _fmt(100 * (a["success_rate"] or 0.0), ".0f", " %"), str(a["exhausted"]),
                    *(_fmt(a.get(k), ".2f") for k in FACTORS)])
    _table(agg, stdout)


def _bench_settings(args: argparse.Namespace, stdout: TextIO) -> Any:
    """The :class:`BenchSettings` of a ``bench`` command line (a suite's, or the flags')."""
    from teamsearch.experiments.bench import BenchSettings
    from teamsearch.planning.registry import available_planners

    planners = None if args.planners is None else tuple(args.planners)
    if planners == ("all",):
        planners = available_planners()
    for name in planners or ():
        _check_planner(name, "--planners")
    if args.suite is None:
        if args.quick or args.split:
            raise InputError("--quick" if args.quick else "--split", "needs --suite")
        if not args.scenarios:
            raise InputError("bench", "give SCENARIO|MAP arguments (scenario ids, suite "
                             "cells, files or maps) or --suite ID")
        return BenchSettings(
            scenarios=tuple(args.scenarios),
            planners=planners or ("hierarchical",),
            agents=args.agents,
            episodes=10 if args.episodes is None else args.episodes,
            seed=0 if args.seed is None else args.seed,
            max_time_s=args.max_time,
            start=args.start,
            resolution_m=args.resolution,
            mode=args.mode,
        )
    from teamsearch.experiments.suites import get_suite

    if args.scenarios:
        raise InputError("--suite", "give scenarios or --suite, not both")
    if args.resolution is not None:
        raise InputError("--resolution", "a suite's worlds set their own resolution")
    suite = get_suite(args.suite)
    sel = suite.select(split=args.split, quick=args.quick, agents=args.agents,
                       starts=None if args.start is None else (args.start,))
    if planners is None:
        known = set(available_planners())
        missing = [p for p in sel.planners if p not in known]
        for p in missing:
            stdout.write(f"note: planner {p!r} of {suite.id} is not registered: left out\n")
        planners = tuple(p for p in sel.planners if p in known)
        if not planners:
            raise InputError("--suite", f"none of the planners of {suite.id} is registered")
    return BenchSettings(
        scenarios=tuple(c.ref for c in sel.cells),
        planners=planners,
        agents=None,
        episodes=sel.episodes if args.episodes is None else args.episodes,
        seed=suite.seed if args.seed is None else args.seed,
        max_time_s=args.max_time,
        mode=args.mode,
        team_sizes=tuple(c.agents for c in sel.cells),
        suite=suite.id,
        split=args.split,
        quick=bool(args.quick),
    )


def _cmd_suites(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.experiments.suites import get_suite, list_suites

    for sid in list_suites():
        s = get_suite(sid)
        stdout.write(f"{s.id}: {s.description}\n")
        stdout.write(f"  planners: {', '.join(s.planners)}; reference: best of "
                     f"{', '.join(s.frontier_baselines) or '-'}\n")
        stdout.write(f"  starts: {', '.join(s.starts)}; {s.episodes} episodes per cell, "
                     f"seed {s.seed}\n")
        rows = [["world", "half", "robots", "scenario"]]
        for w in s.worlds:
            scen = w.scenario if isinstance(w.scenario, str) else _world_label(w.scenario)
            rows.append([w.name, w.split, ",".join(map(str, w.agents)), scen])
        _table(rows, stdout)
        quick = s.select(quick=True)
        stdout.write(f"  --quick: {', '.join(c.ref for c in quick.cells)}; robots "
                     f"{','.join(map(str, quick.cells[0].agents))}; {quick.episodes} episodes; "
                     f"{', '.join(quick.planners)}\n\n")
    return 0


def _world_label(scenario: Any) -> str:
    world = scenario.get("world", {}) if isinstance(scenario, dict) else {}
    for key in ("data_map", "map", "builtin"):
        if isinstance(world, dict) and key in world:
            return str(world[key])
    return "inline"


def _cmd_scenarios(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.sim.scenarios import get_scenario, scenario_entries

    rows = [["id", "map", "agents", "mode", "description"]]
    for e in scenario_entries():
        try:
            spec = get_scenario(e.id)
            world = (
                f"{spec.world.name} ({spec.true_map.frame.width_m:g}x"
                f"{spec.true_map.frame.height_m:g} m)"
            )
            rows.append([e.id, world, str(len(spec.agents)), spec.mode, e.description])
        except TeamsearchError as exc:
            rows.append([e.id, "(unavailable)", "-", "-", f"{e.description} [{exc}]"])
    _table(rows, stdout)
    return 0


def _cmd_planners(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.planning.registry import available_planners

    for name in available_planners():
        stdout.write(name + "\n")
    return 0


def _cmd_warm_up(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.experiments.warmup import warm_up

    sys.stderr.write("warm-up: compiling numba kernels (about 20-60 s after an install)...\n")
    report = warm_up()
    stdout.write(
        f"warm-up: {report.compiled} kernel specialisations compiled, {report.episodes} short "
        f"episodes, {report.seconds:.1f} s\n"
    )
    return 0


def _cmd_ros(args: argparse.Namespace, stdout: TextIO) -> int:
    try:
        from teamsearch.ros import cli as ros_cli
    except ImportError as exc:
        raise InputError(
            "ros", f"needs ROS 2 (rclpy): pip install 'teamsearch[ros]' ({exc})"
        ) from None
    parser = _Parser(prog=PROG)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    ros_cli.add_ros_parser(sub)
    ns = parser.parse_args(["ros", *args.ros_args])
    handler: Callable[[argparse.Namespace], int] = ns.handler
    try:
        return int(handler(ns))
    except ImportError as exc:  # rclpy or a message package is imported by the node itself
        raise InputError(
            "ros", f"needs ROS 2 (rclpy): pip install 'teamsearch[ros]' ({exc})"
        ) from None


# ------------------------------------------------------------------ recording (issue 18)
def _add_record(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--record",
        action="store_true",
        help="also write the run as a ROS 2 bag, <out>/bag/ (rosbag2, MCAP storage: the live "
        "nodes' topics plus /truth/...); needs teamsearch[record]",
    )
    p.add_argument(
        "--live",
        action="store_true",
        help="serve the same topics over the Foxglove WebSocket protocol while the run goes "
        "on (ws://127.0.0.1:8765), at --live-speed simulated seconds per wall second",
    )
    p.add_argument("--live-port", type=int, default=8765, help="live server port (default 8765)")
    p.add_argument(
        "--live-host", default="127.0.0.1", help="live server address (default 127.0.0.1)"
    )
    p.add_argument(
        "--live-speed",
        type=_positive_float,
        default=1.0,
        help="with --live: simulated seconds per wall second (default 1)",
    )


def _open_recorder(out_dir: Path, spec: Any, planner: str, seed: int, args: Any) -> Any:
    from teamsearch.record import require_record_extra

    require_record_extra("--live" if args.live else "--record")
    from teamsearch.record.recorder import Outputs, open_recorder

    if not 0 <= args.live_port <= 65535:
        raise InputError("--live-port", f"must be 0..65535, got {args.live_port}")
    outputs = Outputs(
        bag_dir=out_dir / "bag" if args.record else None,
        live_port=args.live_port if args.live else None,
        live_host=args.live_host,
    )
    rec = open_recorder(
        outputs, spec, planner=planner, seed=seed, live_speed=args.live_speed if args.live else None
    )
    if args.live:
        port = rec.sink.live_port
        sys.stderr.write(f"{PROG}: live on ws://{args.live_host}:{port} (Foxglove: Open "
                         "connection -> Foxglove WebSocket)\n")
        sys.stderr.flush()
    return rec


def _add_record_episodes(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--record-episodes",
        type=lambda text: _whole_number(text, 0),
        default=0,
        metavar="N",
        help="also write the first N episodes as ROS 2 bags, <out>/bags/<episode>/ (each "
        "episode run again with its seed: the same episode); needs teamsearch[record]",
    )


def _record_bench_episodes(
    args: argparse.Namespace, settings: Any, team_size: Any, stdout: TextIO
) -> list[Path]:
    """The first ``--record-episodes`` tasks of the bench, run again into bags (same seed,
    same episode: the simulator is deterministic)."""
    if not args.record_episodes:
        return []
    from teamsearch.record import require_record_extra

    require_record_extra("--record-episodes")
    from teamsearch.experiments.bench import bench_tasks
    from teamsearch.experiments.episode import resolve_scenario, run_recorded
    from teamsearch.record.recorder import Outputs, open_recorder

    written = []
    for task in bench_tasks(settings, team_size)[: args.record_episodes]:
        stem = Path(task.scenario).stem if Path(task.scenario).suffix else task.scenario
        name = f"{stem.replace('/', '-')}-{task.planner}-n{task.agents}-e{task.episode}"
        bag = args.out / "bags" / name
        if bag.exists():  # a resumed bench keeps the bags it wrote
            continue
        spec = resolve_scenario(
            task.scenario,
            task.agents if task.override_agents else None,
            task.max_time_s,
            task.start,
            task.resolution_m,
            task.mode,
        )
        rec = open_recorder(Outputs(bag_dir=bag), spec, planner=task.planner, seed=task.seed)
        try:
            result = run_recorded(spec, task.planner, task.seed, on_step=rec.observe)
            rec.close(result.end_reason, result.sim_time_s)
        finally:
            rec.close()
        written.append(bag)
    return written


def _add_evaluate_parser(sub: Any) -> None:
    e = sub.add_parser(
        "evaluate",
        help="the simulator's metrics (summary.json, figures) from a ROS 2 bag of a search",
    )
    e.add_argument("bag", type=Path, metavar="BAG", help="a rosbag2 folder (MCAP or sqlite3)")
    e.add_argument("--out", type=Path, help="output folder (default <BAG>/../evaluate)")
    e.add_argument(
        "--params",
        type=Path,
        metavar="FILE",
        help="the robots' specs as a teamsearch ROS parameters file (default: the bag's own "
        "/teamsearch/params)",
    )
    e.add_argument(
        "--topics",
        metavar="FROM:=TO,...",
        help="remap topics, e.g. /map:=/slam/map,/robot1/pose:=/robot1/odom",
    )
    e.set_defaults(handler=_cmd_evaluate)


def _cmd_evaluate(args: argparse.Namespace, stdout: TextIO) -> int:
    from teamsearch.record import require_record_extra

    require_record_extra("evaluate")
    from teamsearch.record.evaluate import evaluate_bag, parse_remaps
    from teamsearch.record.figures import plot_evaluation

    bag = Path(args.bag)
    result = evaluate_bag(bag, params_file=args.params, remap=parse_remaps(args.topics))
    summary = result.summary
    out_dir = _make_dir(args.out if args.out is not None else bag.parent / "evaluate")
    cut = summary["evaluate"]["cut"]
    if cut:
        sys.stderr.write(f"{PROG}: warning: {bag}: {cut}\n")
    _write_json(out_dir / "summary.json", summary)
    rows = [["robot", "poses", "path length", "idle time"]]
    for name, length in summary["path_length_m"].items():
        rows.append(
            [
                name,
                str(summary["evaluate"]["poses"][name]),
                _fmt(length, ".1f", " m"),
                _fmt(summary["evaluate"]["idle_time_s"][name], ".1f", " s"),
            ]
        )
    _table(rows, stdout)
    stdout.write("\n")
    _table(
        [
            ["result", "value"],
            ["target found", "yes" if summary["found"] else "no"],
            ["time to find", _fmt(summary["time_to_find_s"], ".1f", " s")],
            ["time to 95 % coverage", _fmt(summary["time_to_95_coverage_s"], ".1f", " s")],
            ["coverage efficiency", _fmt(summary["coverage_efficiency"], ".2f", " (T_lb / T_95)")],
            ["final coverage", _fmt(100 * summary["final_coverage"], ".1f", " %")],
            ["field-of-view overlap", _fmt(summary["evaluate"]["fov_overlap"], ".2f")],
            ["bag time", _fmt(summary["sim_time_s"], ".1f", " s")],
        ],
        stdout,
    )
    written = [out_dir / "summary.json", *plot_evaluation(result, out_dir)]
    _say_written(written, stdout)
    return 0


# ------------------------------------------------------------------ entry point
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``teamsearch`` command; returns the exit status.

    Args:
        argv: the arguments after the program name (default ``sys.argv[1:]``).

    Returns:
        0 on success, 2 on a usage or input error (one line on stderr), 130 on Ctrl-C.

    >>> main(["bench", "x", "--episodes", "0"])
    2
    """
    try:
        try:
            argl = list(sys.argv[1:] if argv is None else argv)
            if argl[:1] == ["ros"]:  # everything after `ros` belongs to the ROS adapter
                return _cmd_ros(argparse.Namespace(ros_args=argl[1:]), sys.stdout)
            args = build_parser().parse_args(argl)
            return int(args.handler(args, sys.stdout))
        except _UsageError as exc:
            _error(str(exc))
        except TeamsearchError as exc:
            _error(str(exc))
        except SystemExit as exc:  # --help / --version
            return exc.code if isinstance(exc.code, int) else 0
    except KeyboardInterrupt:
        sys.stderr.write(f"\n{PROG}: interrupted\n")
        return 130
    return 2


def _error(message: str) -> None:
    line = " ".join(message.split())  # one line, whatever the message holds
    sys.stderr.write(f"{PROG}: error: {line}\n")
