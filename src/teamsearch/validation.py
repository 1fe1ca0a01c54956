"""One error message from a pydantic validation failure, for files and parameters users write."""

from __future__ import annotations

from pydantic import ValidationError

from teamsearch.errors import InputError

# pydantic's tags for union members and validators inside a location: not user keys.
_TYPE_TAGS = frozenset({"float", "int", "str", "bool", "none", "dict", "list"})


def key_path(loc: tuple[int | str, ...]) -> str:
    """``agents[1].max_speed_mps`` from a pydantic error location."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif "[" in part or "'" in part or "(" in part or part in _TYPE_TAGS:
            continue
        else:
            out += ("." if out else "") + part
    return out


def _reason(error: object) -> str:
    e = error if isinstance(error, dict) else {}
    kind = e.get("type")
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    return str(e.get("msg", "invalid value")).removeprefix("Value error, ")


def input_error_from_validation(source: str, exc: ValidationError) -> InputError:
    """One :class:`InputError` for a pydantic failure: the key path and the reason.

    An unknown key is reported first (a misspelt key is also reported missing, the unknown
    one is the cause); otherwise the error that got furthest into the document (of a union's
    failed members, the one that matched best). Other problems are counted.

    >>> from pydantic import BaseModel, ConfigDict
    >>> class M(BaseModel):
    ...     model_config = ConfigDict(extra="forbid", strict=True)
    ...     a: int
    >>> try:
    ...     M.model_validate({"a": "x", "b": 1})
    ... except ValidationError as e:
    ...     print(input_error_from_validation("f.yaml", e))
    f.yaml: b: unknown key (and 1 more problem)
    """
    errors = exc.errors()
    unknown = [e for e in errors if e.get("type") == "extra_forbidden"]
    first = unknown[0] if unknown else max(errors, key=lambda e: len(key_path(tuple(e["loc"]))))
    key = key_path(tuple(first["loc"]))
    reason = _reason(first)
    same = [e for e in errors if key_path(tuple(e["loc"])) == key]
    if len(same) > 1 and first.get("type") not in ("value_error", "extra_forbidden"):
        reasons = {_reason(e) for e in same}
        custom = [r for r in reasons if r.startswith("must be")]
        reason = custom[0] if custom else "; ".join(sorted(reasons))
    others = len({key_path(tuple(e["loc"])) for e in errors}) - 1
    if others:
        reason += f" (and {others} more problem{'s' if others > 1 else ''})"
    return InputError(source, reason, key=key or None)
