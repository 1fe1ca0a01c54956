"""Moving AI ``.map`` grids (Sturtevant 2012, https://movingai.com/benchmarks/formats.html).

A ``.map`` file is four header lines (``type octile``, ``height H``, ``width W``, ``map``) and
then ``H`` rows of ``W`` characters. ``.``, ``G`` and ``S`` are passable; ``@``, ``O``, ``T``
and ``W`` are blocked. CRLF line ends and a missing final newline are accepted.

Orientation. Moving AI's point ``(x, y)`` is column ``x`` of text row ``y`` counted from the
TOP of the file. teamsearch arrays are ``[row, col]`` with row growing with world y, so the
file's last text line is our row 0:

    ``row = height - 1 - y``,  ``col = x``   (:func:`movingai_to_cell`)

:func:`load_movingai_grid` returns the passable grid in the FILE's order (``grid[y, x]``),
which is what the ``.scen`` start/goal coordinates index directly; :func:`load_movingai_map`
returns an :class:`OccupancyMap` in teamsearch's order, with cells of ``resolution_m`` metres
and the origin at the lower-left corner of the bottom text row.

A ``.scen`` file (:func:`load_movingai_scenarios`) is ``version 1`` then one problem per
line, tab-separated: ``bucket map width height start_x start_y goal_x goal_y optimal_length``,
the length for 8-connected moves of cost 1 and √2 without corner cutting.

Reference: N. Sturtevant, "Benchmarks for Grid-Based Pathfinding", IEEE TCIAIG 4(2), 2012.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from teamsearch.errors import InputError
from teamsearch.fileio import read_bytes, read_text
from teamsearch.geometry.frame import Frame
from teamsearch.maps.grid import FREE, OCCUPIED, OccupancyMap

PASSABLE_CHARS: bytes = b".GS"
"""Characters of a passable cell."""
BLOCKED_CHARS: bytes = b"@OTW"
"""Characters of a blocked cell."""


def load_movingai_grid(path: str | Path) -> NDArray[np.bool_]:
    """The passable grid of a ``.map`` file in Moving AI's own order: ``grid[y, x]`` with
    ``y = 0`` the file's FIRST map line (the top).

    Args:
        path: the ``.map`` file.

    Returns:
        Boolean array of shape ``(height, width)``; True where the character is ``.``/``G``/``S``.

    Raises:
        InputError: missing/unreadable file, a malformed header, a row count or row length
            that does not match ``height``/``width``, or an unknown character.
    """
    src = str(path)
    raw = read_bytes(Path(path))
    lines = raw.replace(b"\r\n", b"\n").replace(b"\r", b"\n").split(b"\n")
    header: dict[str, int | str] = {}
    body_start = None
    for i, line in enumerate(lines):
        text = line.strip()
        if not text:
            continue
        if text == b"map":
            body_start = i + 1
            break
        parts = text.split()
        if len(parts) != 2 or parts[0] not in (b"type", b"height", b"width"):
            raise InputError(
                src,
                f"unexpected header line {i + 1}: {line[:40]!r} "
                "(expected 'type', 'height', 'width' or 'map')",
            )
        key = parts[0].decode("ascii")
        if key == "type":
            header[key] = parts[1].decode("ascii", "replace")
            continue
        try:
            value = int(parts[1])
        except ValueError:
            raise InputError(src, f"must be an integer, got {parts[1]!r}", key=key) from None
        if value <= 0:
            raise InputError(src, f"must be > 0, got {value}", key=key)
        header[key] = value
    if body_start is None:
        raise InputError(src, "no 'map' line: not a Moving AI .map file")
    for key in ("height", "width"):
        if key not in header:
            raise InputError(src, "required header line is missing", key=key)
    height, width = int(header["height"]), int(header["width"])
    body = lines[body_start:]
    while body and not body[-1].strip():
        body.pop()
    if len(body) != height:
        raise InputError(
            src, f"header says {height} rows but the file has {len(body)}", key="height"
        )
    lengths = np.fromiter((len(r) for r in body), dtype=np.int64, count=len(body))
    if np.any(lengths != width):
        y = int(np.flatnonzero(lengths != width)[0])
        raise InputError(
            src,
            f"header says {width} columns but map row y={y} has {int(lengths[y])}",
            key="width",
        )
    chars = np.frombuffer(b"".join(body), dtype=np.uint8).reshape(height, width)
    passable = np.isin(chars, np.frombuffer(PASSABLE_CHARS, np.uint8))
    blocked = np.isin(chars, np.frombuffer(BLOCKED_CHARS, np.uint8))
    bad = ~(passable | blocked)
    if bad.any():
        y, x = (int(v) for v in np.argwhere(bad)[0])
        raise InputError(src, f"unknown map character {chr(chars[y, x])!r} at x={x}, y={y}")
    return passable


def load_movingai_map(path: str | Path, *, resolution_m: float | None = None) -> OccupancyMap:
    """A ``.map`` file as an :class:`OccupancyMap` in teamsearch order (row 0 at the bottom).

    Args:
        path: the ``.map`` file.
        resolution_m: cell side in metres (default 1.0), > 0.

    Raises:
        InputError: see :func:`load_movingai_grid`; also a bad resolution or no passable cell.
    """
    res = 1.0 if resolution_m is None else resolution_m
    if not np.isfinite(res) or res <= 0:
        raise InputError(str(path), f"must be finite and > 0, got {res}", key="resolution_m")
    passable = load_movingai_grid(path)
    if not passable.any():
        raise InputError(str(path), "map has no free cell (every cell is blocked)")
    occ = np.where(np.flipud(passable), FREE, OCCUPIED).astype(np.int8)
    frame = Frame(0.0, 0.0, res, passable.shape[0], passable.shape[1])
    return OccupancyMap(frame, occ, source=str(path))


def movingai_to_cell(x: ArrayLike, y: ArrayLike, height: int) -> NDArray[np.int64]:
    """teamsearch ``[row, col]`` cells of Moving AI points: ``row = height - 1 - y, col = x``.

    Args:
        x: Moving AI column(s).
        y: Moving AI row(s), counted from the top.
        height: the map's ``height``.

    Returns:
        ``(N, 2)`` int64 cells; raises ``ValueError`` for a point outside ``[0, height)``.

    >>> movingai_to_cell([0, 3], [0, 1], height=5).tolist()
    [[4, 0], [3, 3]]
    """
    xs = np.atleast_1d(np.asarray(x, dtype=np.int64))
    ys = np.atleast_1d(np.asarray(y, dtype=np.int64))
    if np.any(ys < 0) or np.any(ys >= height) or np.any(xs < 0):
        raise ValueError(f"Moving AI point outside a map of height {height}")
    return np.stack([height - 1 - ys, xs], axis=1)


def cell_to_movingai(cells: ArrayLike, height: int) -> NDArray[np.int64]:
    """Moving AI ``(x, y)`` of teamsearch cells, the inverse of :func:`movingai_to_cell`.

    >>> cell_to_movingai([[4, 0], [3, 3]], height=5).tolist()
    [[0, 0], [3, 1]]
    """
    c = np.atleast_2d(np.asarray(cells, dtype=np.int64))
    if np.any(c[:, 0] < 0) or np.any(c[:, 0] >= height) or np.any(c[:, 1] < 0):
        raise ValueError(f"cell outside a map of height {height}")
    return np.stack([c[:, 1], height - 1 - c[:, 0]], axis=1)


@dataclass(frozen=True)
class MovingAIScenarios:
    """The problems of one ``.scen`` file, in file order.

    Attributes:
        source: the file.
        bucket: ``(K,)`` int64 difficulty bucket.
        map_name: the ``.map`` each problem names (one per file in the benchmark sets).
        width: the map width every problem states.
        height: the map height every problem states.
        start_xy: ``(K, 2)`` int64 Moving AI ``(x, y)`` (y from the top).
        goal_xy: ``(K, 2)`` int64 Moving AI ``(x, y)``.
        optimal_length: ``(K,)`` float64 optimal path length, cells.
    """

    source: str
    bucket: NDArray[np.int64]
    map_name: str
    width: int
    height: int
    start_xy: NDArray[np.int64]
    goal_xy: NDArray[np.int64]
    optimal_length: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.bucket.shape[0])

    def start_cells(self) -> NDArray[np.int64]:
        """Starts as teamsearch ``[row, col]`` cells (:func:`movingai_to_cell`)."""
        return movingai_to_cell(self.start_xy[:, 0], self.start_xy[:, 1], self.height)

    def goal_cells(self) -> NDArray[np.int64]:
        """Goals as teamsearch ``[row, col]`` cells."""
        return movingai_to_cell(self.goal_xy[:, 0], self.goal_xy[:, 1], self.height)


def load_movingai_scenarios(path: str | Path) -> MovingAIScenarios:
    r"""Read a Moving AI ``.scen`` file (version 1).

    Raises:
        InputError: missing file, a version other than 1, a line without nine fields or
            with a non-number, problems naming different maps or sizes, or a start or goal
            outside the stated width × height.

    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "t.map.scen")
    >>> _ = open(p, "w").write("version 1\n0\tt.map\t4\t3\t0\t0\t3\t2\t3.82842712\n")
    >>> s = load_movingai_scenarios(p)
    >>> len(s), s.start_cells().tolist(), s.goal_cells().tolist()
    (1, [[2, 0]], [[0, 3]])
    """
    src = str(path)
    numbered = [
        (i + 1, text) for i, text in enumerate(read_text(Path(path)).splitlines()) if text.strip()
    ]
    if not numbered or numbered[0][1].split() != ["version", "1"]:
        first = numbered[0][1][:40] if numbered else "an empty file"
        raise InputError(src, f"expected first line 'version 1', got {first!r}", key="version")
    rows: list[list[str]] = []
    line_numbers: list[int] = []
    for number, text in numbered[1:]:
        fields = text.split("\t") if "\t" in text else text.split()
        if len(fields) != 9:
            raise InputError(src, f"line {number} has {len(fields)} fields, expected 9")
        rows.append(fields)
        line_numbers.append(number)
    if not rows:
        raise InputError(src, "no problems after the version line")
    names = {r[1] for r in rows}
    sizes = {(r[2], r[3]) for r in rows}
    if len(names) != 1 or len(sizes) != 1:
        raise InputError(src, f"problems name {len(names)} maps and {len(sizes)} map sizes")
    try:
        ints = np.array([[int(v) for v in (r[0], *r[2:8])] for r in rows], dtype=np.int64)
        lengths = np.array([float(r[8]) for r in rows], dtype=np.float64)
    except ValueError as exc:
        raise InputError(src, f"a field is not a number: {exc}") from exc
    width, height = int(ints[0, 1]), int(ints[0, 2])
    xy = ints[:, 3:7]
    bad = (xy[:, [0, 2]] < 0) | (xy[:, [0, 2]] >= width) | (xy[:, [1, 3]] < 0)
    bad |= xy[:, [1, 3]] >= height
    if bad.any():
        number = line_numbers[int(np.flatnonzero(bad.any(axis=1))[0])]
        raise InputError(src, f"line {number}: start or goal outside the {width}x{height} map")
    return MovingAIScenarios(
        source=src,
        bucket=ints[:, 0],
        map_name=rows[0][1],
        width=width,
        height=height,
        start_xy=xy[:, 0:2].copy(),
        goal_xy=xy[:, 2:4].copy(),
        optimal_length=lengths,
    )
