"""The ``teamsearch`` command's parser class (one-line usage errors) and its flag value
types and shared flags."""

from __future__ import annotations

import argparse
import math
from typing import Any, NoReturn

PROG = "teamsearch"
DEMO_SCENARIO = "demo-3r-v1"
"""The embedded scenario of ``teamsearch demo``."""


class _UsageError(Exception):
    """An argparse error, reported as one line (argparse would print the usage too)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        sub = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        hint = f" (see '{PROG} {sub} --help')" if sub else f" (see '{PROG} --help')"
        raise _UsageError(f"{message}{hint}")

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        ns, extras = super().parse_known_args(args, namespace)
        if not hasattr(ns, "_leaf_parser"):  # the innermost (sub)command parser: its help
            ns._leaf_parser = self
        return ns, extras

    def parse_args(self, args: Any = None, namespace: Any = None) -> Any:
        ns, extras = self.parse_known_args(args, namespace)
        if extras:  # argparse would blame the top-level parser and point to `teamsearch --help`
            ns._leaf_parser.error(f"unrecognized arguments: {' '.join(extras)}")
        return ns


# ------------------------------------------------------------------ flag value types
def _whole_number(text: str, minimum: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a whole number >= {minimum}, got {text!r}"
        ) from None
    if value < minimum:
        raise argparse.ArgumentTypeError(
            f"must be {'> 0' if minimum == 1 else f'>= {minimum}'}, got {value}"
        )
    return value


def _positive_int(text: str) -> int:
    return _whole_number(text, 1)


def _seed(text: str) -> int:
    return _whole_number(text, 0)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _int_list(text: str) -> tuple[int, ...]:
    parts = [p.strip() for p in text.split(",")]
    if not parts or any(p == "" for p in parts):
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated list like 1,2,3, got {text!r}"
        )
    values = tuple(_positive_int(p) for p in parts)
    if len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"repeated value in {text!r}")
    return values


def _scheduler(text: str) -> str:
    if text == "local":
        return text
    scheme, sep, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not (sep and scheme and host and colon and port.isdigit()):
        raise argparse.ArgumentTypeError(
            f"expected 'local' or a scheduler address like tcp://HOST:PORT, got {text!r}"
        )
    return text


def _name_list(text: str) -> tuple[str, ...]:
    parts = tuple(p.strip() for p in text.split(","))
    if any(p == "" for p in parts):
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of names, got {text!r}")
    if len(set(parts)) != len(parts):
        raise argparse.ArgumentTypeError(f"repeated name in {text!r}")
    return parts


# ------------------------------------------------------------------ the parser
def _add_video(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--video",
        choices=("gif", "mp4"),
        default="gif",
        help="animation format: gif (default, Pillow) or mp4 (needs ffmpeg on PATH)",
    )


def _add_max_time(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--max-time",
        type=_positive_float,
        metavar="SECONDS",
        help="episode limit in simulated seconds (default: the scenario's)",
    )


def _add_start_and_resolution(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--start",
        choices=("entry", "random"),
        help="how the team starts: entry (together at one seeded entry point, target >= 5 m "
        "away) or random (each robot on its own); default: the scenario's",
    )
    p.add_argument(
        "--mode",
        choices=("one-time", "continuous", "coverage"),
        help="search mode: one-time (until found), continuous (a moving target, decaying map) "
        "or coverage (no target: until 95 %% of the reachable free area was seen); default: "
        "the scenario's",
    )
    p.add_argument(
        "--resolution",
        type=_positive_float,
        metavar="METRES",
        help="cell side for a map file (needed for plain images; a whole multiple of a "
        "map's own cells downsamples it)",
    )
