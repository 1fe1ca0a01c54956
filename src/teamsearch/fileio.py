"""Files at the edge: checked reads, safe YAML, and atomic writes.

Every read failure is an :class:`~teamsearch.errors.InputError` naming the file. Every write
goes to a temporary file in the destination's folder, then ``os.replace``: a reader (or a
crash, or Ctrl-C) sees either the old file or the complete new one, never a part.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from teamsearch.errors import InputError


def read_bytes(path: Path) -> bytes:
    """The bytes of ``path``; a missing, unreadable or non-regular file is an InputError."""
    if not path.exists():
        raise InputError(str(path), "file does not exist")
    if not path.is_file():
        raise InputError(str(path), "is not a regular file")
    try:
        return path.read_bytes()
    except OSError as exc:
        raise InputError(str(path), f"cannot read: {exc.strerror or exc}") from exc


def read_text(path: Path) -> str:
    """The UTF-8 text of ``path`` (see :func:`read_bytes`)."""
    data = read_bytes(path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        reason = f"is not UTF-8 text ({exc.reason} at byte {exc.start})"
        raise InputError(str(path), reason) from exc


def parse_yaml(text: str, source: str) -> Any:
    """``yaml.safe_load`` of ``text``; a syntax error is an InputError with line and column."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(source, f"YAML does not parse{where}: {problem}") from exc


def read_yaml_mapping(path: Path) -> dict[str, Any]:
    """Parse ``path`` with ``yaml.safe_load``; the document must be a mapping."""
    doc = parse_yaml(read_text(path), str(path))
    if not isinstance(doc, Mapping):
        kind = "empty" if doc is None else f"a {type(doc).__name__}"
        raise InputError(str(path), f"expected a YAML mapping at the top level, got {kind}")
    return {str(k): v for k, v in doc.items()}


@contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a fresh temporary path beside ``path`` (same suffix, so writers that infer the
    format from it work); on success it replaces ``path``, on any exception it is removed.

    The temporary file is created by the writer with the user's umask (unlike ``mkstemp``,
    which would leave a 0600 file behind the rename).

    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> with atomic_output(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    >>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('hello', ['a.txt'])
    """
    target = Path(path)
    tmp = target.with_name(f".{target.stem}.{os.getpid()}.{uuid.uuid4().hex[:8]}{target.suffix}")
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically and durably (fsync before the rename)."""
    with atomic_output(path) as tmp, open(tmp, "xb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically (``\\n`` line ends kept as given)."""
    atomic_write_bytes(path, text.encode("utf-8"))
