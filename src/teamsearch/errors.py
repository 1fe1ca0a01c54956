"""The one error family every layer raises for bad input or impossible requests.

The CLI catches :class:`TeamsearchError`, prints ``str(error)`` on one line and exits 2.
"""

from __future__ import annotations


class TeamsearchError(Exception):
    """Base class of every error teamsearch raises on purpose."""


class InputError(TeamsearchError):
    """A file, flag, parameter or message from outside is invalid.

    Args:
        source: what was read: a file path, ``--flag``, a ROS topic or parameter name.
        reason: what is wrong and what was expected.
        key: the key path inside the source (``agents[1].max_speed_mps``), if any.

    >>> str(InputError("maps/a.yaml", "must be > 0, got -1", key="resolution"))
    'maps/a.yaml: resolution: must be > 0, got -1'
    """

    def __init__(self, source: str, reason: str, *, key: str | None = None) -> None:
        self.source = str(source)
        self.reason = reason
        self.key = key
        where = f"{self.source}: {key}" if key else self.source
        super().__init__(f"{where}: {reason}")

    def __reduce__(self) -> tuple[object, ...]:
        # picklable with its keyword argument, so it crosses process pools and Dask intact
        return (_rebuild_input_error, (type(self), self.source, self.reason, self.key))


def _rebuild_input_error(
    cls: type[InputError], source: str, reason: str, key: str | None
) -> InputError:
    return cls(source, reason, key=key)


class OutOfBoundsError(TeamsearchError, ValueError):
    """A world point or a cell lies outside a :class:`~teamsearch.geometry.Frame`."""


class WorkerLostError(TeamsearchError):
    """A bench worker process died in the middle of an episode (killed, or out of memory): the
    episodes finished before are kept, and the same command resumes the bench."""


class PlanningError(TeamsearchError):
    """A planning request is impossible, e.g. a robot starts inside an obstacle."""
