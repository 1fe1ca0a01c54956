"""File helpers shared by the map readers and writers: safe YAML, checked reads, atomic writes.

Every failure here is an :class:`~teamsearch.errors.InputError` naming the file.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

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


def read_yaml_mapping(path: Path) -> dict[str, Any]:
    """Parse ``path`` with ``yaml.safe_load``; the document must be a mapping."""
    text = read_text(path)
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(str(path), f"YAML does not parse{where}: {problem}") from exc
    if not isinstance(doc, Mapping):
        kind = "empty" if doc is None else f"a {type(doc).__name__}"
        raise InputError(str(path), f"expected a YAML mapping at the top level, got {kind}")
    return {str(k): v for k, v in doc.items()}


def input_error_from_validation(source: str, exc: ValidationError) -> InputError:
    """One InputError for the first pydantic error (an unknown key first, as a misspelt key
    is also reported missing): the key path (``obstacles[2].x_min_m``) and the reason, with
    a count of the other errors.

    >>> from pydantic import BaseModel, ConfigDict
    >>> class M(BaseModel):
    ...     model_config = ConfigDict(extra="forbid", strict=True)
    ...     a: int
    >>> try:
    ...     M.model_validate({"a": "x"})
    ... except ValidationError as e:
    ...     print(input_error_from_validation("f.yaml", e))
    f.yaml: a: Input should be a valid integer
    """
    errors = exc.errors()
    # A misspelt key gives "unknown key" and "missing": the unknown one is the cause.
    first = next((e for e in errors if e.get("type") == "extra_forbidden"), errors[0])
    key = _loc_to_key(first.get("loc", ()))
    reason = str(first.get("msg", "invalid value"))
    if first.get("type") == "extra_forbidden":
        reason = "unknown key"
    elif first.get("type") == "missing":
        reason = "required key is missing"
    elif reason.startswith("Value error, "):
        reason = reason[len("Value error, ") :]
    if len(errors) > 1:
        reason += f" (and {len(errors) - 1} more error{'s' if len(errors) > 2 else ''})"
    return InputError(source, reason, key=key or None)


def _loc_to_key(loc: tuple[int | str, ...] | Any) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and
    ``os.replace``, so ``path`` is either its old content or the complete new one."""
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp_name, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise
