"""``teamsearch ros record``: a live search (``ros sim`` + ``ros serve``) recorded over real DDS
in a private network namespace, read back with the ``mcap`` reader and evaluated."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ros_support import require_netns

pytestmark = [pytest.mark.ros, pytest.mark.slow]

pytest.importorskip("rosbags", reason="needs the record extra")

REPO = Path(__file__).resolve().parents[2]
HARNESS = REPO / "tests" / "ros" / "ros_harness.py"
TS = [sys.executable, "-m", "teamsearch.ros"]
SCENARIO = "paper-13m-3r-v1"


@pytest.fixture(scope="module", autouse=True)
def _netns() -> None:
    require_netns()


def test_ros_record_then_evaluate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mcap.reader import make_reader

    from teamsearch.cli import main
    from teamsearch.ros.cli import load_scenario_ref
    from teamsearch.ros.params import params_from_scenario, write_params

    params = tmp_path / "team.yaml"
    write_params(params_from_scenario(load_scenario_ref(SCENARIO)), params)
    bag = tmp_path / "bag"
    procs: list[dict[str, Any]] = [
        {"name": "record", "argv": [*TS, "record", "--params", str(params), "--out", str(bag)]},
        {"name": "sim", "wait": True,
         "argv": [*TS, "sim", SCENARIO, "--seed", "0", "--params", str(params),
                  "--time-scale", "3", "--max-time", "25", "--lockstep", "2.5"],
         "start": {"when": {"proc": "record", "regex": "recording"}}},
        {"name": "serve", "argv": [*TS, "serve", "--params", str(params)],
         "start": {"when": {"proc": "record", "regex": "recording"}}},
    ]
    domain = int(np.random.default_rng().integers(1, 200))
    spec_path = tmp_path / "spec.json"
    spec_path.write_text(json.dumps({"domain_id": domain, "timeout_s": 150, "procs": procs}))
    out = subprocess.run(["unshare", "-n", sys.executable, str(HARNESS), str(spec_path)],
                         capture_output=True, text=True, timeout=240, cwd=REPO)
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    tails = {n: p["stderr"][-1500:] for n, p in result["procs"].items()}
    assert result["ok"], tails
    sim = [json.loads(line) for line in result["procs"]["sim"]["stdout"]
           if line.startswith("{") and '"summary"' in line][-1]
    # the recorder was stopped with SIGINT: a complete bag (the mcap reader needs the index)
    counts: Counter[str] = Counter()
    with next(bag.glob("*.mcap")).open("rb") as f:
        reader = make_reader(f)
        for _, channel, _ in reader.iter_messages():
            counts[channel.topic] += 1
        types = {c.topic: reader.get_summary().schemas[c.schema_id].name  # type: ignore[union-attr]
                 for c in reader.get_summary().channels.values()}  # type: ignore[union-attr]
    assert types["/map"] == "nav_msgs/msg/OccupancyGrid"
    assert types["/robot1/plan"] == "nav_msgs/msg/Path"
    assert types["/entropy_map"] == "nav_msgs/msg/OccupancyGrid"
    for topic in ("/map", "/clock", "/entropy_map", "/target_belief", "/teamsearch/params",
                  *(f"/robot{k}/{leaf}" for k in (1, 2, 3) for leaf in ("pose", "plan"))):
        assert counts[topic] >= 1, (topic, counts)
    assert counts["/robot1/pose"] > 50
    assert main(["evaluate", str(bag), "--out", str(tmp_path / "ev")]) == 0
    assert "wrote" in capsys.readouterr().out
    ev = json.loads((tmp_path / "ev" / "summary.json").read_text())
    assert ev["evaluate"]["pose_sources"] == {f"robot{k}": f"/robot{k}/pose" for k in (1, 2, 3)}
    assert ev["evaluate"]["reference_map"] == "map"  # a live search has no ground truth
    for name, length in sim["path_length_m"].items():  # poses dropped by best effort: shorter
        assert 0.9 * length - 0.5 <= ev["path_length_m"][name] <= length + 1e-6, name
    assert ev["found"] == sim["found"]
    if sim["found"]:
        assert abs(ev["time_to_find_s"] - sim["time_to_find_s"]) <= 1.0
    assert 0 < ev["final_coverage"] <= 1
