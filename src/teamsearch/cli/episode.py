"""One episode from the command line (``demo``, ``run``): resolve, run, write the summary and
the figures; notes on long episodes and large maps; progress bars."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, TextIO

from teamsearch.cli.output import (
    _check_planner,
    _make_dir,
    _print_episode,
    _say_written,
    _write_json,
)
from teamsearch.cli.record import _open_recorder
from teamsearch.errors import InputError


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

    from teamsearch.experiments.estimate import estimate_episode_wall_s, format_duration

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
