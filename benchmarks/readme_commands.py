"""Run every command of README.md, top to bottom, in one fresh folder, as a new user would.

    .venv/bin/python benchmarks/readme_commands.py [--workdir DIR] [--list] [--fast]
    TEAMSEARCH_README_EPISODES=1 TEAMSEARCH_README_MAX_TIME=3 \\
        .venv/bin/python benchmarks/readme_commands.py          # every command, CI-sized
    TEAMSEARCH_README_MAX_TIME=3 .venv/bin/python benchmarks/readme_commands.py --fast

Every line of every ```bash block of the README is a command (a trailing ``\\`` continues it, a
``#`` starts a comment), run with ``bash -c`` in ``--workdir`` (default: this clone's root, where
``../shared/data`` is the shared data, as the README assumes) with this interpreter's ``bin/``
first on ``PATH``, so ``teamsearch`` is the installed command. A command ending in ``&`` runs
in the background until the end (the Dask scheduler and worker); ``teamsearch ros serve`` /
``ros agent`` are servers: in a block that starts ``ros sim`` they are started just before it,
in the background, as a user does in another terminal, and stopped when it ends; an ``agent``
line beside a ``serve`` line is the "or instead" alternative and is not run.

Not run, and listed as such: installing (``source``, ``python3 -m venv``, ``pip install``: a
fresh clone's ``make demo`` does that), and ``make test`` (the whole suite). ``make demo`` runs
as ``teamsearch demo`` (what it runs once the venv exists).

Two environment variables shrink the work so that it fits CI, and nothing else changes:

* ``TEAMSEARCH_README_EPISODES=K``: every ``teamsearch bench`` runs ``--episodes K``;
* ``TEAMSEARCH_README_MAX_TIME=S``: every ``run``, ``bench``, ``ros sim`` and ``ros demo`` gets
  ``--max-time S``; a ``ros sim`` / ``ros demo`` that then ends unfound (exit 1) counts as run.

``--fast`` is the subset the default test run takes (well under a minute of CPU): every
``bench`` with ``--dry-run`` (its flags, scenarios, size and estimate are checked, no episode
runs), ``demo`` with ``--no-animation``, and the ROS nodes and the Dask cluster left out
(listed as such; ``ros --help`` and ``ros params`` still run). Everything else runs as above.

As root the script first re-runs itself in a private network namespace (``unshare -n``, loopback
up), so the ROS nodes and the Dask scheduler reach nothing but loopback. Exit status 0 when
every command succeeded; a table of every command, its status and wall time is printed.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
EPISODES_ENV = "TEAMSEARCH_README_EPISODES"
MAX_TIME_ENV = "TEAMSEARCH_README_MAX_TIME"
NETNS_FLAG = "TEAMSEARCH_README_NETNS"
INSTALL = ("source ", "python3 -m venv", "pip install")
SERVERS = ("teamsearch ros serve", "teamsearch ros agent")
TIMED = ("teamsearch run ", "teamsearch bench ", "teamsearch ros sim ", "teamsearch ros demo")


@dataclass(frozen=True)
class Command:
    """One README command: its text as written, the block it is in, and what to do with it."""

    text: str
    block: int
    action: str  # "run", "background", "server", or "skip: <why>"


def readme_blocks(readme: Path) -> list[list[str]]:
    """The commands of each ```bash block (continuations joined, comments dropped)."""
    blocks: list[list[str]] = []
    current: list[str] | None = None
    pending = ""
    for raw in readme.read_text(encoding="utf-8").splitlines():
        line = raw.rstrip()
        if current is None:
            if line.strip() == "```bash":
                current = []
            continue
        if line.strip() == "```":
            blocks.append(current)
            current = None
            continue
        line = pending + line.strip()
        if line.endswith("\\"):
            pending = line[:-1].rstrip() + " "
            continue
        pending = ""
        words = shlex.split(line, comments=True)
        if not words:
            continue
        # keep the command as the user types it (braces, quotes), minus its comment
        cut = re.search(r"\s+#", line)
        text = line[: cut.start()] if cut and not line.lstrip().startswith("#") else line
        current.append(text.strip())
    return blocks


def plan(readme: Path) -> list[Command]:
    """Every README command with its action (see the module docstring)."""
    out: list[Command] = []
    for b, lines in enumerate(readme_blocks(readme)):
        has_sim = any(ln.startswith("teamsearch ros sim") for ln in lines)
        has_serve = any(ln.startswith("teamsearch ros serve") for ln in lines)
        servers = [ln for ln in lines if ln.startswith(SERVERS)]
        for ln in lines:
            if ln.startswith(INSTALL):
                action = "skip: installs teamsearch (a fresh clone's `make demo` does that)"
            elif ln == "make test":
                action = "skip: the whole test suite (CI runs it)"
            elif ln.startswith("teamsearch ros agent") and has_serve:
                action = "skip: the alternative to `ros serve` (`ros demo --agents` runs agents)"
            elif ln.endswith("&"):
                action = "background"
            elif ln in servers and has_sim:
                action = "server"
            else:
                action = "run"
            out.append(Command(ln, b, action))
    return out


FAST_SKIPPED = ("teamsearch ros demo", "teamsearch ros sim", "teamsearch ros serve", "dask ")
"""Left out by ``--fast``: ROS nodes and the Dask cluster (and the bench that needs it)."""


def fast(commands: list[Command]) -> list[Command]:
    """The ``--fast`` subset (module docstring): the same commands, some left out."""
    out = []
    for c in commands:
        if c.action.startswith("skip"):
            out.append(c)
        elif c.text.startswith(FAST_SKIPPED) or "--scheduler tcp://" in c.text:
            out.append(Command(c.text, c.block, "skip: --fast leaves out ROS nodes and Dask"))
        else:
            out.append(Command(c.text, c.block, "run"))
    return out


def shrink(text: str, episodes: str | None, max_time: str | None, *,
           quick: bool = False) -> str:
    """The command with the CI sizes of the environment applied (module docstring); with
    ``quick`` (``--fast``) a bench only prints its size and the demo makes no animation."""
    text = "teamsearch demo" if text == "make demo" else text
    if quick and text.startswith("teamsearch bench ") and "--dry-run" not in text.split():
        text += " --dry-run"
    if quick and text == "teamsearch demo":
        text += " --no-animation"
    if episodes and text.startswith("teamsearch bench "):
        text = re.sub(r"\s--episodes\s+\d+", "", text) + f" --episodes {episodes}"
    if max_time and text.startswith(TIMED):
        text = re.sub(r"\s--max-time\s+\S+", "", text) + f" --max-time {max_time}"
    return text


def _in_private_network() -> None:
    """Re-run this script under ``unshare -n`` with loopback up (root only), then exit."""
    if os.environ.get(NETNS_FLAG) == "1" or not hasattr(os, "geteuid") or os.geteuid() != 0:
        return
    env = {**os.environ, NETNS_FLAG: "1"}
    cmd = ["unshare", "-n", "sh", "-c", 'ip link set lo up && exec "$0" "$@"', sys.executable,
           *sys.argv]
    try:
        proc = subprocess.run(cmd, env=env, check=False)
    except OSError:
        return
    sys.exit(proc.returncode)


def _start(text: str, work: Path, env: dict[str, str]) -> subprocess.Popen[bytes]:
    """Start a command in the background (another terminal of the user's)."""
    print(f"$ {text} &", flush=True)
    proc = subprocess.Popen(["bash", "-c", f"exec {text}"], cwd=work, env=env)
    time.sleep(3.0)  # a user starts the next command once this one is up
    return proc


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--readme", type=Path, default=REPO / "README.md")
    parser.add_argument("--workdir", type=Path, default=REPO,
                        help="folder to run in, beside ../shared/data (default: this clone)")
    parser.add_argument("--list", action="store_true", help="print the plan, run nothing")
    parser.add_argument("--fast", action="store_true",
                        help="the CI subset: benches --dry-run, no ROS nodes, no animation")
    args = parser.parse_args()
    commands = fast(plan(args.readme)) if args.fast else plan(args.readme)
    episodes = os.environ.get(EPISODES_ENV) or None
    max_time = os.environ.get(MAX_TIME_ENV) or None
    if args.list:
        for c in commands:
            shown = c.text if c.action.startswith("skip") else shrink(
                c.text, episodes, max_time, quick=args.fast)
            print(f"[{c.block}] {c.action:10.10s}  {shown}")
        return 0
    _in_private_network()
    work = args.workdir
    work.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}"
           f"{os.environ.get('PATH', '')}", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    print(f"README commands in {work} (episodes {episodes or 'as written'}, max time "
          f"{max_time or 'as written'}{', --fast' if args.fast else ''})", flush=True)
    background: list[subprocess.Popen[bytes]] = []
    servers: list[subprocess.Popen[bytes]] = []
    rows: list[tuple[str, str, float]] = []
    failed = 0
    try:
        for c in commands:
            if c.action.startswith("skip"):
                rows.append((c.text, c.action, 0.0))
                continue
            text = shrink(c.text, episodes, max_time, quick=args.fast)
            if c.action == "server":
                continue  # started with its block's `ros sim`, below
            if c.action == "background":
                background.append(_start(text.rstrip("&").strip(), work, env))
                rows.append((text, "background", 0.0))
                continue
            if text.startswith("teamsearch ros sim"):  # the other terminals first
                for s in commands:
                    if s.block == c.block and s.action == "server":
                        servers.append(_start(s.text, work, env))
                        rows.append((s.text, "server", 0.0))
            print(f"$ {text}", flush=True)
            t0 = time.monotonic()
            status = subprocess.run(["bash", "-c", text], cwd=work, env=env,
                                    check=False).returncode
            wall = time.monotonic() - t0
            ok = status == 0 or (status == 1 and max_time is not None
                                 and text.startswith(("teamsearch ros sim", "teamsearch ros demo")))
            failed += not ok
            rows.append((text, f"exit {status}" + ("" if ok else "  FAILED"), wall))
            for proc in servers:  # the servers of a `ros sim` block end with it
                proc.terminate()
                proc.wait(timeout=30)
            servers.clear()
    finally:
        for proc in [*servers, *background]:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
    print("\n| command | result | wall s |\n|---|---|---|")
    for text, result, wall in rows:
        print(f"| `{text}` | {result} | {wall:.1f} |")
    print(f"\n{sum(r[1].startswith('exit') for r in rows)} commands run, {failed} failed",
          flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
