"""The bench's results table: one CSV row per finished episode, appended durably, resumable.

Durability rule: a row is appended as one ``write`` of a complete line followed by ``flush`` and
``os.fsync``, so after a crash (Ctrl-C, ``kill -9``, power loss) the file holds every finished
episode plus at most one torn last line. :meth:`ResultsTable.open` drops that torn line (by
rewriting the file atomically: a temporary file in the same folder, then ``os.replace``) and
reports which episodes are already done, so a restarted bench skips them.

Cells are written as text: ``None`` as the empty string, booleans as ``true``/``false``, floats
with ``repr`` (round-trips exactly). :func:`parse_cell` reverses that.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from teamsearch import fileio
from teamsearch.errors import InputError

Cell = str | int | float | bool | None
"""One CSV value before formatting / after parsing."""
Row = dict[str, Cell]
"""One episode's flattened summary."""

KEY_COLUMNS: tuple[str, ...] = ("scenario", "planner", "agents", "episode")
"""The columns that identify an episode of a bench."""

FLATTENED_DICTS: frozenset[str] = frozenset({"plan_ms", "decomposition"})
"""Summary fields that are dicts of statistics, flattened to ``<field>_<stat>`` columns."""


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) back while a row is written, so it cannot tear the row.

    A pending SIGINT is delivered when the block ends. Where ``pthread_sigmask`` does not
    exist (Windows) or off the main thread, this does nothing; a ``kill -9`` can still tear
    the last line, which :meth:`ResultsTable.open` drops.
    """
    import signal
    import threading

    block = hasattr(signal, "pthread_sigmask") and (
        threading.current_thread() is threading.main_thread()
    )
    if block:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if block:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def format_cell(value: Cell) -> str:
    """Text of one CSV cell.

    >>> [format_cell(v) for v in (None, True, 3, 0.1, "a")]
    ['', 'true', '3', '0.1', 'a']
    """
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def parse_cell(text: str) -> Cell:
    """Value of one CSV cell written by :func:`format_cell`.

    >>> [parse_cell(t) for t in ("", "true", "3", "0.1", "a", "nan")]
    [None, True, 3, 0.1, 'a', nan]
    """
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def flatten_summary(summary: Mapping[str, Any]) -> Row:
    """The scalar columns of an episode summary.

    Scalars are kept; the statistics dicts in :data:`FLATTENED_DICTS` become ``<key>_<stat>``;
    any other dict of scalars (per-agent values such as ``path_length_m``) is stored as compact
    JSON in one column so that the header does not depend on the team; lists (the entropy and
    coverage curves) and nested dicts (the resolved configuration) stay in the per-run JSON only.

    >>> flatten_summary({"found": True, "plan_ms": {"median": 2.0, "count": 3},
    ...                  "path_length_m": {"a": 1.5}, "entropy_curve": [[0, 1]]})
    {'found': True, 'plan_ms_median': 2.0, 'plan_ms_count': 3, 'path_length_m': '{"a":1.5}'}
    """
    row: Row = {}
    for key, value in summary.items():
        if value is None or isinstance(value, (bool, int, float, str)):
            row[key] = value
        elif isinstance(value, Mapping) and all(
            v is None or isinstance(v, (bool, int, float, str)) for v in value.values()
        ):
            if key in FLATTENED_DICTS:
                for sub, v in value.items():
                    row[f"{key}_{sub}"] = v
            else:
                row[key] = json.dumps(dict(value), separators=(",", ":"))
    return row


def row_key(row: Mapping[str, Cell]) -> tuple[str, str, int, int]:
    """``(scenario, planner, agents, episode)`` of a row."""
    agents, episode = row["agents"], row["episode"]
    if not isinstance(agents, int) or not isinstance(episode, int):
        raise ValueError(f"row has no integer agents/episode: {dict(row)}")
    return (str(row["scenario"]), str(row["planner"]), agents, episode)


def atomic_write_text(path: Path, text: str) -> None:
    """:func:`teamsearch.fileio.atomic_write_text` with Ctrl-C held back until the rename,
    so an interrupt leaves no temporary file behind and never a partial one."""
    with _sigint_deferred():
        fileio.atomic_write_text(path, text)


def _csv_text(header: Sequence[str], rows: Iterable[Mapping[str, Cell]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([format_cell(r.get(c)) for c in header])
    return buf.getvalue()


class ResultsTable:
    """An append-only, crash-safe ``results.csv`` (one row per finished episode).

    Use :meth:`open`, then :meth:`append` for each finished episode, then optionally
    :meth:`finalize` to rewrite the rows in task order.

    Attributes:
        path: the CSV file.
        header: its columns (empty until the first row is known).
        rows: every row, in file order.
    """

    def __init__(self, path: Path, header: list[str], rows: list[Row]) -> None:
        self.path = Path(path)
        self.header = header
        self.rows = rows

    @classmethod
    def open(cls, path: Path) -> ResultsTable:
        """Read an existing table, repairing a torn last line; an absent file is an empty table.

        Raises:
            InputError: if the file is not a results table (no key columns, or a row in the
                middle that does not parse).
        """
        path = Path(path)
        if not path.exists():
            return cls(path, [], [])
        raw = path.read_text(encoding="utf-8")
        lines = raw.split("\n")
        torn = not raw.endswith("\n") and raw != ""
        complete = lines[:-1]  # the piece after the last newline is '' or a torn line
        if not complete:
            if raw:
                atomic_write_text(path, "")
            return cls(path, [], [])
        parsed = list(csv.reader(complete))
        header = parsed[0]
        missing = [c for c in KEY_COLUMNS if c not in header]
        if missing:
            raise InputError(str(path), f"not a teamsearch results table (no {missing} column)")
        rows: list[Row] = []
        seen: set[tuple[str, str, int, int]] = set()
        duplicate = False
        for i, cells in enumerate(parsed[1:], start=2):
            if len(cells) != len(header):
                raise InputError(
                    str(path), f"line {i} has {len(cells)} cells, expected {len(header)}"
                )
            row = {c: parse_cell(v) for c, v in zip(header, cells)}
            row["scenario"] = cells[header.index("scenario")]
            row["planner"] = cells[header.index("planner")]
            try:
                key = row_key(row)
            except ValueError as exc:
                raise InputError(str(path), f"line {i}: {exc}") from None
            if key in seen:
                duplicate = True
                continue
            seen.add(key)
            rows.append(row)
        table = cls(path, header, rows)
        if torn or duplicate:
            table._rewrite(table.rows)
        return table

    def done_keys(self) -> set[tuple[str, str, int, int]]:
        """Keys of the episodes already in the table."""
        return {row_key(r) for r in self.rows}

    def append(self, row: Row) -> None:
        """Append one complete row durably (one write, flush, fsync).

        The header is fixed by the first row; a later row with new columns rewrites the table
        atomically with the extended header first (e.g. continuous-search fields).
        """
        new = [c for c in row if c not in self.header]
        if not self.header or new:
            self.header = [*self.header, *new]
            self.rows.append(dict(row))
            self._rewrite(self.rows)
            return
        line = _csv_text(self.header, [row]).split("\n", 1)[1]
        with _sigint_deferred(), open(self.path, "a", encoding="utf-8", newline="") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())
        self.rows.append(dict(row))

    def finalize(self, order: Sequence[tuple[str, str, int, int]]) -> None:
        """Rewrite the table atomically with its rows sorted in ``order`` (task order)."""
        rank = {k: i for i, k in enumerate(order)}
        self.rows.sort(key=lambda r: rank.get(row_key(r), len(rank)))
        self._rewrite(self.rows)

    def _rewrite(self, rows: Sequence[Row]) -> None:
        atomic_write_text(self.path, _csv_text(self.header, rows) if self.header else "")


def throughput(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Episodes per CPU-minute over the rows that carry ``cpu_s`` (the CPU time of each
    episode in its worker, start-up and warm-up excluded): the bench's speed whatever the
    number of workers or the load beside it.

    >>> throughput([{"cpu_s": 1.5}, {"cpu_s": 4.5}, {}])
    {'episodes': 2, 'episode_cpu_s': 6.0, 'episodes_per_cpu_minute': 20.0}
    """
    cpu = [float(r["cpu_s"]) for r in rows if isinstance(r.get("cpu_s"), (int, float))]
    total = sum(cpu)
    return {"episodes": len(cpu), "episode_cpu_s": total,
            "episodes_per_cpu_minute": 60.0 * len(cpu) / total if total > 0 else None}
