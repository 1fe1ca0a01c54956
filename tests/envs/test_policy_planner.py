"""``policy:PATH``: an ONNX policy as a planner, in the registry, the simulator and the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper

from teamsearch.cli import main
from teamsearch.errors import InputError
from teamsearch.planning import make_planner, register_planner
from teamsearch.planning.policy import (
    K_CANDIDATES,
    OBSERVATION_SHAPES,
    POLICY_DIR,
    PolicyPlanner,
    observe,
    ranked_candidates,
)
from teamsearch.sim import Simulator, get_scenario, run_episode

SHIPPED = "paper-13m-ppo-v1"


def _feature_policy(path: Path, feature: int, *, cand_shape: tuple[int, ...] | None = None,
                    out_slots: int = K_CANDIDATES) -> Path:
    """An ONNX policy whose logits are one column of ``candidates`` (4 = the IG feature):
    a real model, built by hand, whose choice is known."""
    shape = cand_shape or OBSERVATION_SHAPES["candidates"]
    inp = helper.make_tensor_value_info("candidates", TensorProto.FLOAT, ["batch", *shape])
    out = helper.make_tensor_value_info("logits", TensorProto.FLOAT, ["batch", out_slots])
    idx = helper.make_tensor("idx", TensorProto.INT64, [], [feature])
    nodes = [helper.make_node("Gather", ["candidates", "idx"], ["g"], axis=2)]
    if out_slots != K_CANDIDATES:
        starts = helper.make_tensor("s", TensorProto.INT64, [1], [0])
        ends = helper.make_tensor("e", TensorProto.INT64, [1], [out_slots])
        axes = helper.make_tensor("a", TensorProto.INT64, [1], [1])
        nodes.append(helper.make_node("Slice", ["g", "s", "e", "a"], ["logits"]))
        inits = [idx, starts, ends, axes]
    else:
        nodes.append(helper.make_node("Identity", ["g"], ["logits"]))
        inits = [idx]
    graph = helper.make_graph(nodes, "feature-policy", [inp], [out], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.save(model, path)
    return path


def test_the_policy_chooses_its_argmax_among_the_valid_slots(tmp_path: Path) -> None:
    greedy_ig = PolicyPlanner(_feature_policy(tmp_path / "ig.onnx", 4))
    sim = Simulator(get_scenario("paper-13m-3r-v1"), "hierarchical", 3)
    view, states = sim.planning_view(), sim.robot_states()
    rng = np.random.default_rng(0)
    base = make_planner("hierarchical").plan(view, states, np.random.default_rng(0))
    plan = greedy_ig.plan(view, states, rng)
    assert plan.planner == f"policy:{tmp_path / 'ig.onnx'}"
    switched = 0
    for bp, pp in zip(base.plans, plan.plans):
        ranked = ranked_candidates(bp)
        best = max(ranked, key=lambda c: c.information_gain_bits)
        chosen = pp.chosen_candidate
        assert chosen is not None and chosen.information_gain_bits == best.information_gain_bits
        assert pp.goal_xy == tuple(float(v) for v in best.waypoints_xy[-1])
        np.testing.assert_array_equal(pp.waypoints_xy, best.waypoints_xy)
        switched += best is not ranked[0]
    assert switched >= 1  # the IG-greedy choice is not the planner's own for some robot
    # the same observations, batched: the planner's logits are exactly the IG column
    obs = observe(view, states, base)
    logits = greedy_ig.logits({"candidates": np.stack([o["candidates"] for o in obs])})
    np.testing.assert_array_equal(logits, np.stack([o["candidates"][:, 4] for o in obs]))


def test_a_registered_policy_runs_an_episode_in_the_simulator(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from teamsearch.planning import registry

    # the registration lasts for this test only (later tests in the worker list the planners)
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))
    path = _feature_policy(tmp_path / "ig.onnx", 4)
    register_planner("ig-greedy-test", lambda c: PolicyPlanner(path, c, name="ig-greedy-test"),
                     replace=True)
    result = run_episode("paper-13m-2r-v1", "ig-greedy-test", seed=1)
    assert result.planner == "ig-greedy-test"
    assert result.collisions == 0 and result.replans > 0
    again = run_episode("paper-13m-2r-v1", f"policy:{path}", seed=1)
    assert again.time_to_find_s == result.time_to_find_s  # greedy: deterministic


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda d: d / "none.onnx", "file does not exist"),
        (lambda d: (d / "text.onnx").write_text("not a model") and d / "text.onnx",
         "is not a loadable ONNX model"),
        (lambda d: _feature_policy(d / "shape.onnx", 1, cand_shape=(K_CANDIDATES, 7)),
         "model input 'candidates' has shape ['batch', 8, 7], expected [batch, 8, 10]"),
        (lambda d: _feature_policy(d / "out.onnx", 1, out_slots=5),
         "model must have one output [batch, 8]"),
    ],
)
def test_a_bad_policy_file_is_one_line_and_exit_2(
        tmp_path: Path, make: object, needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    path = make(tmp_path)  # type: ignore[operator]
    with pytest.raises(InputError, match="^" + str(path)):
        make_planner(f"policy:{path}")
    assert main(["run", "paper-13m-1r-v1", "--planner", f"policy:{path}",
                 "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("teamsearch: error: "), err
    assert needle in err[0] and str(path) in err[0]
    assert not (tmp_path / "run").exists()


def test_the_shipped_policy_runs_an_episode_in_the_cli(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert (POLICY_DIR / f"{SHIPPED}.onnx").stat().st_size <= 5_000_000
    out = tmp_path / "run"
    assert main(["run", "paper-13m-3r-v1", "--planner", f"policy:{SHIPPED}", "--seed", "2",
                 "--no-animation", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"planner policy:{SHIPPED}" in printed and "target found" in printed
    assert (out / "summary.json").is_file()
