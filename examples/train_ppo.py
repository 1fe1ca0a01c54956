"""Train a search policy with stable-baselines3 (MaskablePPO) and export it to ONNX.

    pip install 'teamsearch[learn]'
    nice -n 10 python examples/train_ppo.py --scenario paper-13m-3r-v1 --timesteps 8192 \\
        --out src/teamsearch/data/policies/paper-13m-ppo-v1.onnx

The agent is one robot of the team (``teamsearch/Search-v0``, the leader by default; its
teammates follow the ``hierarchical`` planner) and every env step is a decision
(``decisions_only``): it picks one of the base planner's ranked candidate goals, with the
action mask. The exported policy runs on every robot as ``--planner policy:PATH.onnx``.

Training stops after ``--timesteps`` decisions, ``--cpu-budget-s`` of CPU time, Ctrl-C or
SIGTERM, whichever comes first, and exports the policy trained so far. ``--slot0-bias``
starts the policy's logit of slot 0 (the base planner's own choice) that much higher, so
training starts near the planner instead of at random goals. One CPU thread
(``torch.set_num_threads(1)``); the script prints the training time (CPU and wall) and
checks that onnxruntime gives the exported model the same logits as torch.
"""

from __future__ import annotations

import argparse
import signal
import time
from pathlib import Path

import numpy as np
import torch
from sb3_contrib import MaskablePPO
from sb3_contrib.common.wrappers import ActionMasker
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

from teamsearch.envs import SearchEnv
from teamsearch.planning.policy import OBSERVATION_SHAPES, PolicyPlanner


class _Logits(torch.nn.Module):
    """The actor of a MaskablePPO MultiInputPolicy: observation keys in, slot logits out."""

    def __init__(self, policy: torch.nn.Module, keys: list[str]) -> None:
        super().__init__()
        self.policy = policy
        self.keys = keys

    def forward(self, local: torch.Tensor, global_: torch.Tensor, state: torch.Tensor,
                teammates: torch.Tensor, candidates: torch.Tensor,
                action_mask: torch.Tensor) -> torch.Tensor:
        tensors = (local, global_, state, teammates, candidates, action_mask)
        obs = dict(zip(self.keys, tensors))
        features = self.policy.extract_features(obs, self.policy.pi_features_extractor)
        latent = self.policy.mlp_extractor.forward_actor(features)
        return self.policy.action_net(latent)


def export(model: MaskablePPO, path: Path) -> None:
    """Write the actor as ONNX (inputs: every observation key, ``[batch, ...]`` float32)."""
    keys = list(OBSERVATION_SHAPES)
    module = _Logits(model.policy, keys).eval()
    example = tuple(torch.zeros((2, *OBSERVATION_SHAPES[k])) for k in keys)
    batch_dim = torch.export.Dim("batch", min=1, max=4096)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.onnx")
    torch.onnx.export(module, example, str(tmp), input_names=keys, output_names=["logits"],
                      dynamic_shapes=tuple({0: batch_dim} for _ in keys),
                      dynamo=True, external_data=False)
    tmp.replace(path)
    # the same logits through onnxruntime as through torch, on random observations
    rng = np.random.default_rng(0)
    batch = {k: rng.uniform(0, 1, (4, *s)).astype(np.float32)
             for k, s in OBSERVATION_SHAPES.items()}
    with torch.no_grad():
        want = module(*(torch.from_numpy(batch[k]) for k in keys)).numpy()
    got = PolicyPlanner(path).logits(batch)
    np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-4)


class _CpuBudget(BaseCallback):
    """Stops training once this process has used ``budget_s`` seconds of CPU."""

    def __init__(self, budget_s: float) -> None:
        super().__init__()
        self.budget_s = budget_s
        self.cpu0 = time.process_time()

    def _on_step(self) -> bool:
        return time.process_time() - self.cpu0 < self.budget_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-13m-3r-v1")
    ap.add_argument("--timesteps", type=int, default=8192, help="decisions to train on")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--slot0-bias", type=float, default=3.0)
    ap.add_argument("--cpu-budget-s", type=float, default=1500.0,
                    help="stop training after this much CPU time (default 25 min)")
    ap.add_argument("--out", type=Path, default=Path("policy.onnx"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)

    def masks(env: SearchEnv) -> np.ndarray:
        return env.action_masks()

    env = ActionMasker(Monitor(SearchEnv(args.scenario, decisions_only=True)),
                       lambda e: masks(e.unwrapped))
    model = MaskablePPO("MultiInputPolicy", env, n_steps=256, batch_size=64, n_epochs=5,
                        learning_rate=3e-4, gamma=0.99, ent_coef=0.01, seed=args.seed,
                        policy_kwargs={"net_arch": [64, 64]}, verbose=1, device="cpu")
    with torch.no_grad():
        model.policy.action_net.bias[0] += args.slot0_bias
    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)  # `kill PID` as Ctrl-C: also in a background job
    signal.signal(signal.SIGINT, stop)
    t0, cpu0 = time.perf_counter(), time.process_time()
    try:  # Ctrl-C, SIGTERM or the CPU budget end training early: the policy so far is kept
        model.learn(total_timesteps=args.timesteps, callback=_CpuBudget(args.cpu_budget_s))
    except KeyboardInterrupt:
        print("interrupted: exporting the policy trained so far")
    wall_s, cpu_s = time.perf_counter() - t0, time.process_time() - cpu0
    model.save(args.out.with_suffix(".zip"))  # the SB3 model too, to re-export or go on
    export(model, args.out)
    print(f"trained {model.num_timesteps} decisions on {args.scenario}: {cpu_s:.0f} s CPU, "
          f"{wall_s:.0f} s wall (one thread); wrote {args.out} "
          f"({args.out.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
