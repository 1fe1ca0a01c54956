"""A learned policy as a planner: observations of the team's knowledge, and ONNX inference.

A policy decides *where* a robot goes; paths and control stay the planner's and the
controller's. The base planner (``hierarchical`` by default) scores every robot's candidate
goals; :func:`ranked_candidates` puts them in :data:`K_CANDIDATES` slots (slot 0 is the base
planner's own choice, the rest by utility, best first); the policy picks one slot per robot
from :func:`observe`'s fixed-shape observation, and :func:`choose` turns the picks into the
team plan. The same functions build the observations of :mod:`teamsearch.envs` (where the
policy is trained) and of :class:`PolicyPlanner` (where it runs: simulator, bench, ROS), so a
trained policy sees the same inputs in both.

One robot's observation (every array float32, every value inside its declared bounds,
whatever the map size or resolution; :data:`OBSERVATION_SHAPES`):

``local`` ``(3, 16, 16)`` in [0, 1]
    an egocentric, world-aligned 8 m × 8 m window centred on the robot, one sample every
    0.5 m (rows grow with y): known obstacles (1; also off the map), cells still unsearched,
    and the target belief (probability mass per sample over the map's largest, so 1 is the
    likeliest place).
``global`` ``(4, 16, 16)`` in [0, 1]
    the whole map in 16 × 16 blocks: share of known obstacles, share unsearched, belief mass
    over the largest block's, and the robot's own block (1).
``state`` ``(8,)`` in [-1, 1]
    own x and y scaled to the map's extent, cos θ, sin θ, top speed / 2 m/s, FOV half-width /
    4 m, range / 8 m, and (rank − 1) / 9.
``teammates`` ``(9, 3)`` in [-1, 1]
    up to nine teammates in rank order: present (1), dx and dy to them over 16 m (clipped).
``candidates`` ``(8, 10)`` in [-1, 1]
    per slot: present, goal dx and dy over 16 m, path length over 32 m, IG over the largest
    IG of the slots, cost over that IG, utility over the largest |utility|, and the kind as
    one-hot (global, local, current). All 0 for an empty slot.
``action_mask`` ``(8,)`` in {0, 1}
    1 for the slots that hold a valid candidate (with a path). Between decisions (no new
    plan) only slot 0, "keep the current goal", is valid.

A policy file is an ONNX model with those inputs (any subset of the names, each
``[batch, *shape]``, float32) and one output, the ``[batch, 8]`` logits; masked slots are
never chosen (``examples/train_ppo.py`` exports one).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from teamsearch.errors import InputError
from teamsearch.planning.types import (
    Candidate,
    Planner,
    PlannerConfig,
    PlanningView,
    RobotPlan,
    RobotState,
    TeamPlan,
)

__all__ = [
    "K_CANDIDATES",
    "MAX_TEAMMATES",
    "OBSERVATION_BOUNDS",
    "OBSERVATION_SHAPES",
    "PolicyPlanner",
    "choose",
    "observe",
    "policy_path",
    "ranked_candidates",
    "stack",
]

K_CANDIDATES = 8
"""Candidate slots a policy chooses among."""
MAX_TEAMMATES = 9
"""Teammates an observation lists (a team of up to ten robots)."""
CROP = 16
"""Samples per side of the local window and blocks per side of the global view."""
CROP_SPACING_M = 0.5
"""Metres between two samples of the local window."""
SCALE_M = 16.0
"""Distances over this are clipped to ±1."""

OBSERVATION_SHAPES: dict[str, tuple[int, ...]] = {
    "local": (3, CROP, CROP),
    "global": (4, CROP, CROP),
    "state": (8,),
    "teammates": (MAX_TEAMMATES, 3),
    "candidates": (K_CANDIDATES, 10),
    "action_mask": (K_CANDIDATES,),
}
"""The shape of every key of one robot's observation."""
OBSERVATION_BOUNDS: dict[str, tuple[float, float]] = {
    "local": (0.0, 1.0), "global": (0.0, 1.0), "state": (-1.0, 1.0),
    "teammates": (-1.0, 1.0), "candidates": (-1.0, 1.0), "action_mask": (0.0, 1.0),
}
"""The closed value range of every key."""

_KINDS = ("global", "local", "current")
_OFFSETS = (np.arange(CROP) - (CROP - 1) / 2.0) * CROP_SPACING_M


def ranked_candidates(plan: RobotPlan) -> list[Candidate]:
    """The robot's candidates with a path, in slot order: the base planner's choice first,
    the others by utility (best first), at most :data:`K_CANDIDATES`."""
    usable = [i for i, c in enumerate(plan.candidates) if len(c.waypoints_xy)]
    first = [plan.chosen] if plan.ok and plan.chosen in usable else []
    rest = sorted((i for i in usable if i not in first),
                  key=lambda i: -plan.candidates[i].utility)
    return [plan.candidates[i] for i in (first + rest)[:K_CANDIDATES]]


def _blocks(n: int) -> NDArray[np.intp]:
    """Start indices of :data:`CROP` near-equal blocks over ``n`` cells (repeats when n < CROP)."""
    return np.minimum((np.arange(CROP) * n) // CROP, n - 1).astype(np.intp)


class _Layers:
    """The view's layers once per team observation: pooled for the local window, blocked for
    the global view."""

    def __init__(self, view: PlanningView) -> None:
        frame = view.frame
        self.frame = frame
        tp = view.target_probability
        belief = np.asarray(view.value_grid("target") if tp is None else tp)
        layers = np.empty((3, *frame.shape), np.float32)
        layers[0] = view.known.occupied_mask
        layers[1] = view.unsearched_mask
        layers[2] = belief
        # pool to cells of about CROP_SPACING_M so the window's samples see thin walls
        f = max(1, int(CROP_SPACING_M / frame.resolution_m + 1e-9))
        self.pool_m = f * frame.resolution_m
        rs, cs = np.arange(0, frame.rows, f), np.arange(0, frame.cols, f)
        pooled = np.add.reduceat(np.add.reduceat(layers, rs, 1), cs, 2)
        counts = _counts(frame.rows, frame.cols, rs, cs)
        pooled[0] = pooled[0] > 0  # any known obstacle in the pooled cell
        pooled[1] /= counts
        top = float(pooled[2].max())
        if top > 0:
            pooled[2] /= top
        # padded by one "off the map" cell on every side: obstacle, searched, no belief
        self.pooled = np.zeros((3, pooled.shape[1] + 2, pooled.shape[2] + 2), np.float32)
        self.pooled[0] = 1.0
        self.pooled[:, 1:-1, 1:-1] = np.clip(pooled, 0.0, 1.0)
        br, bc = _blocks(frame.rows), _blocks(frame.cols)
        g = np.zeros(OBSERVATION_SHAPES["global"], np.float32)
        g[:3] = np.add.reduceat(np.add.reduceat(layers, br, 1), bc, 2)
        g_cnt = _counts(frame.rows, frame.cols, br, bc)
        g[0] /= g_cnt
        g[1] /= g_cnt
        top = float(g[2].max())
        if top > 0:
            g[2] /= top
        self.global_view = np.clip(g, 0.0, 1.0)
        self.block_r, self.block_c = br, bc

    def local(self, x_m: float, y_m: float) -> NDArray[np.float32]:
        f = self.frame
        rows, cols = self.pooled.shape[1] - 2, self.pooled.shape[2] - 2
        r = np.floor((y_m + _OFFSETS - f.origin_y_m) / self.pool_m).astype(np.intp) + 1
        c = np.floor((x_m + _OFFSETS - f.origin_x_m) / self.pool_m).astype(np.intp) + 1
        r = np.where((r >= 1) & (r <= rows), r, 0)
        c = np.where((c >= 1) & (c <= cols), c, 0)
        return self.pooled[:, r[:, None], c[None, :]]

    def own_block(self, x_m: float, y_m: float) -> tuple[int, int]:
        f = self.frame
        r = min(max(math.floor((y_m - f.origin_y_m) / f.resolution_m), 0), f.rows - 1)
        c = min(max(math.floor((x_m - f.origin_x_m) / f.resolution_m), 0), f.cols - 1)
        return (int(np.searchsorted(self.block_r, r, side="right") - 1),
                int(np.searchsorted(self.block_c, c, side="right") - 1))


def _counts(rows: int, cols: int, rs: NDArray[np.intp], cs: NDArray[np.intp]
            ) -> NDArray[np.float32]:
    """Cells per block of ``np.add.reduceat`` with starts ``rs`` × ``cs`` (≥ 1)."""
    nr = np.diff(np.append(rs, rows)).clip(min=1)
    nc = np.diff(np.append(cs, cols)).clip(min=1)
    return np.outer(nr, nc).astype(np.float32)


def _clip1(v: float) -> float:
    return float(min(1.0, max(-1.0, v))) if math.isfinite(v) else 0.0


def _candidate_rows(state: RobotState, cands: Sequence[Candidate]) -> NDArray[np.float32]:
    out = np.zeros(OBSERVATION_SHAPES["candidates"], np.float32)
    if not cands:
        return out
    n = len(cands)
    goal = np.array([c.waypoints_xy[-1] for c in cands], np.float64)
    num = np.array([(c.length_m, c.information_gain_bits, c.cost, c.utility) for c in cands],
                   np.float64)
    ig_top = max(float(num[:, 1].max()), 1e-9)
    u_top = max(float(np.abs(num[:, 3]).max()), 1e-9)
    out[:n, 0] = 1.0
    out[:n, 1] = (goal[:, 0] - state.x_m) / SCALE_M
    out[:n, 2] = (goal[:, 1] - state.y_m) / SCALE_M
    out[:n, 3] = num[:, 0] / (2 * SCALE_M)
    out[:n, 4] = num[:, 1] / ig_top
    out[:n, 5] = num[:, 2] / ig_top
    out[:n, 6] = num[:, 3] / u_top
    for k, c in enumerate(cands):
        out[k, 7 + _KINDS.index(c.kind)] = 1.0
    return np.clip(np.nan_to_num(out, nan=0.0, posinf=1.0, neginf=-1.0), -1.0, 1.0)


def observe(view: PlanningView, states: Sequence[RobotState], plan: TeamPlan | None, *,
            decision: bool = True) -> list[dict[str, NDArray[np.float32]]]:
    """One observation per robot of ``states`` (in that order), see the module docstring.

    Args:
        view: what the team knows.
        states: the robots' poses (their specs give speed, FOV, range and rank).
        plan: the base planner's team plan whose candidates fill the slots, or None.
        decision: the policy chooses now (the mask holds every valid slot); with False only
            slot 0, the current goal, is valid.
    """
    layers = _Layers(view)
    f = view.frame
    width, height = f.cols * f.resolution_m, f.rows * f.resolution_m
    by_name = {} if plan is None else {p.robot: p for p in plan.plans}
    ordered = sorted(states, key=lambda s: (s.spec.rank, s.name))
    out: list[dict[str, NDArray[np.float32]]] = []
    for s in states:
        spec = s.spec
        state = np.array([_clip1(2 * (s.x_m - f.origin_x_m) / width - 1),
                          _clip1(2 * (s.y_m - f.origin_y_m) / height - 1),
                          math.cos(s.theta_rad), math.sin(s.theta_rad),
                          _clip1(spec.max_speed_mps / 2.0), _clip1(spec.fov_half_width_m / 4.0),
                          _clip1(spec.range_m / 8.0), _clip1((spec.rank - 1) / 9.0)],
                         np.float32)
        mates = np.zeros(OBSERVATION_SHAPES["teammates"], np.float32)
        others = [o for o in ordered if o.name != s.name][:MAX_TEAMMATES]
        for j, o in enumerate(others):
            mates[j] = (1.0, _clip1((o.x_m - s.x_m) / SCALE_M), _clip1((o.y_m - s.y_m) / SCALE_M))
        rp = by_name.get(s.name)
        cands = [] if rp is None else ranked_candidates(rp)
        mask = np.zeros(K_CANDIDATES, np.float32)
        if decision:
            mask[:len(cands)] = 1.0
        mask[0] = 1.0  # slot 0 is always a valid choice: the base plan / the current goal
        g = layers.global_view.copy()
        g[3, :, :] = 0.0
        g[(3, *layers.own_block(s.x_m, s.y_m))] = 1.0
        out.append({"local": layers.local(s.x_m, s.y_m), "global": g, "state": state,
                    "teammates": mates, "candidates": _candidate_rows(s, cands),
                    "action_mask": mask})
    return out


def choose(plan: TeamPlan, choices: Mapping[str, int]) -> TeamPlan:
    """``plan`` with robot ``name`` following its candidate in slot ``choices[name]``.

    Slot 0, and a slot that holds no candidate, keep the base planner's plan for that robot.
    """
    plans = []
    for rp in plan.plans:
        k = int(choices.get(rp.robot, 0))
        cands = ranked_candidates(rp)
        if k <= 0 or k >= len(cands):
            plans.append(rp)
            continue
        c = cands[k]
        gx, gy = c.waypoints_xy[-1]
        plans.append(replace(rp, status="ok", reason="", waypoints_xy=c.waypoints_xy,
                             goal_xy=(float(gx), float(gy)), utility=c.utility,
                             information_gain_bits=c.information_gain_bits, cost=c.cost,
                             chosen=next(i for i, o in enumerate(rp.candidates) if o is c)))
    return replace(plan, plans=tuple(plans))


POLICY_DIR = Path(__file__).resolve().parent.parent / "data" / "policies"
"""Where the shipped policies live (``policy:NAME`` finds ``NAME.onnx`` there)."""


def policy_path(ref: str) -> Path:
    """The file ``policy:ref`` means: ``ref`` itself when it exists, else the shipped
    ``POLICY_DIR/ref.onnx`` when that exists, else ``ref`` (which then fails to load)."""
    p = Path(ref)
    if not p.exists() and "/" not in ref and (POLICY_DIR / f"{ref}.onnx").is_file():
        return POLICY_DIR / f"{ref}.onnx"
    return p


def stack(observations: Sequence[Mapping[str, NDArray[np.float32]]], names: Sequence[str]
          ) -> dict[str, NDArray[np.float32]]:
    """The observations of several robots as one batch per key (the policy's input)."""
    return {k: np.stack([o[k] for o in observations]) for k in names}


class PolicyPlanner:
    """The planner ``policy:PATH``: a base planner's candidates, chosen by an ONNX policy.

    Each robot's observation (:func:`observe`) goes through the model in one batch; the
    highest logit among the valid slots is the robot's goal (greedy, so the planner is
    deterministic; ``rng`` only feeds the base planner). The base planner plans in rank order,
    so a lower-ranked robot's candidates were scored around the base planner's choices for
    the robots above it, not the policy's.

    Args:
        path: the ``.onnx`` file.
        config: the base planner's options.
        base: the base planner's registered name.
        name: the planner's name in plans and results (default ``policy:PATH``).

    Raises:
        InputError: the file is missing, is not an ONNX model, or its inputs/outputs do not
            match the observation (one line naming the file and the input).
    """

    def __init__(self, path: str | Path, config: PlannerConfig | None = None, *,
                 base: str = "hierarchical", name: str | None = None) -> None:
        from teamsearch.planning.registry import make_planner

        self.path = Path(path)
        self.name = name or f"policy:{path}"
        self.config = config or PlannerConfig()
        self.base: Planner = make_planner(base, self.config)
        self._session, self._inputs, self._output = _load(self.path)

    def logits(self, batch: Mapping[str, NDArray[np.float32]]) -> NDArray[np.float32]:
        """The model's ``[batch, K]`` logits for ``batch`` (keys: the model's inputs)."""
        feed = {k: np.ascontiguousarray(batch[k], np.float32) for k in self._inputs}
        out = self._session.run([self._output], feed)[0]
        return np.asarray(out, np.float32).reshape(-1, K_CANDIDATES)

    def act(self, observations: Sequence[Mapping[str, NDArray[np.float32]]]) -> list[int]:
        """The greedy valid slot of each observation."""
        if not observations:
            return []
        logits = self.logits(stack(observations, self._inputs))
        masks = np.stack([o["action_mask"] for o in observations]) > 0.5
        return [int(i) for i in np.argmax(np.where(masks, logits, -np.inf), axis=1)]

    def plan(self, view: PlanningView, robots: Sequence[RobotState], rng: np.random.Generator
             ) -> TeamPlan:
        """The base plan with every robot's goal chosen by the policy."""
        plan = self.base.plan(view, robots, rng)
        picks = self.act(observe(view, robots, plan))
        chosen = choose(plan, {s.name: k for s, k in zip(robots, picks)})
        return replace(chosen, planner=self.name)


def _load(path: Path) -> tuple[Any, tuple[str, ...], str]:
    """An onnxruntime session of ``path``, its input names and its output name, checked."""
    from teamsearch.fileio import read_bytes

    data = read_bytes(path)
    try:
        import onnxruntime as ort
    except ImportError as exc:  # pragma: no cover - a core dependency
        raise InputError(str(path), "needs onnxruntime (pip install onnxruntime)") from exc
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.log_severity_level = 4
    try:
        session = ort.InferenceSession(data, opts, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own classes for a malformed model
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(str(path), f"is not a loadable ONNX model ({first[:160]})") from exc
    inputs: list[str] = []
    for arg in session.get_inputs():
        want = OBSERVATION_SHAPES.get(arg.name)
        if want is None:
            raise InputError(str(path), f"model input {arg.name!r} is not an observation key; "
                             f"expected some of {', '.join(OBSERVATION_SHAPES)}")
        got = list(arg.shape)[1:]
        if len(arg.shape) != len(want) + 1 or any(
                isinstance(g, int) and g != w for g, w in zip(got, want)):
            raise InputError(str(path), f"model input {arg.name!r} has shape {list(arg.shape)}, "
                             f"expected [batch, {', '.join(map(str, want))}]")
        if arg.type != "tensor(float)":
            raise InputError(str(path), f"model input {arg.name!r} is {arg.type}, "
                             "expected tensor(float)")
        inputs.append(arg.name)
    if not inputs:
        raise InputError(str(path), "model has no inputs")
    outs = session.get_outputs()
    if len(outs) != 1 or (len(outs[0].shape) == 2 and isinstance(outs[0].shape[1], int)
                          and outs[0].shape[1] != K_CANDIDATES):
        shapes = [list(o.shape) for o in outs]
        raise InputError(str(path), f"model must have one output [batch, {K_CANDIDATES}] "
                         f"(the logits), has {shapes}")
    return session, tuple(inputs), outs[0].name
