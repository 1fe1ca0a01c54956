"""teamsearch.control: local controllers (the Dynamic Window Approach) and unicycle kinematics."""

from teamsearch.control.dwa import (
    ClearanceField,
    ControlCommand,
    Controller,
    DWACommand,
    DWAConfig,
    DWAController,
    UnicycleState,
    dwa_step,
    dynamic_window,
    unicycle_step,
)
from teamsearch.control.pure_pursuit import PurePursuitController

__all__ = [
    "ClearanceField",
    "ControlCommand",
    "Controller",
    "DWACommand",
    "DWAConfig",
    "DWAController",
    "PurePursuitController",
    "UnicycleState",
    "dwa_step",
    "dynamic_window",
    "unicycle_step",
]
