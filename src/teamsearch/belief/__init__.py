"""Belief: the grid Bayesian filter over the target position and its motion models."""

from teamsearch.belief.motion import (
    ConstantVelocityMotion,
    MotionModel,
    RandomWalkMotion,
    StaticMotion,
    gaussian_shift_transition,
)
from teamsearch.belief.target import CorrectionResult, TargetBelief

__all__ = [
    "ConstantVelocityMotion",
    "CorrectionResult",
    "MotionModel",
    "RandomWalkMotion",
    "StaticMotion",
    "TargetBelief",
    "gaussian_shift_transition",
]
