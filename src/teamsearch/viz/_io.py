"""Atomic figure output: render to a temporary file in the same folder, then ``os.replace``."""

from __future__ import annotations

import os
import uuid
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure on its own Agg canvas (no pyplot, no global backend state)."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def temp_path_for(path: Path) -> Path:
    """A fresh temporary path beside ``path`` with the same suffix (writers infer the format)."""
    return path.with_name(f".{path.stem}.{os.getpid()}.{uuid.uuid4().hex[:8]}{path.suffix}")


def save_figure(fig: Figure, path: Path, *, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` atomically (PNG, SVG or PDF by suffix) and return the path."""
    path = Path(path)
    tmp = temp_path_for(path)
    try:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", pad_inches=0.12)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
