"""The grid Bayesian filter over the target position (Kim, Gupta and Sentis, eqs. 1–2).

Prediction (eq. 1): ``b⁻(x) = Σ_x' p(x | x') b(x')`` with a :class:`MotionModel`.
Correction (eq. 2), all agents at once, their observations independent given ``x``:

    b(x) ∝ b⁻(x) Π_i P(z_i | x),
    P(z_i = detect | x) = Pd_i if x ∈ FOV_i else Pfa_i,   P(no detect | x) = the complement.

A detector that reports WHERE it saw the target (``SensorSpec.detection_sigma_m``) adds a
Gaussian around the reported point ``z`` to the in-view term:
``P(z | x ∈ FOV) = Pd · φ_σ(z − x) · δ² + (1 − Pd) · Pfa / n``, ``P(z | x ∉ FOV) = Pfa / n``,
so the belief peaks at ``z`` and repeated detections sharpen it.

A robot that saw nothing thus lowers the belief inside its view (negative information).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from teamsearch.belief.motion import MotionModel
from teamsearch.errors import InputError, OutOfBoundsError
from teamsearch.geometry.frame import Frame
from teamsearch.maps.logodds import binary_entropy_bits
from teamsearch.sensing.sensor import Observation, SensorSpec

__all__ = ["CorrectionResult", "TargetBelief"]

_MAX_RATIO = 1e100


@dataclass(frozen=True)
class CorrectionResult:
    """What one :meth:`TargetBelief.update` did.

    Attributes:
        evidence: ``p(z_1..z_n | past)``, the normaliser of eq. 2 (before any reset).
        reset: True when every allowed cell lost its mass and the belief was reset to uniform.
    """

    evidence: float
    reset: bool


def _allowed_from(frame: Frame, blocked: ArrayLike | None) -> NDArray[np.bool_]:
    if blocked is None:
        return np.ones(frame.shape, dtype=np.bool_)
    b = np.asarray(blocked, dtype=np.bool_)
    if b.shape != frame.shape:
        raise ValueError(f"blocked mask shape {b.shape} != frame shape {frame.shape}")
    return ~b


@njit(cache=True)
def _masked_copy(p: NDArray[np.float64], blocked: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``np.where(~blocked, p, 0.0)`` in one pass."""  # pragma: no cover - compiled
    rows, cols = p.shape
    out = np.empty((rows, cols))
    for r in range(rows):
        for c in range(cols):
            out[r, c] = 0.0 if blocked[r, c] else p[r, c]
    return out


@njit(cache=True)
def _scale_view(post: NDArray[np.float64], rows: NDArray[np.int64], cols: NDArray[np.int64],
                ratio: float) -> float:  # pragma: no cover - compiled
    """``post[rows, cols] *= ratio`` with numpy's fancy-index semantics (a cell listed twice
    is scaled once), then the largest value on those cells (-inf when none); -2 when a
    cell is off the grid (nothing changed)."""
    n_rows, n_cols = post.shape
    n = rows.shape[0]
    for k in range(n):
        if rows[k] < 0 or rows[k] >= n_rows or cols[k] < 0 or cols[k] >= n_cols:
            return -2.0
    scaled = np.empty(n)
    for k in range(n):
        scaled[k] = post[rows[k], cols[k]] * ratio
    for k in range(n):
        post[rows[k], cols[k]] = scaled[k]
    peak = -np.inf
    for k in range(n):
        v = post[rows[k], cols[k]]
        if v > peak:
            peak = v
    return peak


class TargetBelief:
    """A posterior over the target's cell on a :class:`Frame`; state carried over time.

    Args:
        frame: the grid's placement in the world.
        probabilities: non-negative ``[row, col]`` weights with a positive finite sum; they
            are copied and normalised.

    >>> b = TargetBelief.uniform(Frame(0, 0, 1.0, 1, 4))
    >>> obs = Observation("r1", 0.5, 0.5, SensorSpec(1.0, 1.0, 0.8, 0.0), [[0, 0], [0, 1]],
    ...                   [False, False], detected=False)
    >>> _ = b.update([obs])
    >>> b.probabilities.round(4).tolist()   # 0.2 / (2·0.2 + 2·1) in view, 1 / 2.4 out
    [[0.0833, 0.0833, 0.4167, 0.4167]]
    """

    def __init__(self, frame: Frame, probabilities: ArrayLike) -> None:
        p = np.array(probabilities, dtype=np.float64, copy=True)
        if p.shape != frame.shape:
            raise ValueError(f"probabilities shape {p.shape} != frame shape {frame.shape}")
        if not np.all(np.isfinite(p)) or np.any(p < 0.0):
            raise ValueError("probabilities must be finite and >= 0")
        total = float(p.sum())
        if not total > 0.0:
            raise ValueError("probabilities must have a positive sum")
        self._frame = frame
        self._p = p / total

    # ------------------------------------------------------------------ priors
    @classmethod
    def uniform(cls, frame: Frame, mask: ArrayLike | None = None) -> TargetBelief:
        """Uniform over ``mask`` (all cells when ``None``).

        The paper's prior is uniform over the unknown cells ``M[m = 0.5]``:
        ``TargetBelief.uniform(frame, grid_map.unknown_mask())``; uniform over free and
        unknown cells is ``mask=~grid_map.occupied_mask()``.

        Raises:
            ValueError: the mask is empty or of the wrong shape.
        """
        m = np.ones(frame.shape, dtype=np.bool_) if mask is None else np.asarray(mask, bool)
        if m.shape != frame.shape:
            raise ValueError(f"mask shape {m.shape} != frame shape {frame.shape}")
        if not m.any():
            raise ValueError("uniform prior over an empty mask")
        return cls(frame, m.astype(np.float64))

    @classmethod
    def from_array(
        cls, frame: Frame, weights: ArrayLike, mask: ArrayLike | None = None
    ) -> TargetBelief:
        """A user prior: ``weights`` (any non-negative scale) restricted to ``mask``."""
        w = np.array(weights, dtype=np.float64, copy=True)
        if mask is not None:
            m = np.asarray(mask, dtype=np.bool_)
            if m.shape != w.shape:
                raise ValueError(f"mask shape {m.shape} != weights shape {w.shape}")
            w[~m] = 0.0
        return cls(frame, w)

    @classmethod
    def from_image(
        cls, path: str | Path, frame: Frame, mask: ArrayLike | None = None
    ) -> TargetBelief:
        """A user prior from a greyscale image: brighter pixels are more likely.

        The image has ``frame.rows`` rows and ``frame.cols`` columns; its top row is the
        map's top (largest y), as in ROS map images, so it is flipped to ``[row, col]``.

        Raises:
            InputError: the file is unreadable, of the wrong size, or all black (in ``mask``).
        """
        from PIL import Image, UnidentifiedImageError

        source = str(path)
        try:
            with Image.open(path) as img:
                grey = np.asarray(img.convert("F"), dtype=np.float64)
        except (OSError, UnidentifiedImageError) as exc:
            raise InputError(source, f"cannot read the prior image: {exc}") from exc
        if grey.shape != frame.shape:
            raise InputError(
                source,
                f"image is {grey.shape[1]}x{grey.shape[0]} px, the map is "
                f"{frame.cols}x{frame.rows} cells",
            )
        try:
            return cls.from_array(frame, grey[::-1].copy(), mask)
        except ValueError as exc:
            raise InputError(source, f"prior has no positive weight: {exc}") from exc

    from_prior_image = from_image

    def copy(self) -> TargetBelief:
        """An independent copy."""
        return TargetBelief(self._frame, self._p)

    # ------------------------------------------------------------------ views
    @property
    def frame(self) -> Frame:
        """The grid's frame."""
        return self._frame

    @property
    def probabilities(self) -> NDArray[np.float64]:
        """Read-only view of ``b(x)`` per cell (sums to 1)."""
        view = self._p.view()
        view.setflags(write=False)
        return view

    def entropy_bits(self) -> float:
        """Shannon entropy ``H(b) = −Σ b(x) log2 b(x)`` in bits, within ``[0, log2 N]``."""
        p = self._p[self._p > 0.0]
        return float(max(0.0, -(p * np.log2(p)).sum()))

    def map_cell(self) -> tuple[int, int]:
        """``(row, col)`` of the most probable cell (the first one, row-major, on ties)."""
        r, c = np.unravel_index(int(np.argmax(self._p)), self._frame.shape)
        return int(r), int(c)

    def map_xy(self) -> tuple[float, float]:
        """World ``(x, y)`` of the centre of :meth:`map_cell`, metres."""
        x, y = self._frame.cell_to_world([self.map_cell()])[0]
        return float(x), float(y)

    def mean_xy(self) -> tuple[float, float]:
        """Posterior mean position ``Σ b(x) x``, metres."""
        xs, ys = self._frame.cell_centers()
        return float((self._p * xs).sum()), float((self._p * ys).sum())

    def mass(self, mask_or_cells: ArrayLike) -> float:
        """Probability that the target is in a set of cells.

        Args:
            mask_or_cells: a bool ``[row, col]`` mask of the frame's shape, or ``(K, 2)``
                int cells (a cell listed twice counts once).
        """
        a = np.asarray(mask_or_cells)
        if a.dtype == np.bool_ and a.shape == self._frame.shape:
            return float(self._p[a].sum())
        cells = a.reshape(-1, 2).astype(np.int64)
        if not np.all(self._frame.contains_cell(cells)):
            raise OutOfBoundsError(f"cells outside the grid {self._frame.shape}")
        flat = np.unique(cells[:, 0] * self._frame.cols + cells[:, 1])
        return float(self._p.reshape(-1)[flat].sum())

    def detection_probability(self, cells: ArrayLike, spec: SensorSpec) -> float:
        """``P(detect) = Pd · m + Pfa · (1 − m)`` for a view of the cells, ``m`` their mass."""
        m = self.mass(cells)
        return spec.detection_probability * m + spec.false_alarm_probability * (1.0 - m)

    def expected_information_gain_bits(self, cells: ArrayLike, spec: SensorSpec) -> float:
        """Mutual information ``I(x; z)`` between the target cell and one detection outcome.

        For a view of mass ``m``: ``I = H_b(Pd·m + Pfa·(1 − m)) − m·H_b(Pd) − (1 − m)·H_b(Pfa)``
        bits, with ``H_b`` the binary entropy: the expected drop of the belief entropy if the
        agent looked at ``cells`` now. 0 when ``Pd = Pfa`` (an uninformative detector) or
        ``m ∈ {0, 1}``; at most 1 bit.

        >>> b = TargetBelief.uniform(Frame(0, 0, 1.0, 1, 2))
        >>> b.expected_information_gain_bits([[0, 0]], SensorSpec(1.0, 1.0))
        1.0
        """
        m = min(max(self.mass(cells), 0.0), 1.0)
        pd, pfa = spec.detection_probability, spec.false_alarm_probability
        h = binary_entropy_bits([pd * m + pfa * (1.0 - m), pd, pfa])
        return float(max(0.0, h[0] - m * h[1] - (1.0 - m) * h[2]))

    # ------------------------------------------------------------------ filter
    def predict(
        self, dt_s: float, motion: MotionModel, blocked: ArrayLike | None = None
    ) -> None:
        """Prediction step (eq. 1) over ``dt_s`` seconds.

        Mass never enters ``blocked`` cells or leaves the map: the motion model's transition
        is restricted to the allowed cells and normalised per source cell. Mass already on a
        blocked cell (a cell that just became known occupied) is dropped and the rest
        renormalised; if no allowed cell keeps any mass the belief becomes uniform over them.
        """
        allowed = _allowed_from(self._frame, blocked)
        base = np.where(allowed, self._p, 0.0)
        predicted = np.asarray(motion.transition(base, self._frame, dt_s, allowed), np.float64)
        if predicted.shape != self._frame.shape:
            raise ValueError(f"motion model returned shape {predicted.shape}")
        predicted = np.where(allowed & np.isfinite(predicted), np.maximum(predicted, 0.0), 0.0)
        self._set_normalised(predicted, blocked)

    def update(
        self, observations: Iterable[Observation], blocked: ArrayLike | None = None
    ) -> CorrectionResult:
        """Correction step (eq. 2) with every agent's observation at once.

        ``b(x) ∝ b⁻(x) Π_i P(z_i | x)`` with ``P(detect | x) = Pd`` in the agent's view (the
        observed cells) and ``Pfa`` elsewhere; a non-detection uses ``1 − Pd`` and
        ``1 − Pfa``. Cost ``O(N + Σ K_i)``: the factor common to all cells outside a view is
        divided out, only the observed cells are touched. A cell listed twice in one
        observation counts once. Blocked cells get zero.

        Degenerate case: when the observations remove all mass from the allowed cells (e.g.
        ``Pd = 1`` and every allowed cell seen with no detection, or detections in disjoint
        views with ``Pfa = 0``), the belief is reset to uniform over the allowed cells and
        ``reset`` is True: the evidence contradicts the model, so we start over.
        """
        if blocked is None:
            post = self._p.copy()
        else:
            b = np.asarray(blocked, dtype=np.bool_)
            if b.shape != self._frame.shape:
                raise ValueError(f"blocked mask shape {b.shape} != frame shape "
                                 f"{self._frame.shape}")
            post = _masked_copy(self._p, b)
        log_common = 0.0
        restrict: NDArray[np.int32] | None = None
        n_restrict = 0
        for obs in observations:
            cells = obs.cells
            rows, cols = cells[:, 0], cells[:, 1]
            inside, outside = self._likelihood(obs)
            peak_in = (max(inside, 0.0) if isinstance(inside, float)
                       else float(np.max(inside, initial=0.0)))
            if outside > 0.0 and peak_in <= _MAX_RATIO * outside:
                log_common += math.log(outside)
                if isinstance(inside, float):  # the common case: one ratio for the view
                    peak = _scale_view(post, np.ascontiguousarray(rows),
                                       np.ascontiguousarray(cols), inside / outside)
                    if peak == -2.0:
                        raise OutOfBoundsError(
                            f"observation of {obs.agent!r} has cells off the grid")
                else:
                    self._check_cells(obs)
                    # Fancy-index *= applies once per distinct cell, as the likelihood must.
                    post[rows, cols] *= np.asarray(inside) / outside
                    peak = float(post[rows, cols].max()) if cells.shape[0] else -np.inf
                if peak > _MAX_RATIO:  # keep many strong detections from overflowing
                    post /= peak
                    log_common += math.log(peak)
            elif outside > 0.0:
                self._check_cells(obs)
                # Nearly certain (e.g. Pfa ≈ 0): scale the outside down instead of the view up.
                log_common += math.log(peak_in)
                saved = post[rows, cols] * (np.asarray(inside) / peak_in)
                post *= outside / peak_in
                post[rows, cols] = saved
            else:
                self._check_cells(obs)
                # Nothing outside this view can explain z_i: keep only its cells.
                if restrict is None:
                    restrict = np.zeros(self._frame.shape, dtype=np.int32)
                restrict[rows, cols] += 1
                n_restrict += 1
                post[rows, cols] *= inside
        if restrict is not None:
            post[restrict < n_restrict] = 0.0
        total = float(post.sum())
        evidence = total * math.exp(log_common)
        reset = self._set_normalised(post, blocked)
        return CorrectionResult(evidence=evidence, reset=reset)

    def _check_cells(self, obs: Observation) -> None:
        if obs.cells.shape[0] and not np.all(self._frame.contains_cell(obs.cells)):
            raise OutOfBoundsError(f"observation of {obs.agent!r} has cells off the grid")

    def _likelihood(self, obs: Observation) -> tuple[float | NDArray[np.float64], float]:
        """``(P(z | x) on the observed cells, P(z | x) outside the view)`` for one observation.

        Without a reported position (or with ``spec.detection_sigma_m = None``): ``(Pd, Pfa)``
        for a detection, ``(1 − Pd, 1 − Pfa)`` otherwise. A detection reported at ``z`` by a
        detector with position noise σ, over a view ``V`` of ``n`` cells of area ``δ²``::

            P(z | x ∈ V) = Pd · φ_σ(z − x) · δ² + (1 − Pd) · Pfa / n
            P(z | x ∉ V) = Pfa / n

        (a true detection reports ``x`` plus Gaussian noise; a false alarm reports a uniformly
        chosen cell of the view). A report farther than 3σ from every cell of the view cannot
        come from a target in it: it is weighed as a false alarm, i.e. as a look that saw
        nothing (``1 − Pd`` in view, 1 outside).
        """
        spec = obs.spec
        pd, pfa = spec.detection_probability, spec.false_alarm_probability
        sigma = spec.detection_sigma_m
        if not obs.detected:
            return 1.0 - pd, 1.0 - pfa
        if sigma is None or obs.detection_xy is None or obs.cells.shape[0] == 0:
            return pd, pfa
        centres = self._frame.cell_to_world(obs.cells)
        d2 = ((centres[:, 0] - obs.detection_xy[0]) ** 2
              + (centres[:, 1] - obs.detection_xy[1]) ** 2)
        if float(d2.min()) > (3.0 * sigma) ** 2:
            return 1.0 - pd, 1.0
        n = obs.cells.shape[0]
        area = self._frame.resolution_m ** 2
        phi = np.exp(-0.5 * d2 / sigma**2) * (area / (2.0 * math.pi * sigma**2))
        return pd * phi + (1.0 - pd) * pfa / n, pfa / n

    def _set_normalised(self, p: NDArray[np.float64], blocked: ArrayLike | None) -> bool:
        total = float(p.sum())
        if total > 0.0 and math.isfinite(total):
            self._p = np.divide(p, total, out=p)  # p is this filter's own new array
            return False
        allowed = _allowed_from(self._frame, blocked)
        if not allowed.any():
            raise ValueError("every cell is blocked: the belief has nowhere to be")
        self._p = allowed.astype(np.float64) / float(allowed.sum())
        return True
