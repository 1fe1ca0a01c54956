"""Project-wide pytest configuration."""

from __future__ import annotations

import faulthandler
import hashlib
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent / "tests" / "ros"))
from ros_support import missing_ros_module

# Modules that must not be imported by --doctest-modules (running them has side effects).
collect_ignore = ["src/teamsearch/__main__.py"]
if missing_ros_module() is not None:
    # without the ros extra these import rclpy or the message packages and cannot load;
    # tests/ros/test_ros_extra.py says why (and fails with CI=true)
    collect_ignore += [f"src/teamsearch/ros/{m}.py"
                       for m in ("messages", "runtime", "server", "agent", "simnode", "core",
                                 "markers", "record", "scored")]

# numba compiles on first call, which would trip Hypothesis's per-example deadline.
settings.register_profile(
    "default", deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "ci", deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.load_profile("ci" if os.environ.get("CI") == "true" else "default")


# A hang that holds the GIL (a numba kernel looping for ever) escapes pytest-timeout: end the
# process from faulthandler's watchdog thread, which needs no GIL, this long after the test's
# own timeout; its dump names the test. Under xdist the worker dies, the test is reported as the
# one it crashed in, and xdist hands the rest of its file to a new worker: a test found started
# but never finished by an earlier worker of the same run then fails at once instead of hanging
# (and killing) worker after worker.
HARD_TIMEOUT_GRACE_S = float(os.environ.get("TEAMSEARCH_TEST_HANG_GRACE_S", "30"))
_terminal_fd: int | None = None


def pytest_configure(config: pytest.Config) -> None:
    global _terminal_fd
    _terminal_fd = os.dup(sys.__stderr__.fileno()) if sys.__stderr__ is not None else None


def _started_file(item: pytest.Item) -> Path | None:
    """Where a worker notes that ``item`` started (None outside xdist: a hang ends the run)."""
    run = getattr(item.config, "workerinput", {}).get("testrunuid")
    if run is None:
        return None
    name = hashlib.sha1(item.nodeid.encode()).hexdigest()
    return Path(tempfile.gettempdir()) / f"teamsearch-pytest-{run}" / name


def _timeout_s(item: pytest.Item) -> float:
    marker = item.get_closest_marker("timeout")
    if marker is not None:
        value = marker.args[0] if marker.args else marker.kwargs.get("timeout", 0)
        return float(value or 0)
    try:
        return float(item.config.getini("timeout") or 0)
    except ValueError:  # pytest-timeout missing: the watchdog still ends a hang
        value = item.config.inicfg.get("timeout", 0)
        return float(getattr(value, "value", value) or 0)


def load_factor() -> float:
    """How many times slower than idle this machine runs now: the 1-minute load per core,
    between 1 and 10 (a machine shared with benchmarks must not turn slow tests into hangs)."""
    try:
        load = os.getloadavg()[0] / (os.cpu_count() or 1)
    except OSError:  # pragma: no cover - no load average on this platform
        return 1.0
    return min(10.0, max(1.0, load))


@pytest.hookimpl(trylast=True)  # after -m / -k have deselected: "selected" means what runs
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Every test's time limit (its ``timeout`` mark, else the ini's) times :func:`load_factor`;
    and one xdist group per test file (``--dist loadgroup`` then runs a file on one worker, so
    its module fixtures are built once, as ``--dist loadfile`` did), except that every test
    marked ``ros`` (real nodes in a private network namespace, whatever its file) goes to the
    one group ``ros``: two ROS tests never run beside each other (a test with its own
    ``xdist_group`` keeps it). A test marked ``subset_of(name)`` is deselected when the test
    ``name`` it is a part of is selected too."""
    factor = load_factor()
    chosen = {item.nodeid.rpartition("::")[2] for item in items}
    covered = [item for item in items
               if (m := item.get_closest_marker("subset_of")) is not None and m.args[0] in chosen]
    if covered:  # the whole run is selected: running its subset too proves nothing more
        config.hook.pytest_deselected(items=covered)
        items[:] = [item for item in items if item not in covered]
    for item in items:
        limit = _timeout_s(item)
        if limit > 0 and factor > 1.0:
            item.add_marker(pytest.mark.timeout(round(limit * factor)), append=False)
        if item.get_closest_marker("xdist_group") is not None:
            continue
        group = "ros" if item.get_closest_marker("ros") else item.nodeid.split("::")[0]
        item.add_marker(pytest.mark.xdist_group(group))


_HUNG_BEFORE = pytest.StashKey[bool]()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    limit = _timeout_s(item)
    started = _started_file(item)
    item.stash[_HUNG_BEFORE] = started is not None and started.exists()
    if started is not None and not item.stash[_HUNG_BEFORE]:
        started.parent.mkdir(exist_ok=True)
        started.touch()
    if limit > 0 and _terminal_fd is not None:
        faulthandler.dump_traceback_later(
            limit + HARD_TIMEOUT_GRACE_S, exit=True, file=_terminal_fd)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        if started is not None and not item.stash[_HUNG_BEFORE]:
            started.unlink(missing_ok=True)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    if item.stash.get(_HUNG_BEFORE, False):
        pytest.fail(f"an earlier worker started this test and was ended by the watchdog "
                    f"after {_timeout_s(item) + HARD_TIMEOUT_GRACE_S:g} s (a hang)",
                    pytrace=False)
