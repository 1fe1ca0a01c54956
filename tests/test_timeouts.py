"""A hanging test fails in seconds and the run goes on (pytest-timeout + conftest's watchdog)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

HANGS = '''
import time

from numba import njit


@njit
def spin(n):
    i = 0
    while n > 0:
        i += 1
    return i


spin(0)  # compiled while collecting, so the test's time limit is all spinning


def test_python_hang():
    time.sleep(100_000)


def test_numba_hang():  # holds the GIL: no signal or Python thread can stop it
    spin(1)


def test_after_the_hangs():
    assert True
'''


# the hooks of the repository's conftest.py, in a folder of their own
CONFTEST = f'''
import importlib.util

spec = importlib.util.spec_from_file_location("root_conftest", {str(REPO / "conftest.py")!r})
root = importlib.util.module_from_spec(spec)
spec.loader.exec_module(root)
pytest_configure = root.pytest_configure
pytest_runtest_protocol = root.pytest_runtest_protocol
pytest_runtest_setup = root.pytest_runtest_setup
'''


@pytest.mark.slow
@pytest.mark.timeout(3600)  # a pytest run of its own, with xdist workers
def test_a_python_and_a_numba_hang_fail_in_seconds_and_the_rest_runs(tmp_path: Path) -> None:
    (tmp_path / "test_hangs.py").write_text(HANGS, encoding="utf-8")
    (tmp_path / "conftest.py").write_text(CONFTEST, encoding="utf-8")
    (tmp_path / "pytest.ini").write_text("[pytest]\ntimeout = 5\n", encoding="utf-8")
    env = {**os.environ, "TEAMSEARCH_TEST_HANG_GRACE_S": "2"}
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-n", "1",
         "--dist", "loadfile", "-q", "test_hangs.py"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=3000, check=False)
    wall = time.monotonic() - t0
    out = proc.stdout + proc.stderr
    assert proc.returncode == 1, out
    assert "1 passed" in out, out  # the test after the hangs still ran
    assert "test_python_hang" in out and "test_numba_hang" in out, out
    # the numba hang ended its worker (the watchdog), and the test was not run again
    assert "crashed while running" in out and "ended by the watchdog" in out, out
    assert wall < 3000, wall  # never the long sleep (seconds when idle), nor a spin for ever
