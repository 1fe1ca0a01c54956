"""``--start`` and ``--resolution`` of ``teamsearch run`` / ``bench``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from teamsearch.cli import main

REPO = Path(__file__).resolve().parents[2]
PLAN = REPO.parent / "shared" / "data" / "floorplans" / "houseexpo_png" / (
    "4244ce9026a4eb5e1dff61d805612849.png")


def test_run_on_a_plain_image_with_resolution_and_entry_start(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    argv = ["run", str(PLAN), "--resolution", "0.1", "--start", "entry", "--agents", "3",
            "--max-time", "4", "--no-animation", "--out", str(out)]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["config"]["start"]["mode"] == "entry"
    assert summary["config"]["map"]["resolution_m"] == pytest.approx(0.1)
    assert summary["config"]["resolution_m"] == pytest.approx(0.1)


def test_a_plain_image_without_resolution_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    img = np.full((40, 60), 255, dtype=np.uint8)
    img[[0, -1], :] = 0
    img[:, [0, -1]] = 0
    png = tmp_path / "hall.png"
    Image.fromarray(img).save(png)
    assert main(["run", str(png), "--out", str(tmp_path / "x"), "--no-animation"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "resolution" in err[0]


@pytest.mark.parametrize(
    ("argv", "word"),
    [
        (["run", "paper-13m-3r-v1", "--resolution", "0.5"], "--resolution"),
        (["run", "paper-13m-3r-v1", "--start", "sideways"], "--start"),
        (["bench", "paper-13m-3r-v1", "--resolution", "-1"], "--resolution"),
    ],
)
def test_bad_start_or_resolution_flags(
    argv: list[str], word: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0]
    assert not (tmp_path / "o").exists()


def test_bench_start_override_is_recorded_and_changes_the_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = {}
    for mode in ("entry", "random"):
        out = tmp_path / mode
        assert main(["bench", "paper-13m-3r-v1", "--start", mode, "--episodes", "2",
                     "--max-time", "3", "--no-plots", "--out", str(out)]) == 0
        settings = json.loads((out / "bench.json").read_text())["settings"]
        assert settings["start"] == mode
        with open(out / "results.csv", newline="") as f:
            rows[mode] = list(csv.DictReader(f))
    assert [r["seed"] for r in rows["entry"]] == [r["seed"] for r in rows["random"]]
    assert [r["final_coverage"] for r in rows["entry"]] != [
        r["final_coverage"] for r in rows["random"]]
