"""teamsearch.control: local controllers (the Dynamic Window Approach) and unicycle kinematics.

Modules: :mod:`~teamsearch.control.unicycle` (the robot model), :mod:`~teamsearch.control.clearance`
(the distance field to the known obstacles), :mod:`~teamsearch.control.dwa` (the DWA scoring of
one step), :mod:`~teamsearch.control.controller` (the path-following state machine) and
:mod:`~teamsearch.control.pure_pursuit`.
"""

from teamsearch.control.clearance import ClearanceField
from teamsearch.control.controller import ControlCommand, Controller, DWAController
from teamsearch.control.dwa import DWACommand, DWAConfig, dwa_step, dynamic_window
from teamsearch.control.pure_pursuit import PurePursuitController
from teamsearch.control.unicycle import UnicycleState, unicycle_step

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
