"""The ROS nodes as real processes, in a private network namespace, on the PyPI rclpy wheels.

Each test runs ``tests/ros/ros_harness.py`` under ``unshare -n``: the harness brings loopback
up, confines DDS to localhost on a random domain id and starts every node as its own process
(``python -m teamsearch.ros ...``, the same code path as ``teamsearch ros ...``). With
``CI=true`` a missing namespace or wheel FAILS these tests; elsewhere they are skipped.

No check rests on a wall-clock margin: the sim runs with ``--lockstep`` (its clock never runs
more than a set time ahead of the newest stamp heard from each planner, so a process starved of
CPU holds the simulated clock instead of falling behind it), timings are asserted in simulated
time, and the harness's kills and starts fire on events (a sim progress line), with generous
wall deadlines only for giving up.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from ros_support import require_netns

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
HARNESS = REPO / "tests" / "ros" / "ros_harness.py"
CLIENT = REPO / "tests" / "ros" / "plain_client.py"
TS = [sys.executable, "-m", "teamsearch.ros"]
SCENARIO = "paper-13m-3r-v1"
TIME_SCALE = 4.0
HEARTBEAT_TIMEOUT_S = 3.0  # sim s
# --lockstep for the agents: they heartbeat every 0.5 sim s, so no live agent lags more than
# AGENT_LOCKSTEP_S behind the clock, well inside HEARTBEAT_TIMEOUT_S, however loaded the machine
AGENT_LOCKSTEP_S = 0.5
# --lockstep for the server: it plans every replan period (2 s), so it must exceed that
SERVER_LOCKSTEP_S = 2.5
PLAN_WAIT_TIMEOUT_S = 5.0  # a follower waits for its leaders' plans (sim AND wall s)
STUCK = REPO / "tests" / "ros" / "stuck_heartbeats.py"
# The decentralised tests need a search long enough to kill an agent in the middle of it: the
# paper's area with the team in one corner and the target in the opposite one (30 s in-process).
CORNER_SCENARIO = """\
id: ros-corner-13m-3r
description: "paper 13 m area; the team starts in one corner, the target is in the opposite one"
world: {builtin: paper-13m}
agents:
  - {name: robot1, rank: 1, start_xy_m: [0.6, 0.6], start_theta_rad: 0.0}
  - {name: robot2, rank: 2, start_xy_m: [1.4, 0.6], start_theta_rad: 0.0}
  - {name: robot3, rank: 3, start_xy_m: [0.6, 1.4], start_theta_rad: 0.0}
agent_defaults: {max_speed_mps: 1.0, fov_half_width_m: 2.0, range_m: 3.0}
target: {motion: static, start_xy_m: [12.3, 12.3]}
mode: one-time
max_time_s: 300
dt_s: 0.2
replan_period_s: 2.0
planner: {}
"""


@pytest.fixture(scope="module", autouse=True)
def _netns() -> None:
    require_netns()


def _run(
    procs: list[dict[str, Any]], tmp_path: Path, *, timeout_s: float, expect_timeout: bool = False,
) -> dict[str, Any]:
    """Run ``procs`` in the harness; a harness timeout fails the test unless expected."""
    domain = int(np.random.default_rng().integers(1, 200))
    spec = {"domain_id": domain, "timeout_s": timeout_s, "procs": procs}
    spec_path = tmp_path / "spec.json"
    spec_path.write_text(json.dumps(spec))
    out = subprocess.run(
        ["unshare", "-n", sys.executable, str(HARNESS), str(spec_path)],
        capture_output=True, text=True, timeout=timeout_s + 60, cwd=REPO,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    if expect_timeout:
        return result
    tails = {n: p["stderr"][-1500:] for n, p in result["procs"].items()}
    assert result["ok"], f"the harness timed out after {timeout_s} s: {tails}"
    return result


def _json_lines(lines: list[str]) -> list[dict[str, Any]]:
    docs = []
    for line in lines:
        if line.startswith("{"):
            docs.append(json.loads(line))
    return docs


def _summary(proc: dict[str, Any]) -> dict[str, Any]:
    found = [d for d in _json_lines(proc["stdout"]) if d.get("event") == "summary"]
    assert found, f"no summary; stderr:\n{proc['stderr'][-3000:]}"
    return found[-1]


def _corner_scenario(tmp_path: Path) -> str:
    path = tmp_path / "corner.yaml"
    path.write_text(CORNER_SCENARIO)
    return str(path)


def _params_file(
    tmp_path: Path, pose_types: dict[str, str] | None = None, scenario: str = SCENARIO,
    **overrides: Any,
) -> Path:
    from teamsearch.ros.cli import load_scenario_ref
    from teamsearch.ros.params import write_params
    from teamsearch.ros.simnode import params_from_scenario

    params = params_from_scenario(
        load_scenario_ref(scenario), heartbeat_timeout_s=HEARTBEAT_TIMEOUT_S,
        plan_wait_timeout_s=PLAN_WAIT_TIMEOUT_S, **overrides
    )
    robots = {
        name: r.model_copy(update={"pose_type": (pose_types or {}).get(name, r.pose_type)})
        for name, r in params.robots.items()
    }
    path = tmp_path / "params.yaml"
    write_params(params.model_copy(update={"robots": robots}), path)
    return path


def _sim(
    seed: int, params: Path, max_time_s: float, scenario: str = SCENARIO, *,
    lockstep_s: float = AGENT_LOCKSTEP_S, progress_every_s: float = 2.0,
) -> dict[str, Any]:
    return {
        "name": "sim", "wait": True,
        "argv": [*TS, "sim", scenario, "--seed", str(seed), "--params", str(params),
                 "--time-scale", str(TIME_SCALE), "--max-time", str(max_time_s),
                 "--progress-every", str(progress_every_s), "--lockstep", str(lockstep_s)],
    }


def _agent(name: str, rank: int, params: Path, kill: Any = None) -> dict[str, Any]:
    proc: dict[str, Any] = {
        "name": name,
        "argv": [*TS, "agent", "--name", name, "--rank", str(rank), "--params", str(params)],
    }
    if kill:
        proc["kill"] = kill
    return proc


# The team in one corner, the target anywhere: seeds whose in-process search takes 21-26 s.
FAR_SCENARIO = CORNER_SCENARIO.replace("target: {motion: static, start_xy_m: [12.3, 12.3]}",
                                       "target: {motion: static}")
FAR_SEEDS = (6, 7, 11, 14)


def test_sim_and_server_find_the_target_like_the_in_process_simulator(tmp_path: Path) -> None:
    """End to end, with every pose type and the sim publishing poses at 2.5 Hz (sim time), on
    searches of 15 s and more: the ROS times to find, seed by seed, against the in-process
    simulator's. A search is chaotic (a 0.2 s delay can send a robot round another obstacle),
    so the check is on the distribution over four seeds, not on each time."""
    from teamsearch.sim.loading import load_scenario
    from teamsearch.sim.simulator import Simulator

    scenario = tmp_path / "far.yaml"
    scenario.write_text(FAR_SCENARIO.replace("ros-corner-13m-3r", "ros-far-13m-3r"))
    spec = load_scenario(scenario)
    in_process = []
    for seed in FAR_SEEDS:
        r = Simulator(spec, "hierarchical", seed).run()
        assert r.found and r.time_to_find_s is not None
        in_process.append(r.time_to_find_s)
    assert min(in_process) >= 15.0  # long searches: many replans over ROS each
    # every pose message type the server takes, over real DDS
    params = _params_file(
        tmp_path, {"robot2": "Odometry", "robot3": "PoseWithCovarianceStamped"},
        scenario=str(scenario),
    )
    ros = []
    for seed, t_in in zip(FAR_SEEDS, in_process):
        sim = _sim(seed, params, 3.0 * max(in_process), str(scenario),
                   lockstep_s=SERVER_LOCKSTEP_S)
        sim["argv"] += ["--rate", "2.5"]
        res = _run([sim, {"name": "serve", "argv": [*TS, "serve", "--params", str(params)]}],
                   tmp_path, timeout_s=150)
        summary = _summary(res["procs"]["sim"])
        plans = [d for d in _json_lines(res["procs"]["serve"]["stdout"])
                 if d.get("event") == "plan"]
        print(f"seed {seed}: time to find, ROS {summary['time_to_find_s']} s, in-process {t_in} s")
        assert res["procs"]["sim"]["rc"] == 0
        assert summary["found"] and summary["end_reason"] == "found", summary
        assert all(n > 0 for n in summary["paths_received"].values())
        assert plans and plans[0]["reasons"] == ["start"]
        # the sim's clock starts once every robot has a path (--wait-for-plans): the plans
        # made at 0 s cover the team (one robot's pose may be discovered after the others')
        at_zero = [set(p["plans"]) for p in plans if p["t_s"] == 0.0]
        assert set().union(*at_zero) == {"robot1", "robot2", "robot3"}, plans[:3]
        assert len(plans) >= summary["time_to_find_s"] / 2.0 - 1  # replanned every period
        assert res["procs"]["serve"]["rc"] == 0  # still alive until the harness stopped it
        ros.append(summary["time_to_find_s"])
    # The same searches: the mean time over the seeds within a factor 2 either way. Over ROS
    # the server's plans arrive late (up to SERVER_LOCKSTEP_S on a loaded machine: measured
    # ratios 1.06 idle, 1.32 at load average 10); robots that stopped following new plans
    # would not find the target at all within 3x the in-process time.
    ratio = float(np.mean(ros)) / float(np.mean(in_process))
    print(f"mean time to find: ROS {np.mean(ros):.1f} s, in-process {np.mean(in_process):.1f} s")
    assert 0.5 <= ratio <= 2.0, (ros, in_process)


def test_lockstep_holds_the_clock_while_a_planner_lags_and_lets_go_when_it_dies(
    tmp_path: Path,
) -> None:
    """Planners that are alive but whose clock is stuck at 2 s (starved of CPU) hold the sim at
    2 s + --lockstep for as long as they keep talking, however fast the wall clock runs; when
    they die the sim waits out the grace period and goes on without them."""
    params = _params_file(tmp_path)
    sim = _sim(0, params, 12.0, lockstep_s=AGENT_LOCKSTEP_S, progress_every_s=0.5)
    sim["argv"] += ["--wait-for-plans", "0"]
    held = {"proc": "sim", "regex": r'"t_s": 2\.0,'}
    # 8 wall s at TIME_SCALE 4 would be 32 s of simulated time without the lockstep
    hold = {"name": "hold", "argv": ["sh", "-c", "sleep 8; echo released"],
            "start": {"when": held}}
    stuck = {"name": "stuck", "argv": [sys.executable, str(STUCK), "2.0", "robot1", "robot2",
                                       "robot3"],
             "kill": {"signal": 9, "when": {"proc": "hold", "regex": "released"}}}
    res = _run([sim, stuck, hold], tmp_path, timeout_s=120)
    assert res["procs"]["stuck"]["rc"] == -9
    killed_s = res["procs"]["stuck"]["signals"][0][1]
    lines = res["procs"]["sim"]["stdout"]
    times = res["procs"]["sim"]["stdout_wall_s"]
    before = [json.loads(line)["t_s"] for line, w in zip(lines, times)
              if w < killed_s and line.startswith('{"event": "progress"')]
    assert before and max(before) <= 2.0 + AGENT_LOCKSTEP_S + 1e-9, before
    summary = _summary(res["procs"]["sim"])
    assert summary["end_reason"] in ("max-time", "found") and summary["sim_time_s"] > 2.5


def test_killing_the_server_does_not_stop_the_sim_and_a_new_server_takes_over(
    tmp_path: Path,
) -> None:
    scenario = _corner_scenario(tmp_path)
    params = _params_file(tmp_path, scenario=scenario)
    serve = [*TS, "serve", "--params", str(params)]
    at = {"proc": "sim", "regex": r'"t_s": 6\.0,'}
    res = _run([_sim(0, params, 200.0, scenario, lockstep_s=SERVER_LOCKSTEP_S),
                {"name": "serve1", "argv": serve, "kill": {"signal": 9, "when": at}},
                {"name": "serve2", "argv": serve, "start": {"when": at}}],
               tmp_path, timeout_s=120)
    assert res["procs"]["serve1"]["rc"] == -9
    summary = _summary(res["procs"]["sim"])
    assert summary["found"], summary  # the sim kept going, the new server finished the job
    plans2 = [e for e in _json_lines(res["procs"]["serve2"]["stdout"]) if e.get("event") == "plan"]
    # the newcomer gets the latched map and the live poses, and plans the whole team
    assert plans2 and plans2[0]["reasons"] == ["start"] and plans2[0]["t_s"] > 6.0
    assert set(plans2[0]["plans"]) == {"robot1", "robot2", "robot3"}
    assert res["procs"]["serve2"]["rc"] == 0


def _agent_events(res: dict[str, Any], name: str) -> list[dict[str, Any]]:
    return _json_lines(res["procs"][name]["stdout"])


def test_three_agents_find_the_target_and_a_returning_leader_rejoins(tmp_path: Path) -> None:
    scenario = _corner_scenario(tmp_path)
    params = _params_file(tmp_path, scenario=scenario, agent_goal_pose=True)
    # robot1's agent freezes (SIGSTOP) at 6 s and comes back (SIGCONT) at 14 s of sim time
    pause = [{"signal": 19, "when": {"proc": "sim", "regex": r'"t_s": 6\.0,'}},
             {"signal": 18, "when": {"proc": "sim", "regex": r'"t_s": 14\.0,'}}]
    res = _run([_sim(0, params, 200.0, scenario), _agent("robot1", 1, params, kill=pause),
                _agent("robot2", 2, params), _agent("robot3", 3, params)],
               tmp_path, timeout_s=120)
    summary = _summary(res["procs"]["sim"])
    assert summary["found"], summary
    assert [sig for sig, _ in res["procs"]["robot1"]["signals"]] == [19, 18]
    positions2 = [(e["t_s"], e["position"]) for e in _agent_events(res, "robot2")
                  if e.get("event") == "position"]
    # robot2: 1 alone at start (maybe), 2 under robot1, 1 while robot1 is frozen, 2 again
    assert [p for _, p in positions2][-2:] == [1, 2], positions2
    back_s = positions2[-1][0]
    for k in (1, 2, 3):
        events = _agent_events(res, f"robot{k}")
        plans = [e for e in events if e.get("event") == "plan"]
        assert plans, res["procs"][f"robot{k}"]["stderr"][-2000:]
        late = [e for e in plans if e["t_s"] > back_s + 2.0]
        assert len(late) >= 2, f"robot{k} made no plans after robot1 returned"
        # once settled, each follower claims exactly its live higher ranks, as the in-process
        # hierarchy does (just after the return a follower may plan without robot1's path:
        # it waits plan_wait_timeout_s for it, then goes on without)
        assert all(e["claimed"] == [f"robot{j}" for j in range(1, k)] for e in late[-2:])
        assert all(e["position"] == k for e in late[-2:])
        sent = next(e for e in events if e.get("event") == "summary")
        assert sent["bytes_sent"] == sent["bytes_plans"] + sent["bytes_heartbeats"] > 0


def _progress(res: dict[str, Any]) -> list[dict[str, Any]]:
    return [d for d in _json_lines(res["procs"]["sim"]["stdout"]) if d.get("event") == "progress"]


def test_killing_the_leader_the_sub_leader_takes_over(tmp_path: Path) -> None:
    scenario = _corner_scenario(tmp_path)
    params = _params_file(tmp_path, scenario=scenario)
    period = 2.0  # replan_period_s of the scenario
    kill = {"signal": 9, "when": {"proc": "sim", "regex": r'"t_s": 10\.0,'}}
    res = _run([_sim(0, params, 240.0, scenario), _agent("robot1", 1, params, kill=kill),
                _agent("robot2", 2, params), _agent("robot3", 3, params)],
               tmp_path, timeout_s=150)
    assert res["procs"]["robot1"]["killed_at_wall_s"] is not None
    assert res["procs"]["robot1"]["rc"] == -9
    summary = _summary(res["procs"]["sim"])
    assert summary["found"], summary
    e2 = _agent_events(res, "robot2")
    plans1 = [e for e in _agent_events(res, "robot1") if e.get("event") == "plan"]
    last_leader_plan_s = max(e["t_s"] for e in plans1)
    took_over = [e for e in e2 if e.get("event") == "position" and e["position"] == 1
                 and e["t_s"] > last_leader_plan_s]
    assert took_over, e2[-5:]
    t_take = took_over[0]["t_s"]
    # the leader's last heartbeat robot2 heard: when it died, to a heartbeat period
    t_dead = took_over[0]["last_heard_s"]["robot1"]
    print(f"leader's last plan at {last_leader_plan_s} s, last heartbeat {t_dead} s, robot2 "
          f"leader at {t_take} s, target found at {summary['time_to_find_s']} s")
    # its last plan may follow its last heartbeat robot2 heard by up to one heartbeat period
    # (separate messages: on a loaded machine the 10.0 s plan can go out, the heartbeat not)
    from teamsearch.ros.params import RosParams

    heartbeat_period_s = RosParams.model_fields["heartbeat_period_s"].default
    assert last_leader_plan_s <= t_dead + heartbeat_period_s + 1e-6 and t_dead < t_take
    # declared dead once silent for HEARTBEAT_TIMEOUT_S of sim time; the lockstep keeps
    # robot2's clock from jumping more than AGENT_LOCKSTEP_S between two of its looks
    gap = t_take - t_dead
    assert HEARTBEAT_TIMEOUT_S - 1e-6 <= gap <= HEARTBEAT_TIMEOUT_S + AGENT_LOCKSTEP_S + 0.01
    assert gap <= 2 * period  # the requirement: within two replan periods
    leader_plans = [e for e in e2 if e.get("event") == "plan" and e["t_s"] >= t_take]
    assert leader_plans and leader_plans[0]["position"] == 1
    assert leader_plans[0]["t_s"] == pytest.approx(t_take, abs=0.01)  # it plans at once
    assert leader_plans[0]["claimed"] == []
    e3 = [e for e in _agent_events(res, "robot3") if e.get("event") == "plan"]
    assert e3[-1]["position"] == 2 and e3[-1]["claimed"] == ["robot2"]


def test_killing_a_follower_the_others_absorb_its_area(tmp_path: Path) -> None:
    scenario = _corner_scenario(tmp_path)
    params = _params_file(tmp_path, scenario=scenario)
    kill = {"signal": 9, "when": {"proc": "sim", "regex": r'"t_s": 8\.0,'}}
    res = _run([_sim(0, params, 240.0, scenario), _agent("robot1", 1, params),
                _agent("robot2", 2, params, kill=kill), _agent("robot3", 3, params)],
               tmp_path, timeout_s=150)
    assert res["procs"]["robot2"]["rc"] == -9
    summary = _summary(res["procs"]["sim"])
    assert summary["found"], summary
    plans2 = [e for e in _agent_events(res, "robot2") if e.get("event") == "plan"]
    t_kill = max(e["t_s"] for e in plans2)
    events3 = _agent_events(res, "robot3")
    moved_up = [e for e in events3 if e.get("event") == "position" and e["position"] == 2
                and e["t_s"] > t_kill]
    assert moved_up, events3[-5:]
    t_dead = moved_up[0]["last_heard_s"]["robot2"]
    gap = moved_up[0]["t_s"] - t_dead
    assert HEARTBEAT_TIMEOUT_S - 1e-6 <= gap <= HEARTBEAT_TIMEOUT_S + AGENT_LOCKSTEP_S + 0.01
    assert gap <= 2 * 2.0  # two replan periods
    after = [e for e in events3 if e.get("event") == "plan" and e["t_s"] >= moved_up[0]["t_s"]]
    assert after, "robot3 stopped planning"
    # robot3 now plans right below the leader, claiming only its path
    assert all(e["position"] == 2 and e["claimed"] == ["robot1"] for e in after)
    progress = _progress(res)
    print(f"robot2's last plan at {t_kill} s, last heartbeat {t_dead} s, robot3 moved up at "
          f"{moved_up[0]['t_s']} s, target found at {summary['time_to_find_s']} s")
    at_kill = max(p["coverage"] for p in progress if p["t_s"] <= t_kill + 0.5)
    assert summary["final_coverage"] > at_kill  # the search goes on without robot2
    # robot2's robot is no longer given plans: the simulator received at most the paths
    # robot2 logged, plus one it may have published in the instant SIGKILL cut its log line
    # (paths in flight arrive late on a loaded machine, so no sim-time cut is used here)
    last = progress[-1]["paths_received"]
    assert 0 < last["robot2"] <= len(plans2) + 1, (last, len(plans2))
    # the others keep receiving theirs after robot3 moved up
    before = [p for p in progress if p["t_s"] <= moved_up[0]["t_s"]][-1]["paths_received"]
    assert last["robot1"] > before["robot1"] and last["robot3"] > before["robot3"]


def _client_params(tmp_path: Path) -> Path:
    doc = {"/**": {"ros__parameters": {
        "robots": {
            "alpha": {"rank": 1, "max_speed_mps": 0.5, "fov_half_width_m": 1.0},
            "beta": {"rank": 2, "max_speed_mps": 0.5, "fov_half_width_m": 1.0},
        },
        "replan_period_s": 1.0, "pose_timeout_s": 1.5, "warn_period_s": 60.0,
    }}}
    path = tmp_path / "client.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_plain_rclpy_client_gets_paths_and_goals_and_bad_messages_are_dropped(
    tmp_path: Path,
) -> None:
    params = _client_params(tmp_path)
    res = _run([{"name": "client", "argv": [sys.executable, str(CLIENT)], "wait": True},
                {"name": "serve", "argv": [*TS, "serve", "--params", str(params)]}],
               tmp_path, timeout_s=420)  # 60 s per phase at worst (plain_client.DEADLINE_S)
    client = json.loads(res["procs"]["client"]["stdout"][-1])
    assert client["timed_out"] == [], res["procs"]["serve"]["stderr"][-3000:]
    got = client["received"]
    for robot, start in (("alpha", (1.0, 1.0)), ("beta", (1.0, 8.0))):
        plans = got[f"/{robot}/plan"]
        first = plans[0]
        assert first["frame_id"] == "map" and first["pose_frames"] == ["map"]
        xy = np.array(first["poses"])
        assert len(xy) >= 2 and np.all(np.isfinite(xy))
        assert np.all((xy >= 0.0) & (xy <= 10.0))  # inside the 10 m map
        assert np.hypot(*(xy[0] - start)) < 0.2  # starts at the robot
        goal = got[f"/{robot}/goal_pose"][0]
        assert goal["frame_id"] == "map" and abs(goal["q_norm"] - 1.0) < 1e-9
        assert np.allclose(goal["xy"], xy[-1])  # the goal is the path's end
    phases = {d["phase"] for d in got["/alpha/plan"]}
    assert {"after", "beta-silent", "rejoin"} <= phases  # kept planning after the bad input
    entropy = got["entropy_map"][-1]
    assert (entropy["width"], entropy["height"], entropy["n"]) == (40, 40, 1600)
    assert entropy["min"] >= 0 and entropy["max"] == 100  # unknown half: 1 bit = 100
    belief = got["target_belief"][-1]
    assert belief["n"] == 1600 and belief["max"] == 100  # scaled to its peak
    markers = got["candidates"][-1]
    assert markers["frames"] == ["map"] and markers["actions"][0] == 3  # DELETEALL first
    assert {2, 9} <= set(markers["types"])  # spheres and utility texts
    assert all(t.split()[0] in ("alpha", "beta") for t in markers["texts"])
    serve = res["procs"]["serve"]
    assert serve["rc"] == 0
    err = serve["stderr"]
    expected = [
        "dropped message on map: data: data has 1593 values, width x height = 1600",
        "dropped message on /alpha/pose: pose.position: position (nan, 1.0, 0.0) is not finite",
        "dropped message on /beta/pose: header.frame_id: frame_id 'odom' is not the global",
        "dropped message on detections: header.frame_id: detection from unknown robot 'ghost'",
        "dropped message on /alpha/detection: header.frame_id: unknown frame 'camera_link'",
    ]
    for line in expected:
        assert err.count(line) == 1, (line, err[-3000:])  # 5 drops, ONE rate-limited warning
    assert err.count("dropped message on planner: no plan this cycle: robot 'alpha'") == 1
    events = _json_lines(serve["stdout"])
    assert any(e.get("event") == "plan-failed" and "inside an obstacle" in e["error"]
               for e in events)
    lost = [e for e in events if e.get("event") == "lost"]
    assert [e["robot"] for e in lost] == ["beta"]
    after_lost = [e for e in events if e.get("event") == "plan" and e["t_s"] > lost[0]["t_s"]]
    assert set(after_lost[0]["plans"]) == {"alpha"}  # beta's share goes to alpha
    assert set(after_lost[-1]["plans"]) == {"alpha", "beta"}  # and it rejoins


TEAMSEARCH = [sys.executable, "-m", "teamsearch"]


@pytest.mark.parametrize("agents", [False, True], ids=["serve", "agents"])
def test_ros_demo_runs_the_search_in_one_command(agents: bool) -> None:
    """``teamsearch ros demo`` (as a user types it) starts the sim and the planners, prints the
    sim's summary line once and exits 0 when the target is found, leaving no process behind."""
    import tempfile

    # seed 5 of paper-13m-3r-v1: the in-process search finds the target in 1 s
    argv = [*TEAMSEARCH, "ros", "demo", SCENARIO, "--seed", "5", "--time-scale", "4",
            "--max-time", "120", *(["--agents"] if agents else [])]
    with tempfile.TemporaryDirectory() as tmp:
        res = _run([{"name": "demo", "argv": argv, "wait": True}], Path(tmp), timeout_s=240)
    demo = res["procs"]["demo"]
    assert demo["rc"] == 0, demo["stderr"][-3000:]
    summaries = [d for d in _json_lines(demo["stdout"]) if d.get("event") == "summary"]
    assert len(summaries) == 1 and summaries[0]["found"] and summaries[0]["ros"]
    started = "agent:robot1, agent:robot2, agent:robot3" if agents else "serve"
    assert f"started sim, {started}" in demo["stderr"]
    assert "Traceback" not in demo["stderr"]


def test_ros_agent_bad_name_or_rank_is_one_line_and_exit_2(tmp_path: Path) -> None:
    params = _params_file(tmp_path)
    ghost = [*TEAMSEARCH, "ros", "agent", "--name", "ghost", "--params", str(params)]
    taken = [*TEAMSEARCH, "ros", "agent", "--name", "robot1", "--rank", "2", "--params",
             str(params)]
    res = _run([{"name": "ghost", "argv": ghost, "wait": True},
                {"name": "taken", "argv": taken, "wait": True}], tmp_path, timeout_s=120)
    for name, words in (("ghost", "robot 'ghost' is not in the parameters' robots"),
                        ("taken", "rank 2 is already taken by another robot")):
        proc = res["procs"][name]
        lines = [line for line in proc["stderr"].splitlines() if line.strip()]
        assert proc["rc"] == 2, proc["stderr"]
        assert len(lines) == 1 and lines[0].startswith("teamsearch: error: ") and words in lines[0]
