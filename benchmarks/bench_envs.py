"""Learned-search environments and the policy planner: step, reset, vector throughput, plan.

Run: ``.venv/bin/python benchmarks/bench_envs.py [--quick] [--write] [--policy PATH]``.

(a) One env step of ``teamsearch/Search-v0`` (3 robots, the paper's 13 m world, one
    simulator step + the observation), against one bare ``Simulator.step()`` of the same
    scenario, in alternating blocks of 20 steps (side by side: the ratio is what the
    observation adds). Target ≤ 5 ms median.
(b) ``reset`` (a new episode on the same env). Target ≤ 50 ms median.
(c) Steps per second through ``gymnasium.vector.AsyncVectorEnv`` with 1 and 2 worker
    processes (the 2-core machine is shared: see the load average).
(d) One team plan (3 robots) of ``policy:PATH`` against ``hierarchical`` on the same views
    (alternating), and the ONNX inference alone. Target ≤ 10 ms per team plan.

Wall medians on a loaded shared machine hold other jobs' time slices; the CPU time
(``time.process_time``) beside them is this process's own work.

``--write`` stores the markdown in ``benchmarks/results/envs.md`` (temp file + rename).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import gymnasium
import numpy as np

from _machine import machine_lines
from teamsearch.envs import ENV_ID, SearchEnv
from teamsearch.experiments.results import atomic_write_text
from teamsearch.planning import make_planner
from teamsearch.planning.policy import POLICY_DIR, observe, stack
from teamsearch.sim import Simulator, get_scenario

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results" / "envs.md"
SCENARIO = "paper-13m-3r-v1"


def _median_ms(xs: list[float]) -> float:
    return 1000.0 * statistics.median(xs)


def step_side_by_side(blocks: int) -> tuple[float, float, float, float, float, float]:
    """Median env step and bare simulator step (ms), the view + observe part alone, their
    ratio, and the CPU time per env step and per simulator step (ms, over all blocks)."""
    env = SearchEnv(SCENARIO)
    sim = Simulator(get_scenario(SCENARIO), "hierarchical", 0)
    env_t: list[float] = []
    sim_t: list[float] = []
    obs_t: list[float] = []
    seed = 0
    env.reset(seed=seed)
    env_cpu = sim_cpu = 0.0
    for _ in range(blocks):
        c = time.process_time()
        for _ in range(20):
            t = time.perf_counter()
            _, _, term, trunc, _ = env.step(0)
            env_t.append(time.perf_counter() - t)
            if term or trunc:
                seed += 1
                env.reset(seed=seed)
        env_cpu += time.process_time() - c
        c = time.process_time()
        for _ in range(20):
            t = time.perf_counter()
            sim.step()
            sim_t.append(time.perf_counter() - t)
            if sim.done:
                sim.reset(sim.seed + 1)
        sim_cpu += time.process_time() - c
        s = env.core.sim
        for _ in range(5):
            t = time.perf_counter()
            observe(s.planning_view(), s.robot_states(), s.last_plan)
            obs_t.append(time.perf_counter() - t)
    return (_median_ms(env_t), _median_ms(sim_t), _median_ms(obs_t),
            statistics.median(env_t) / statistics.median(sim_t),
            1000.0 * env_cpu / len(env_t), 1000.0 * sim_cpu / len(sim_t))


def reset_ms(n: int) -> tuple[float, float]:
    """Median reset, wall and CPU (ms)."""
    env = SearchEnv(SCENARIO)
    env.reset(seed=0)
    times, cpu = [], []
    for seed in range(1, n + 1):
        t, c = time.perf_counter(), time.process_time()
        env.reset(seed=seed)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return _median_ms(times), _median_ms(cpu)


def vector_steps_per_s(workers: int, steps: int) -> float:
    vec = gymnasium.vector.AsyncVectorEnv(
        [lambda: gymnasium.make(ENV_ID, scenario=SCENARIO) for _ in range(workers)])
    try:
        vec.reset(seed=list(range(workers)))
        zeros = np.zeros(workers, dtype=np.int64)
        for _ in range(10):  # warm: compile and first plans in every worker
            vec.step(zeros)
        t = time.perf_counter()
        for _ in range(steps):
            vec.step(zeros)
        return workers * steps / (time.perf_counter() - t)
    finally:
        vec.close()


def plan_side_by_side(policy: str, views: int) -> tuple[float, float, float, float, float]:
    """Median team plan (ms) of the policy planner and of hierarchical, inference alone, and
    the CPU medians of the two plans."""
    sim = Simulator(get_scenario(SCENARIO), "hierarchical", 1)
    pol = make_planner(f"policy:{policy}")
    hier = make_planner("hierarchical")
    p_t: list[float] = []
    h_t: list[float] = []
    i_t: list[float] = []
    p_c: list[float] = []
    h_c: list[float] = []
    while len(p_t) < views:
        for _ in range(5):
            sim.step(replan=False)
            if sim.done:
                sim.reset(sim.seed + 1)
        view, states = sim.planning_view(), sim.robot_states()
        t, c = time.perf_counter(), time.process_time()
        hier.plan(view, states, np.random.default_rng(0))
        h_t.append(time.perf_counter() - t)
        h_c.append(time.process_time() - c)
        t, c = time.perf_counter(), time.process_time()
        plan = pol.plan(view, states, np.random.default_rng(0))
        p_t.append(time.perf_counter() - t)
        p_c.append(time.process_time() - c)
        batch = stack(observe(view, states, plan), pol._inputs)  # type: ignore[attr-defined]
        t = time.perf_counter()
        pol.logits(batch)  # type: ignore[attr-defined]
        i_t.append(time.perf_counter() - t)
    return _median_ms(p_t), _median_ms(h_t), _median_ms(i_t), _median_ms(p_c), _median_ms(h_c)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--policy", default=str(POLICY_DIR / "paper-13m-ppo-v1.onnx"))
    args = ap.parse_args()
    q = args.quick
    lines = ["## Learned-search environments and the policy planner", "", *machine_lines(), ""]
    env_ms, sim_ms, obs_ms, ratio, env_cpu, sim_cpu = step_side_by_side(5 if q else 25)
    lines += [f"(a) env step, 3 robots, {SCENARIO}: median **{env_ms:.2f} ms** wall "
              f"(bare simulator step {sim_ms:.2f} ms side by side: ratio {ratio:.2f}; "
              f"view + observation {obs_ms:.2f} ms; CPU time per step: env {env_cpu:.2f} ms, "
              f"simulator {sim_cpu:.2f} ms, replans included) — target ≤ 5 ms: "
              f"**{'met' if env_ms <= 5.0 else 'not met'}**", ""]
    r_ms, r_cpu = reset_ms(10 if q else 40)
    lines += [f"(b) reset: median **{r_ms:.1f} ms** wall ({r_cpu:.1f} ms CPU) — target ≤ 50 ms: "
              f"**{'met' if r_ms <= 50.0 else 'not met'}**", ""]
    steps = 50 if q else 300
    rates = {w: vector_steps_per_s(w, steps) for w in (1, 2)}
    lines += ["(c) AsyncVectorEnv, steps per second (all workers together): "
              + ", ".join(f"{w} worker{'s' if w > 1 else ''}: **{r:.0f}**"
                          for w, r in rates.items()), ""]
    p_ms, h_ms, i_ms, p_cpu, h_cpu = plan_side_by_side(args.policy, 10 if q else 40)
    lines += [f"(d) team plan, 3 robots: `policy:` median **{p_ms:.2f} ms** wall, {p_cpu:.2f} "
              f"ms CPU (hierarchical alone {h_ms:.2f} ms wall, {h_cpu:.2f} ms CPU on the same "
              f"views; ONNX inference {i_ms:.3f} ms) — target ≤ 10 ms: "
              f"**{'met' if p_ms <= 10.0 else 'not met'}**", ""]
    text = "\n".join(lines)
    print(text)
    if args.write:
        atomic_write_text(RESULTS, text + "\n")


if __name__ == "__main__":
    main()
