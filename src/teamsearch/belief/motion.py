"""Target motion models ``p(x_k | x_{k-1})`` for the prediction step (the paper's eq. 1).

Each model moves a grid belief by a shift ``V·Δt`` and blurs it with an isotropic Gaussian
``Σ = σ² I``; the transition is restricted to the allowed cells and normalised per source cell,

    b'(x) = Σ_x' T(x | x') b(x'),   T(x | x') = K(x − x') 1[x allowed] / Z(x'),
    Z(x') = Σ_x K(x − x') 1[x allowed],

so no probability leaks into blocked cells or off the map and a target near a wall stays near
it. A source cell with ``Z = 0`` (every move blocked) keeps its mass in place. With blocked cells
the step is taken in moves of at most one cell (:func:`gaussian_shift_transition`), so mass
never tunnels through a wall.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy import ndimage

from teamsearch.geometry.frame import Frame

__all__ = [
    "ConstantVelocityMotion",
    "MotionModel",
    "RandomWalkMotion",
    "StaticMotion",
    "gaussian_shift_transition",
]

_Z_MIN = 1e-12


@runtime_checkable
class MotionModel(Protocol):
    """A target motion model on a grid.

    ``transition`` returns the predicted, unnormalised belief; it must be non-negative and
    zero outside ``allowed``. :meth:`teamsearch.belief.TargetBelief.predict` renormalises.
    """

    def transition(
        self,
        probabilities: NDArray[np.float64],
        frame: Frame,
        dt_s: float,
        allowed: NDArray[np.bool_],
    ) -> NDArray[np.float64]:
        """The predicted belief after ``dt_s`` seconds."""
        ...


def _shift_axis(a: NDArray[np.float64], d: float, axis: int) -> NDArray[np.float64]:
    """Move mass by ``d`` cells along ``axis`` by linear interpolation; mass off the edge is lost.

    A unit mass at ``j`` goes to ``j + k`` (weight ``1 − f``) and ``j + k + 1`` (weight
    ``f``), with ``k = ⌊d⌋``, ``f = d − k``: its mean moves by exactly ``d``. The transpose of a
    shift by ``d`` is the shift by ``−d``.
    """
    if d == 0.0:
        return a
    k = math.floor(d)
    f = d - k
    out = np.zeros_like(a)
    n = a.shape[axis]
    for offset, weight in ((k, 1.0 - f), (k + 1, f)):
        if weight == 0.0 or abs(offset) >= n:
            continue
        src = [slice(None)] * a.ndim
        dst = [slice(None)] * a.ndim
        if offset >= 0:
            src[axis] = slice(0, n - offset)
            dst[axis] = slice(offset, n)
        else:
            src[axis] = slice(-offset, n)
            dst[axis] = slice(0, n + offset)
        out[tuple(dst)] += weight * a[tuple(src)]
    return out


def _shift(a: NDArray[np.float64], d_rows: float, d_cols: float) -> NDArray[np.float64]:
    return _shift_axis(_shift_axis(a, d_rows, 0), d_cols, 1)


def _blur(a: NDArray[np.float64], sigma_cells: float) -> NDArray[np.float64]:
    if sigma_cells <= 0.0:
        return a
    result: NDArray[np.float64] = ndimage.gaussian_filter(
        a, sigma_cells, mode="constant", cval=0.0, truncate=4.0
    )
    return result


Operator = Callable[[NDArray[np.float64]], NDArray[np.float64]]


class _Step:
    """One transition ``K`` restricted to the allowed cells and normalised per source cell.

    ``1 / Z(x')`` with ``Z(x') = Σ_x K(x | x') 1[x allowed]`` is computed once, so repeated
    sub-steps of the same kernel cost one forward pass each.
    """

    def __init__(self, allowed: NDArray[np.float64], forward: Operator, adjoint: Operator):
        z = adjoint(allowed)
        self.movable = z > _Z_MIN
        self.inv_z = np.where(self.movable, 1.0 / np.where(self.movable, z, 1.0), 0.0)
        self.allowed = allowed
        self.forward = forward

    def __call__(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        moved = np.maximum(self.forward(p * self.inv_z) * self.allowed, 0.0)
        moved[~self.movable] += p[~self.movable]
        return moved


@njit(cache=True)
def _stencil(
    a: NDArray[np.float64], offsets: NDArray[np.int64], weights: NDArray[np.float64], axis: int
) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """``out[i] = Σ_t w_t a[i − o_t]`` along ``axis`` (mass at ``j`` moves to ``j + o_t``)."""
    rows, cols = a.shape
    out = np.zeros_like(a)
    for t in range(offsets.shape[0]):
        o = offsets[t]
        w = weights[t]
        if w == 0.0:
            continue
        if axis == 0:
            for r in range(max(0, o), min(rows, rows + o)):
                for c in range(cols):
                    out[r, c] += w * a[r - o, c]
        else:
            for r in range(rows):
                for c in range(max(0, o), min(cols, cols + o)):
                    out[r, c] += w * a[r, c - o]
    return out


@njit(cache=True)
def _stencil_step(
    p: NDArray[np.float64],
    inv_z: NDArray[np.float64],
    allowed: NDArray[np.float64],
    offsets: NDArray[np.int64],
    weights: NDArray[np.float64],
    axis: int,
) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """One normalised move: ``out = allowed · K(p / Z)``, plus ``p`` where ``Z = 0``."""
    moved = _stencil(p * inv_z, offsets, weights, axis)
    rows, cols = p.shape
    for r in range(rows):
        for c in range(cols):
            moved[r, c] *= allowed[r, c]
            if inv_z[r, c] == 0.0:
                moved[r, c] += p[r, c]
    return moved


@njit(cache=True)
def _blur_normalisers(
    allowed: NDArray[np.bool_], w: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # pragma: no cover - compiled
    """``1[allowed] / Z`` of the three-tap blur ``[w, 1 − 2w, w]`` along rows and along columns
    (``1 / Z`` as :class:`_StencilStep` computes it; 0 where ``Z ≤`` :data:`_Z_MIN` or the
    cell is not allowed)."""
    rows, cols = allowed.shape
    inv0 = np.empty((rows, cols))
    inv1 = np.empty((rows, cols))
    mid = 1.0 - 2.0 * w
    for axis in range(2):
        for r in range(rows):
            for c in range(cols):
                # the adjoint taps in _stencil's order: offsets +1, 0, -1 (weights w, mid, w)
                z = 0.0
                if axis == 0:
                    if r >= 1:
                        z += w * allowed[r - 1, c]
                    z += mid * allowed[r, c]
                    if r + 1 < rows:
                        z += w * allowed[r + 1, c]
                    inv0[r, c] = 1.0 / z if z > _Z_MIN and allowed[r, c] else 0.0
                else:
                    if c >= 1:
                        z += w * allowed[r, c - 1]
                    z += mid * allowed[r, c]
                    if c + 1 < cols:
                        z += w * allowed[r, c + 1]
                    inv1[r, c] = 1.0 / z if z > _Z_MIN and allowed[r, c] else 0.0
    return inv0, inv1


@njit(cache=True)
def _blur_walls(
    p: NDArray[np.float64],
    allowed: NDArray[np.bool_],
    b0: NDArray[np.float64],
    b1: NDArray[np.float64],
    w: float,
    n_blur: int,
    u: NDArray[np.float64],
    nxt: NDArray[np.float64],
) -> NDArray[np.float64]:  # pragma: no cover - compiled
    """``n_blur`` times: the normalised three-tap move along rows, then along columns.

    Each pass computes what :class:`_StencilStep` computes, with the same floating-point
    operations in the same order (so the same numbers), fused into one sweep over the rows per
    iteration. What makes the fusion cheap:

    * the vertical move of row ``r`` needs ``src · (1 / Z)`` of rows ``r − 1 .. r + 1`` only,
      and each iteration stores exactly that product for the next one (in ``u``/``nxt``,
      ``(rows + 2, cols)`` work arrays whose zero first and last rows stand for the missing
      neighbours: they add ``w · 0``);
    * its horizontal move needs row ``r`` only (a padded one-row buffer);
    * the restriction to the allowed cells is folded into ``b0``/``b1`` (``1[allowed] / Z``,
      :func:`_blur_normalisers`): ``(m · a) / Z == m · (a / Z)`` exactly for ``a ∈ {0, 1}``;
    * the "keep the mass of a source that cannot move" term is always 0 here: an allowed cell
      has ``Z ≥ 1 − 2w > 0``, and a cell that is not allowed holds no mass.
    """
    rows, cols = p.shape
    mid = 1.0 - 2.0 * w
    out = np.empty_like(p)
    q = np.zeros(cols + 2)  # column c + 1: the vertical result / Z of row r
    u[0, :] = 0.0
    u[rows + 1, :] = 0.0
    nxt[0, :] = 0.0
    nxt[rows + 1, :] = 0.0
    for r in range(rows):
        for c in range(cols):
            u[r + 1, c] = p[r, c] * b0[r, c]
    for it in range(n_blur):
        last = it == n_blur - 1
        for r in range(rows):
            for c in range(cols):
                q[c + 1] = (w * u[r + 2, c] + mid * u[r + 1, c] + w * u[r, c]) * b1[r, c]
            if last:
                for c in range(cols):
                    a = 1.0 if allowed[r, c] else 0.0
                    out[r, c] = (w * q[c + 2] + mid * q[c + 1] + w * q[c]) * a
            else:
                for c in range(cols):
                    nxt[r + 1, c] = (w * q[c + 2] + mid * q[c + 1] + w * q[c]) * b0[r, c]
        u, nxt = nxt, u
    return out


class _NormaliserCache(threading.local):
    """The last :func:`_blur_normalisers` of this thread, reused while the allowed cells and
    the tap weight are the same (a belief is predicted on the same map step after step), and
    the work arrays of :func:`_blur_walls`."""

    def __init__(self) -> None:
        self._key: tuple[NDArray[np.bool_], float] | None = None
        self._value: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self.work: tuple[NDArray[np.float64], NDArray[np.float64]] = (np.empty((0, 0)),) * 2

    def work_arrays(
        self, shape: tuple[int, int]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Two ``(rows + 2, cols)`` scratch arrays (reused: any content)."""
        if self.work[0].shape != (shape[0] + 2, shape[1]):
            self.work = (np.empty((shape[0] + 2, shape[1])), np.empty((shape[0] + 2, shape[1])))
        return self.work

    def get(
        self, allowed: NDArray[np.bool_], w: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        key = self._key
        if (
            key is not None
            and self._value is not None
            and key[1] == w
            and key[0].shape == allowed.shape
            and _equal_masks(key[0], allowed)
        ):
            return self._value
        self._value = _blur_normalisers(allowed, w)
        self._key = (allowed.copy(), w)
        return self._value


def _equal_masks(a: NDArray[np.bool_], b: NDArray[np.bool_]) -> bool:
    """Whether two C-contiguous bool arrays of one shape are equal (8 cells per compare)."""
    fa, fb = a.reshape(-1), b.reshape(-1)
    n8 = fa.size - fa.size % 8
    return bool(
        np.array_equal(fa[:n8].view(np.uint64), fb[:n8].view(np.uint64))
        and np.array_equal(fa[n8:], fb[n8:])
    )


_NORMALISERS = _NormaliserCache()


class _StencilStep:
    """A move of at most one cell along one axis, restricted and normalised (compiled)."""

    def __init__(
        self, allowed: NDArray[np.float64], offsets: list[int], weights: list[float], axis: int
    ) -> None:
        self.offsets = np.asarray(offsets, dtype=np.int64)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.axis = axis
        self.allowed = allowed
        z = _stencil(allowed, -self.offsets, self.weights, axis)  # the adjoint on 1[allowed]
        movable = z > _Z_MIN
        self.inv_z = np.where(movable, 1.0 / np.where(movable, z, 1.0), 0.0)

    @classmethod
    def shift(cls, allowed: NDArray[np.float64], d: float, axis: int) -> _StencilStep:
        """Linear-interpolation shift by ``d`` cells, ``|d| ≤ 1``."""
        k = math.floor(d)
        f = d - k
        return cls(allowed, [k, k + 1], [1.0 - f, f], axis)

    def __call__(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        result: NDArray[np.float64] = _stencil_step(
            p, self.inv_z, self.allowed, self.offsets, self.weights, self.axis
        )
        return result


def _unit_steps(d: float) -> list[float]:
    """Split a shift into steps of at most one cell: whole cells, then the fraction."""
    n_whole = math.floor(abs(d))
    steps = [math.copysign(1.0, d)] * n_whole
    frac = d - math.copysign(n_whole, d)
    return [*steps, frac] if frac != 0.0 else steps


def gaussian_shift_transition(
    probabilities: NDArray[np.float64],
    allowed: NDArray[np.bool_],
    d_rows: float,
    d_cols: float,
    sigma_cells: float,
) -> NDArray[np.float64]:
    """Apply ``T(x | x') ∝ N(x; x' + d, σ²) 1[x allowed]``, normalised per source cell.

    With every cell allowed this is one shift (linear interpolation, mean exact) and one
    Gaussian blur. With blocked cells, one big jump could tunnel through a thin wall, so the
    step is split into moves of at most one cell along one axis each: the shift into whole
    cells plus one fraction per axis, the blur into three-tap kernels ``[w, 1 − 2w, w]`` per
    axis (``w ≤ 1/3``, total variance exactly ``σ²``), each move normalised per source cell.
    Mass then only flows through allowed cells, 4-connected, and never crosses a wall.

    Args:
        probabilities: the belief ``[row, col]`` (not modified).
        allowed: bool, cells the target may occupy.
        d_rows: mean shift along rows (y), cells.
        d_cols: mean shift along columns (x), cells.
        sigma_cells: Gaussian standard deviation, cells (0 = a pure shift).

    Returns:
        The predicted belief (non-negative, zero outside ``allowed``, total mass kept).

    >>> p = np.zeros((1, 5)); p[0, 1] = 1.0
    >>> gaussian_shift_transition(p, np.ones((1, 5), bool), 0.0, 1.5, 0.0).round(3).tolist()
    [[0.0, 0.0, 0.5, 0.5, 0.0]]
    """
    p = np.where(allowed, probabilities, 0.0)
    if allowed.all():
        # Adjoint of "shift then blur" is "blur then shift back" (symmetric kernel).
        return _Step(
            allowed.astype(np.float64),
            lambda x: _blur(_shift(x, d_rows, d_cols), sigma_cells),
            lambda x: _shift(_blur(x, sigma_cells), -d_rows, -d_cols),
        )(p)
    a = allowed.astype(np.float64)
    for axis, d in ((0, d_rows), (1, d_cols)):
        steps: dict[float, _StencilStep] = {}
        for step in _unit_steps(d):
            if step not in steps:
                steps[step] = _StencilStep.shift(a, step, axis)
            p = steps[step](p)
    variance = sigma_cells * sigma_cells
    if variance > 0.0:
        n_blur = math.ceil(variance / (2.0 / 3.0))
        w = variance / n_blur / 2.0
        mask = np.ascontiguousarray(allowed, dtype=np.bool_)
        b0, b1 = _NORMALISERS.get(mask, w)
        u, nxt = _NORMALISERS.work_arrays(mask.shape)
        p = _blur_walls(np.ascontiguousarray(p, dtype=np.float64), mask, b0, b1, w, n_blur, u,
                        nxt)
    return p


def _check_dt(dt_s: float) -> None:
    if not (math.isfinite(dt_s) and dt_s >= 0.0):
        raise ValueError(f"dt_s must be finite and >= 0, got {dt_s}")


def _check_sigma(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"{name} must be finite and >= 0, got {v}")
    return v


class _GaussianShiftMotion:
    """Shared ``transition`` of the built-in models: a shift plus a Gaussian blur."""

    def moments_cells(self, frame: Frame, dt_s: float) -> tuple[float, float, float]:
        """``(d_rows, d_cols, sigma_cells)`` of the step, in cells."""
        raise NotImplementedError

    def transition(
        self,
        probabilities: NDArray[np.float64],
        frame: Frame,
        dt_s: float,
        allowed: NDArray[np.bool_],
    ) -> NDArray[np.float64]:
        """The predicted belief: :func:`gaussian_shift_transition` with this model's step."""
        _check_dt(dt_s)
        d_rows, d_cols, sigma_cells = self.moments_cells(frame, dt_s)
        return gaussian_shift_transition(probabilities, allowed, d_rows, d_cols, sigma_cells)


@dataclass(frozen=True)
class StaticMotion(_GaussianShiftMotion):
    """A static target: ``p(x_k | x_{k−1}) = N(x_{k−1}; x_k, Σ)``, ``Σ = sigma_m² I``.

    ``sigma_m`` is the noise per prediction step, as in the paper (not scaled by ``dt_s``);
    0 leaves the belief unchanged.

    Attributes:
        sigma_m: standard deviation of the per-step position noise, metres.
    """

    sigma_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma_m", _check_sigma("sigma_m", self.sigma_m))

    def moments_cells(self, frame: Frame, dt_s: float) -> tuple[float, float, float]:
        """No shift; blur by ``sigma_m``."""
        return 0.0, 0.0, frame.metres_to_cells(self.sigma_m)


@dataclass(frozen=True)
class ConstantVelocityMotion(_GaussianShiftMotion):
    """A target moving at a known velocity: ``N(x_{k−1}; x_k + V·Δt, Σ)`` (the paper's model).

    The shift ``V·Δt`` is sub-cell exact (linear interpolation moves the mean by exactly
    ``V·Δt`` away from walls and edges); ``Σ = sigma_m² I`` per step.

    Attributes:
        vx_mps: velocity along x, metres per second.
        vy_mps: velocity along y, metres per second.
        sigma_m: standard deviation of the per-step position noise, metres.
    """

    vx_mps: float
    vy_mps: float
    sigma_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("vx_mps", "vy_mps"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "sigma_m", _check_sigma("sigma_m", self.sigma_m))

    def moments_cells(self, frame: Frame, dt_s: float) -> tuple[float, float, float]:
        """Shift by ``V·dt_s`` (rows along y, columns along x), blur by ``sigma_m``."""
        return (
            frame.metres_to_cells(self.vy_mps * dt_s),
            frame.metres_to_cells(self.vx_mps * dt_s),
            frame.metres_to_cells(self.sigma_m),
        )


@dataclass(frozen=True)
class RandomWalkMotion(_GaussianShiftMotion):
    """A target wandering at random: Gaussian noise with ``σ = speed_sigma_mps · √Δt``.

    Attributes:
        speed_sigma_mps: diffusion scale, metres per √second.
    """

    speed_sigma_mps: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "speed_sigma_mps", _check_sigma("speed_sigma_mps", self.speed_sigma_mps)
        )

    def moments_cells(self, frame: Frame, dt_s: float) -> tuple[float, float, float]:
        """No shift; blur by ``speed_sigma_mps · √dt_s``."""
        return 0.0, 0.0, frame.metres_to_cells(self.speed_sigma_mps * math.sqrt(dt_s))
