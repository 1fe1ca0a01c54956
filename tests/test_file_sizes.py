"""No file in ``src/`` over 700 lines (CONVENTIONS, issue 15 item 4): a file that grows past it
holds more than one job and is split along its seams."""

from __future__ import annotations

from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "teamsearch"
MAX_LINES = 700


def test_no_source_file_is_over_700_lines() -> None:
    sizes = {p.relative_to(SRC).as_posix(): len(p.read_text(encoding="utf-8").splitlines())
             for p in SRC.rglob("*.py")}
    assert len(sizes) > 50  # the package was found
    over = {name: n for name, n in sizes.items() if n > MAX_LINES}
    assert not over, f"split these files along their seams: {over}"
