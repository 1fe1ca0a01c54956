"""Animation of one episode: known map, target belief, fields of view, chosen paths, candidates.

Each frame is one recorded :class:`~teamsearch.sim.metrics.Snapshot` of the team's knowledge:
the known map (unknown grey, free white, obstacles dark), the target belief blended on top as
a heat map (normalised to its maximum in that frame, so the most likely cells are always the
brightest), each robot's square field of view, trail and current pose in its own colour, the
path it is following from the latest replanning (dashed) with its candidate goals (small
hollow diamonds), and the true target (red star).

GIF via matplotlib's ``PillowWriter`` by default; ``.mp4`` via ``FFMpegWriter`` when ffmpeg
is installed. The file is rendered to a temporary file beside the destination, then renamed.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.animation import FFMpegWriter, PillowWriter
from matplotlib.cm import ScalarMappable
from matplotlib.colors import ListedColormap, Normalize
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from numpy.typing import NDArray
from PIL import Image

from teamsearch.errors import InputError
from teamsearch.fileio import atomic_output
from teamsearch.maps.grid import OccupancyMap
from teamsearch.sim.metrics import EpisodeResult, History, PlanEvent, Snapshot
from teamsearch.sim.specs import ScenarioSpec
from teamsearch.viz._io import new_figure
from teamsearch.viz.episode_plots import map_rgb
from teamsearch.viz.palette import TARGET_COLOR, robot_color

BELIEF_CMAP = "YlOrRd"
"""Colour map of the belief overlay (dark red = most likely)."""
HIDDEN_OBSTACLE_RGB = (0.62, 0.62, 0.62)
"""True obstacles the team has not seen yet (drawn for the viewer, unknown to the robots)."""


class _CanvasGifWriter(PillowWriter):
    """``PillowWriter`` that takes each frame from the figure's Agg buffer as it stands.

    The caller blits only the artists that change (the layout, axes, ticks, legend and colour
    bar are rendered once), so a frame costs a fraction of a full ``savefig``. Frames are
    quantised with Pillow's fast octree (GIF holds 256 colours anyway).
    """

    _frames: list[Image.Image]

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        canvas: Any = self.fig.canvas
        rgba = np.asarray(canvas.buffer_rgba())
        im = Image.fromarray(rgba[..., :3].copy(), "RGB")
        self._frames.append(im.quantize(colors=255, method=Image.Quantize.FASTOCTREE))


class _CanvasFFMpegWriter(FFMpegWriter):
    """``FFMpegWriter`` fed from the figure's Agg buffer (see :class:`_CanvasGifWriter`)."""

    _proc: Any

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        canvas: Any = self.fig.canvas
        self._proc.stdin.write(np.asarray(canvas.buffer_rgba()).tobytes())


def _belief_cmap() -> ListedColormap:
    # the light end of the colour map is indistinguishable from free space: start at 20 %
    return ListedColormap(colormaps[BELIEF_CMAP](np.linspace(0.2, 1.0, 256)))


def ffmpeg_available() -> bool:
    """Whether an ``ffmpeg`` executable is on ``PATH`` (needed for ``.mp4``)."""
    return shutil.which("ffmpeg") is not None


def blend_belief(
    base_rgb: NDArray[np.float64],
    belief: NDArray[Any],
    occupied: NDArray[np.bool_],
    *,
    max_alpha: float = 0.6,
) -> NDArray[np.float64]:
    """Blend the belief over a map image: ``rgb = (1-a)·base + a·cmap(b/max b)``, ``a ∝ b/max b``.

    Obstacle cells keep their colour. Vectorised over the grid.

    >>> base = np.ones((1, 2, 3))
    >>> out = blend_belief(base, np.array([[0.0, 1.0]]), np.zeros((1, 2), bool))
    >>> out[0, 0].tolist(), bool(out[0, 1].sum() < 3)
    ([1.0, 1.0, 1.0], True)
    """
    b = np.asarray(belief, dtype=np.float64)
    top = float(b.max()) if b.size else 0.0
    rel = b / top if top > 0 else np.zeros_like(b)
    colors = _belief_cmap()(rel)[..., :3]
    alpha = (max_alpha * rel)[..., None]
    # over white, not over the grey of unknown cells, so the heat map keeps its colours
    base = np.where((rel > 0.02)[..., None], 1.0, base_rgb)
    out = (1.0 - alpha) * base + alpha * colors
    out[occupied] = base_rgb[occupied]
    return np.asarray(out, dtype=np.float64)


def knowledge_rgb(
    true_map: OccupancyMap, known: NDArray[np.int8], belief: NDArray[Any]
) -> NDArray[np.float64]:
    """One animation frame's image: known map with the belief blended on, hidden obstacles grey.

    Seen obstacles are dark, true obstacles not yet seen mid grey (so the viewer sees the
    world the robots do not), everything else the belief blend of :func:`blend_belief`.
    """
    base = map_rgb(true_map, known)
    occupied = true_map.occupied_mask
    out = blend_belief(base, belief, occupied)
    out[occupied & (np.asarray(known) < 0)] = HIDDEN_OBSTACLE_RGB
    return out


def frame_steps(n_steps: int, max_frames: int) -> list[int]:
    """Indices of the recorded steps drawn as frames: at most ``max_frames``, evenly spaced,
    always the first and the last.

    >>> frame_steps(10, 4)
    [0, 3, 6, 9]
    >>> frame_steps(3, 10)
    [0, 1, 2]
    """
    if n_steps <= 0:
        return []
    if n_steps <= max_frames:
        return list(range(n_steps))
    return [int(i) for i in np.unique(np.round(np.linspace(0, n_steps - 1, max_frames)))]


def _latest_snapshot(snaps: tuple[Snapshot, ...], t: float) -> Snapshot | None:
    times = np.array([s.time_s for s in snaps])
    i = int(np.searchsorted(times, t + 1e-9, side="right")) - 1
    return snaps[max(i, 0)] if snaps else None


def _latest_plan(plans: tuple[PlanEvent, ...], t: float) -> PlanEvent | None:
    best = None
    for p in plans:
        if p.time_s <= t + 1e-9:
            best = p
        else:
            break
    return best


def save_animation(
    spec: ScenarioSpec,
    result: EpisodeResult,
    path: Path,
    *,
    fps: int = 8,
    max_frames: int = 120,
    dpi: int = 80,
    on_frame: Callable[[int, int], None] | None = None,
) -> Path:
    """Render the episode to ``path`` (``.gif``, or ``.mp4`` when ffmpeg exists).

    Args:
        spec: the scenario (true map, robots).
        result: an episode run with ``record_history=True``.
        path: output file; its suffix chooses the format.
        fps: frames per second of the file.
        max_frames: at most this many frames, evenly spaced over the recorded steps; each
            shows the latest knowledge snapshot at its time.
        dpi: resolution.
        on_frame: called with ``(frames done, total)`` after each frame (a progress bar).

    Returns:
        ``path``.

    Raises:
        ValueError: the result has no history.
        InputError: ``.mp4`` without ffmpeg, or another suffix.
    """
    if result.history is None:
        raise ValueError("the episode was run without record_history=True")
    hist: History = result.history
    path = Path(path)
    suffix = path.suffix.lower()
    writer: Any
    if suffix == ".gif":
        writer = _CanvasGifWriter(fps=fps)
    elif suffix == ".mp4":
        if not ffmpeg_available():
            raise InputError(str(path), "MP4 needs ffmpeg on PATH; write a .gif instead")
        writer = _CanvasFFMpegWriter(fps=fps, codec="h264")
    else:
        raise InputError(str(path), f"animation format {suffix!r}: use .gif or .mp4")

    frame = spec.true_map.frame
    snaps = hist.snapshots
    steps = frame_steps(len(hist.times_s), max_frames)

    aspect = frame.height_m / frame.width_m
    # even pixel sizes: H.264 needs them, and FFMpegWriter would otherwise resize the figure
    width_in = 2 * round(6.4 * dpi / 2) / dpi
    height_in = 2 * round(max(3.2, min(8.0, 5.0 * aspect + 0.9)) * dpi / 2) / dpi
    fig = new_figure(width_in, height_in)
    engine: Any = fig.get_layout_engine()
    engine.set(w_pad=0.12, h_pad=0.08)  # room for the y label at the left edge
    ax = fig.add_subplot()
    base0 = map_rgb(spec.true_map, snaps[0].known if snaps else None)
    img = ax.imshow(base0, origin="lower", extent=frame.extent, interpolation="nearest")
    ax.set_xlim(frame.extent[0], frame.extent[1])
    ax.set_ylim(frame.extent[2], frame.extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    n = len(hist.agents)
    trails, poses, fovs, paths, cands = [], [], [], [], []
    for i in range(n):
        c = robot_color(i)
        w = hist.fov_half_width_m[i]
        fov = Rectangle((0, 0), 2 * w, 2 * w, facecolor=c, alpha=0.18, edgecolor=c, lw=1.0)
        ax.add_patch(fov)
        fovs.append(fov)
        trails.append(ax.plot([], [], color=c, linewidth=1.2, alpha=0.8)[0])
        paths.append(ax.plot([], [], color=c, linewidth=1.4, linestyle="--")[0])
        cands.append(
            ax.plot(
                [],
                [],
                linestyle="none",
                marker="D",
                markersize=4,
                markerfacecolor="none",
                markeredgecolor=c,
                alpha=0.8,
            )[0]
        )
        poses.append(
            ax.plot(
                [],
                [],
                marker="o",
                markersize=8,
                color=c,
                markeredgecolor="black",
                markeredgewidth=0.7,
            )[0]
        )
    target = ax.plot(
        [],
        [],
        marker="*",
        markersize=15,
        color=TARGET_COLOR,
        markeredgecolor="black",
        markeredgewidth=0.6,
    )[0]
    handles = [
        Line2D([], [], color=robot_color(i), marker="o", label=hist.agents[i]) for i in range(n)
    ]
    handles += [
        Line2D([], [], color="0.3", linestyle="--", label="chosen path"),
        Line2D(
            [],
            [],
            color="0.3",
            marker="D",
            markerfacecolor="none",
            linestyle="none",
            label="candidate goals",
        ),
        Line2D([], [], marker="*", color=TARGET_COLOR, linestyle="none", label="target"),
    ]
    fig.legend(handles=handles, loc="outside right upper", fontsize=7, frameon=False)
    cbar_ax = fig.colorbar(
        ScalarMappable(norm=Normalize(0.0, 1.0), cmap=_belief_cmap()),
        ax=ax,
        fraction=0.04,
        pad=0.02,
        location="bottom",
    )
    cbar_ax.set_label("target belief (relative to its maximum)", fontsize=8)
    title = ax.set_title("", fontsize=9)

    title.set_text(f"{result.scenario} · {result.planner} · t = 000.0 s  · TARGET FOUND")
    fig.set_dpi(dpi)
    fig.draw_without_rendering()  # lay out once (with every artist); frames keep that layout
    fig.set_layout_engine("none")
    dynamic: list[Any] = [img, *fovs, *trails, *paths, *cands, *poses, target, title]
    for artist in dynamic:
        artist.set_animated(True)
    canvas: Any = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    shown: Snapshot | None = None
    with atomic_output(path) as tmp, writer.saving(fig, str(tmp), dpi):
        for done, k in enumerate(steps, start=1):
            t = float(hist.times_s[k])
            snap = _latest_snapshot(snaps, t)
            if snap is not None and snap is not shown:
                img.set_data(knowledge_rgb(spec.true_map, snap.known, snap.belief))
                shown = snap
            plan = _latest_plan(hist.plans, t)
            for i, name in enumerate(hist.agents):
                x, y = hist.poses[k, i, 0], hist.poses[k, i, 1]
                w = hist.fov_half_width_m[i]
                fovs[i].set_xy((x - w, y - w))
                trails[i].set_data(hist.poses[: k + 1, i, 0], hist.poses[: k + 1, i, 1])
                poses[i].set_data([x], [y])
                wp = plan.waypoints_xy.get(name) if plan else None
                if wp is not None and len(wp):
                    paths[i].set_data(np.r_[x, wp[:, 0]], np.r_[y, wp[:, 1]])
                else:
                    paths[i].set_data([], [])
                cg = plan.candidate_goals_xy.get(name) if plan else None
                if cg is not None and len(cg):
                    cands[i].set_data(cg[:, 0], cg[:, 1])
                else:
                    cands[i].set_data([], [])
            if len(hist.target_xy):
                target.set_data([hist.target_xy[k, 0]], [hist.target_xy[k, 1]])
            found = (
                result.found
                and result.time_to_find_s is not None
                and t >= result.time_to_find_s - 1e-9
            )
            title.set_text(
                f"{result.scenario} · {result.planner} · t = {t:5.1f} s"
                + ("  · TARGET FOUND" if found else "")
            )
            canvas.restore_region(background)
            for artist in dynamic:
                ax.draw_artist(artist)
            writer.grab_frame()
            if on_frame is not None:
                on_frame(done, len(steps))
    return path
