"""``teamsearch run --record``: the bag read back with an independent reader (``mcap`` and its
ROS 2 decoder, not the ``rosbags`` code that wrote it), and ``evaluate`` reproducing the run."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytest.importorskip("rosbags", reason="needs the record extra")
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from teamsearch.cli import main
from teamsearch.sim.scenarios import get_scenario

REPO = Path(__file__).resolve().parents[2]
SCENARIO = "paper-13m-3r-v1"
ROBOTS = ("robot1", "robot2", "robot3")


def _read(bag: Path) -> dict[str, list[tuple[int, str, Any]]]:
    """Every message by topic: ``(log_time_ns, schema name, decoded message)``."""
    by_topic: dict[str, list[tuple[int, str, Any]]] = defaultdict(list)
    (mcap_file,) = bag.glob("*.mcap")
    with mcap_file.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            by_topic[channel.topic].append((message.log_time, schema.name, decoded))
    return by_topic


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    out = tmp_path_factory.mktemp("rec") / "run"
    # seed 35: the team covers 95 % (15.6 s) before it finds the target (26.8 s), so both
    # times are there to compare
    assert main(["run", SCENARIO, "--seed", "35", "--max-time", "40", "--no-animation",
                 "--record", "--out", str(out)]) == 0
    return out, json.loads((out / "summary.json").read_text())


def test_bag_topics_types_counts_and_stamps(recorded: tuple[Path, dict[str, Any]]) -> None:
    out, summary = recorded
    bag = out / "bag"
    msgs = _read(bag)
    per_robot = {"pose": "geometry_msgs/msg/PoseStamped", "plan": "nav_msgs/msg/Path",
                 "goal_pose": "geometry_msgs/msg/PoseStamped",
                 "fov": "geometry_msgs/msg/PolygonStamped"}
    expected = {
        "/clock": "rosgraph_msgs/msg/Clock", "/tf": "tf2_msgs/msg/TFMessage",
        "/map": "nav_msgs/msg/OccupancyGrid", "/searched": "nav_msgs/msg/OccupancyGrid",
        "/entropy_map": "nav_msgs/msg/OccupancyGrid",
        "/target_belief": "nav_msgs/msg/OccupancyGrid",
        "/target_estimate": "geometry_msgs/msg/PoseWithCovarianceStamped",
        "/candidates": "visualization_msgs/msg/MarkerArray",
        "/detections": "geometry_msgs/msg/PointStamped", "/events": "std_msgs/msg/String",
        "/truth/map": "nav_msgs/msg/OccupancyGrid",
        "/truth/target_pose": "geometry_msgs/msg/PoseStamped",
        "/teamsearch/params": "std_msgs/msg/String", "/teamsearch/run": "std_msgs/msg/String",
        **{f"/{r}/{leaf}": t for r in ROBOTS for leaf, t in per_robot.items()},
    }
    assert {t: msgs[t][0][1] for t in msgs} == expected
    steps = summary["steps"]
    for topic in ("/clock", "/tf", *(f"/{r}/pose" for r in ROBOTS)):
        assert len(msgs[topic]) == steps + 1, topic  # the start and every step
    for topic, rows in msgs.items():
        times = [t for t, _, _ in rows]
        assert times == sorted(times), topic
        for t_ns, _, m in rows:
            if hasattr(m, "header"):
                assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t_ns, topic
    clock = [m.clock.sec * 10**9 + m.clock.nanosec for _, _, m in msgs["/clock"]]
    assert np.all(np.diff(clock) > 0) and clock[0] == 0
    assert clock[-1] == round(summary["sim_time_s"] * 1e9)
    # the grids are rate-capped: at most one per simulated second (plus the last one)
    for topic in ("/map", "/searched", "/entropy_map", "/target_belief"):
        assert 1 <= len(msgs[topic]) <= math.floor(summary["sim_time_s"]) + 2, topic
    # the metadata rosbags wrote at the end counts what is in the file
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap"
    assert info["message_count"] == sum(len(v) for v in msgs.values())
    counts = {e["topic_metadata"]["name"]: e["message_count"]
              for e in info["topics_with_message_count"]}
    assert counts == {t: len(v) for t, v in msgs.items()} | {
        t: 0 for t in expected if t not in msgs}


def test_bag_contents_match_the_run(recorded: tuple[Path, dict[str, Any]]) -> None:
    out, summary = recorded
    msgs = _read(out / "bag")
    spec = get_scenario(SCENARIO)
    (_, _, truth), = msgs["/truth/map"]
    assert (truth.info.width, truth.info.height) == (spec.true_map.frame.cols,
                                                    spec.true_map.frame.rows)
    assert np.array_equal(np.asarray(truth.data, dtype=np.int8),
                          spec.true_map.occupancy.reshape(-1))
    for r in ROBOTS:  # the distance driven, summed from the recorded poses
        xy = np.array([(m.pose.position.x, m.pose.position.y) for _, _, m in msgs[f"/{r}/pose"]])
        driven = float(np.hypot(*np.diff(xy, axis=0).T).sum())
        assert driven == pytest.approx(summary["path_length_m"][r], rel=1e-9)
        tf = [m.transforms for _, _, m in msgs["/tf"]]
        assert all(t[ROBOTS.index(r)].child_frame_id == f"{r}/base_link" for t in tf)
        assert tf[-1][ROBOTS.index(r)].transform.translation.x == pytest.approx(xy[-1, 0])
    events = [json.loads(m.data) for _, _, m in msgs["/events"]]
    plans = [e for e in events if e["event"] == "plan"]
    assert len(plans) == summary["replans"] and plans[0]["reasons"] == ["start"]
    assert events[-1] == {"t_s": summary["sim_time_s"], "event": "end",
                          "reason": summary["end_reason"]}
    assert summary["found"]
    first_detection = msgs["/detections"][0]
    assert first_detection[0] == round(summary["time_to_find_s"] * 1e9)
    assert first_detection[2].header.frame_id.endswith("/base_link")
    (_, _, run), = msgs["/teamsearch/run"]
    assert json.loads(run.data)["scenario"] == SCENARIO
    (_, _, params), = msgs["/teamsearch/params"]
    robots = yaml.safe_load(params.data)["/**"]["ros__parameters"]["robots"]
    assert sorted(robots) == list(ROBOTS)
    assert [robots[a.name]["fov_half_width_m"] for a in spec.agents] == [
        a.fov_half_width_m for a in spec.agents]
    # the last belief grid peaks (100) where the last estimate's mean lies, roughly
    grid = msgs["/target_belief"][-1][2]
    assert int(np.max(grid.data)) == 100


def test_evaluate_reproduces_the_run(recorded: tuple[Path, dict[str, Any]],
                                     tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, run = recorded
    assert main(["evaluate", str(out / "bag"), "--out", str(tmp_path)]) == 0
    assert "wrote" in capsys.readouterr().out
    ev = json.loads((tmp_path / "summary.json").read_text())
    dt = get_scenario(SCENARIO).dt_s
    assert set(run) <= set(ev)
    assert ev["final_coverage"] == pytest.approx(run["final_coverage"], abs=0.01)
    for key in ("time_to_find_s", "time_to_95_coverage_s", "sim_time_s"):
        assert run[key] is not None and abs(ev[key] - run[key]) <= dt + 1e-9, key
    assert ev["coverage_efficiency"] == pytest.approx(run["coverage_efficiency"], rel=0.05)
    assert ev["t_lb_s"] == pytest.approx(run["t_lb_s"], rel=0.01)
    for key in ("speed_efficiency", "sweep_efficiency", "order_factor"):  # T / T_lb split
        assert ev[key] == pytest.approx(run[key], rel=0.02), key
    for r in ROBOTS:
        assert ev["path_length_m"][r] == pytest.approx(run["path_length_m"][r], rel=1e-6)
    run_cov, ev_cov = np.array(run["coverage_curve"]), np.array(ev["coverage_curve"])
    assert np.interp(run_cov[:, 0], ev_cov[:, 0], ev_cov[:, 1]) == pytest.approx(
        run_cov[:, 1], abs=0.01)
    run_h, ev_h = np.array(run["entropy_curve"]), np.array(ev["entropy_curve"])
    assert ev_h[-1, 1] == pytest.approx(run_h[-1, 1], rel=0.01)  # 0..100 cell quantisation
    assert 0.0 <= ev["evaluate"]["fov_overlap"] <= 1.0
    assert ev["replans"] == run["replans"] and ev["end_reason"] == run["end_reason"]
    assert (tmp_path / "trajectories.png").stat().st_size > 0
    assert (tmp_path / "curves.png").stat().st_size > 0


def test_record_refuses_an_existing_bag(recorded: tuple[Path, dict[str, Any]],
                                        capsys: pytest.CaptureFixture[str]) -> None:
    out, _ = recorded
    assert main(["run", SCENARIO, "--max-time", "1", "--no-animation", "--record",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bag folder exists already" in err[0]


def test_a_bag_cut_off_mid_write_is_read_up_to_the_cut(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    # its own short run, with a chunk flushed after every message (the default flushes every
    # wall second, and a fast machine records a short run in one chunk)
    import functools

    from teamsearch.record import recorder

    monkeypatch.setattr(recorder.Outputs, "__init__",
                        functools.partialmethod(recorder.Outputs.__init__, flush_period_s=0.0))
    out = tmp_path / "run"
    assert main(["run", SCENARIO, "--seed", "35", "--max-time", "8", "--no-animation",
                 "--record", "--out", str(out)]) == 0
    run = json.loads((out / "summary.json").read_text())
    capsys.readouterr()
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_bytes((out / "bag" / "metadata.yaml").read_bytes())
    data = (out / "bag" / "bag.mcap").read_bytes()
    with (out / "bag" / "bag.mcap").open("rb") as f:  # where the chunks lie
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,  # type: ignore[union-attr]
                        key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 2, "the run flushed too few chunks to cut one off"
    mid = chunks[len(chunks) // 2]  # cut inside a chunk half-way: no index, no footer
    (bag / "bag.mcap").write_bytes(data[: mid.chunk_start_offset + mid.chunk_length // 2])
    assert main(["evaluate", str(bag), "--out", str(tmp_path / "ev")]) == 0
    warning = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warning) == 1 and "read up to the cut" in warning[0]
    ev = json.loads((tmp_path / "ev" / "summary.json").read_text())
    assert ev["end_reason"] == "cut" and 0 < ev["sim_time_s"] < run["sim_time_s"]
    assert ev["evaluate"]["cut"] is not None


@pytest.mark.slow
def test_kill_9_during_record_leaves_a_readable_bag(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """The run and its bag-writer child killed at once (SIGKILL to the process group)."""
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "teamsearch", "run", SCENARIO, "--mode", "continuous",
         "--max-time", "600", "--no-animation", "--record", "--out", str(out)],
        cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)
    mcap_file = out / "bag" / "bag.mcap"
    try:
        deadline = time.monotonic() + 120
        # wait for a few flushed chunks (one per wall second)
        while not (mcap_file.exists() and mcap_file.stat().st_size > 30_000):
            assert proc.poll() is None, "the run ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (out / "summary.json").exists()
    assert main(["evaluate", str(out / "bag"), "--out", str(tmp_path / "ev")]) == 0
    warning = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warning) == 1 and "read up to the cut" in warning[0]
    ev = json.loads((tmp_path / "ev" / "summary.json").read_text())
    assert ev["end_reason"] == "cut" and ev["sim_time_s"] > 0
    assert all(n > 1 for n in ev["evaluate"]["poses"].values())
    assert 0 < ev["final_coverage"] <= 1


@pytest.mark.timeout(300)  # the hang guard (scaled by the load): the waits below are on events
def test_the_bag_writer_finishes_the_bag_when_the_run_is_killed(tmp_path: Path) -> None:
    """Only the run is killed: its bag-writer child reads the end of the pipe and closes the
    bag complete (index, footer, final metadata.yaml). The test waits on what the processes
    write, not on a wall-clock margin: a loaded machine only makes it slower."""
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "teamsearch", "run", SCENARIO, "--mode", "continuous",
         "--max-time", "600", "--no-animation", "--record", "--out", str(out)],
        cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    mcap_file = out / "bag" / "bag.mcap"
    while not (mcap_file.exists() and mcap_file.stat().st_size > 10_000):
        assert proc.poll() is None, "the run ended before its bag held any messages"
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    meta = out / "bag" / "metadata.yaml"
    while yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]["message_count"] == 0:
        time.sleep(0.2)  # the writer closes the bag on its own (or the test's time limit ends)
    msgs = _read(out / "bag")  # the mcap reader needs the index and footer
    assert len(msgs["/clock"]) > 1 and len(msgs["/robot1/pose"]) == len(msgs["/clock"])


def test_bench_records_its_first_episodes(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    import csv

    out = tmp_path / "bench"
    assert main(["bench", SCENARIO, "--episodes", "1", "--max-time", "6", "--no-plots",
                 "--record-episodes", "1", "--out", str(out)]) == 0
    (bag,) = (out / "bags").iterdir()
    rows = list(csv.DictReader((out / "results.csv").open()))
    first = next(r for r in rows if r["episode"] == "0")
    (_, _, run_msg), = _read(bag)["/teamsearch/run"]
    assert json.loads(run_msg.data)["seed"] == int(first["seed"])
    assert main(["evaluate", str(bag), "--out", str(tmp_path / "ev")]) == 0
    ev = json.loads((tmp_path / "ev" / "summary.json").read_text())
    assert ev["final_coverage"] == pytest.approx(float(first["final_coverage"]), abs=0.01)
    assert ev["sim_time_s"] == pytest.approx(float(first["sim_time_s"]))
    capsys.readouterr()
